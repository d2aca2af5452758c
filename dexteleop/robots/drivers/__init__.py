"""Device drivers behind the robot: arm and hand protocols, sim, UR RTDE, Sharpa, dry run."""
