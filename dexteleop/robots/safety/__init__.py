"""Command safety checks: wrist workspace, arm-arm capsule distance, fingertip-force hold."""
