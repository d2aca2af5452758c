"""Why Ball Assembly demonstrations that carried the ball over the holder miss the placement.

Runs the collection's demonstrator (``dexteleop-collect``'s operator, residual and robot,
not recorded) on the given attempts of a scene seed and prints, per attempt, the stages,
the ball's offset from the socket axis at the last hand contact and at the end, and the
ball and right-fingertip forces over the 40 ticks before the release.

    python studies/operator_model/placement_trace.py --scene_seed 101 --operator_seed 1000 \\
        --operator_scale 1 --attempts 1,2,3,4,6,20,23
"""

from __future__ import annotations

import argparse
import os
from typing import Any

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene_seed", type=int, required=True)
    p.add_argument("--operator_seed", type=int, default=0)
    p.add_argument("--operator_scale", type=float, default=1.0)
    p.add_argument("--attempts", required=True, help="comma-separated attempt indices")
    a = p.parse_args()
    from dexteleop.models.bimanual_constants import FINGERTIPS
    from dexteleop.policies.collect_options import CollectOptions
    from dexteleop.policies.demonstration_collector import make_demonstrator, run_attempt

    opts = CollectOptions(
        scene_seed=a.scene_seed,
        operator_seed=a.operator_seed,
        operator_scale=a.operator_scale,
        cameras={},
    )
    robot, teleop, imperfections = make_demonstrator(opts)
    ticks: list[dict[str, Any]] = []
    send, observe = robot.send_action, robot.get_observation
    forces: list[np.ndarray] = []

    def observed() -> dict[str, Any]:
        obs = observe()
        tips = [
            np.linalg.norm([obs[f"{tip}.force_{ax}"] for ax in "xyz"])
            for tip in FINGERTIPS
            if tip.startswith("right_")
        ]
        forces.append(np.asarray(tips))
        return obs

    def sent(action: dict[str, Any]) -> Any:
        out = send(action)
        state = robot.sim.task.state(robot.sim.model, robot.sim.data)
        ball = state.objects["ball"]
        ticks.append({"pos": ball.pos.copy(), "hand": ball.hand_contact(), "v": ball.linvel})
        return out

    robot.send_action, robot.get_observation = sent, observed
    with robot, teleop:
        g = robot.sim.task.stage_detector().geometry
        for k in (int(x) for x in a.attempts.split(",")):
            ticks.clear()
            forces.clear()
            passed, _, _ = run_attempt(opts, robot, teleop, None, imperfections, k)
            pos = np.array([t["pos"] for t in ticks])
            off = np.hypot(pos[:, 0] - g.holder_xy[0], pos[:, 1] - g.holder_xy[1])
            above = pos[:, 2] - g.ball_radius - g.holder_top_z  # ball bottom over the ring
            hand = np.array([t["hand"] for t in ticks])
            last = int(np.flatnonzero(hand).max()) if hand.any() else len(ticks) - 1
            print(
                f"attempt {k}: {passed}; at the last hand contact (tick {last}) offset "
                f"{off[last]:.3f} m, bottom {above[last]:+.3f} m over the ring; at the end "
                f"offset {off[-1]:.3f} m, socket radius {g.socket_radius:.3f} m"
            )
            tips = forces[-len(ticks) :]
            for dt in range(-40, 6, 5):
                i = min(max(last + dt, 0), len(ticks) - 1)
                f = " ".join(f"{n:.0f}" for n in tips[i])
                speed = float(np.linalg.norm(ticks[i]["v"]))
                print(
                    f"   t{dt:+d}: offset {off[i]:.3f} m, bottom {above[i]:+.3f} m, "
                    f"{speed:.2f} m/s, right tip forces (thumb..pinky) {f} N"
                )


if __name__ == "__main__":
    main()
