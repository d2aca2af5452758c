"""How a Ball Assembly recording loses the ball while the hand closes on it.

Records the evaluation's closed-loop demonstration (``record_scripted``) for each operator
seed and, around the first tick on which the ball has moved 3 cm across the table, prints
per tick: the operator's phase, the ball's displacement [mm] and speed [m/s], the right
fingertip forces [N] (thumb..pinky) and the largest right-hand residual joint with its
correction [rad] (positive closes). The simulator is read for this trace only.

    python studies/residual_slip/closing_squeeze_trace.py --seeds 1000,1005 \\
        --method dexteleop
"""

from __future__ import annotations

import argparse
import os

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", required=True, help="comma-separated operator seeds")
    p.add_argument("--method", default="dexteleop")
    p.add_argument("--every", type=int, default=2, help="print every N-th tick")
    a = p.parse_args()
    from dexteleop.configs.residual import residual_preset
    from dexteleop.evaluation.method_spec import operator_imperfections
    from dexteleop.evaluation.nominal_trajectory import record_scripted
    from dexteleop.models.bimanual_constants import HAND_SLICES, JOINT_NAMES

    hand = HAND_SLICES["right"]
    for seed in (int(s) for s in a.seeds.split(",")):
        log: list[tuple] = []

        def on_tick(k: int, robot, teleop, log=log) -> None:
            ball = robot.sim.task.state(robot.sim.model, robot.sim.data).objects["ball"]
            forces, _, _ = robot.sim.tactile()
            src = teleop.source
            phase = src._timelines["right"].label(src._k / src.rate_hz)
            dq = teleop.last_step.dq[hand]
            j = int(np.abs(dq).argmax())
            log.append(
                (k, phase, ball.pos.copy(), float(np.linalg.norm(ball.linvel)),
                 np.linalg.norm(forces[5:], axis=1), JOINT_NAMES[hand][j], float(dq[j]))
            )  # fmt: skip

        traj = record_scripted(
            "ball_assembly",
            seed,
            operator_imperfections({}, enabled=True),
            residual=residual_preset(a.method, control_rate_hz=30.0),
            on_tick=on_tick,
        )
        stages = {k: v["passed"] for k, v in traj.meta["recording_stages"]["stages"].items()}
        print(f"operator {seed}, {a.method}: {stages}")
        start = log[0][2]
        moved = next(
            (i for i, r in enumerate(log) if np.linalg.norm(r[2][:2] - start[:2]) > 0.03), None
        )
        if moved is None:
            print("  the ball never moved 3 cm across the table before it was lifted")
            continue
        for k, phase, pos, speed, f, joint, dq in log[max(0, moved - 24) : moved + 4 : a.every]:
            d = np.round((pos - start) * 1e3).astype(int).tolist()
            print(
                f"  {k:4d} {phase:9s} ball {d} mm {speed:.2f} m/s  F {np.round(f).astype(int)} N"
                f"  largest dq {joint} {dq:+.2f} rad"
            )


if __name__ == "__main__":
    main()
