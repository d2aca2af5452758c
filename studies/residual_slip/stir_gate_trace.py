"""How the slip gate loses Stir in Cup's cup: one replayed trial with the gate's state.

Replays a recorded demonstration as the evaluation does (``dexteleop/evaluation/
replay_runner.py``: the same robot, trial physics and residual) and prints the stages,
the largest left-hand residual joint with its correction [rad] (positive closes), and, at
every change, per tick: whether the left hand holds the cup, its tilt [rad] and height
[m], whether the gate fires on each hand, and the left fingertip forces [N]
(thumb..pinky). The simulator is read for this trace only.

    python studies/residual_slip/stir_gate_trace.py \\
        docs/evaluation/trajectories/stir_in_cup__default__3.npz --method dexteleop_slip --trial 1
"""

from __future__ import annotations

import argparse
import os
from dataclasses import replace

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("trajectory", help="a Stir in Cup .npz from dexteleop-eval")
    p.add_argument("--method", default="dexteleop_slip")
    p.add_argument("--trial", type=int, default=0)
    p.add_argument("--physics_seed", type=int, default=2)
    a = p.parse_args()
    from dexteleop.configs.residual import residual_preset
    from dexteleop.evaluation.nominal_trajectory import (
        NominalTrajectory,
        evaluation_robot_config,
    )
    from dexteleop.evaluation.replay_runner import REPLAY_JACOBIAN
    from dexteleop.models.bimanual_constants import HAND_SLICES, HAND_TIPS, JOINT_NAMES
    from dexteleop.residual import TactileResidual
    from dexteleop.residual.contact_jacobians import ContactJacobians
    from dexteleop.robots import DexTeleopBimanual
    from dexteleop.tasks.stir_in_cup.stage_detector import cup_tilt

    traj = NominalTrajectory.load_npz(a.trajectory)
    fps = round(traj.fps)
    left = HAND_SLICES["left"]
    robot = DexTeleopBimanual(evaluation_robot_config("stir_in_cup", fps, REPLAY_JACOBIAN))
    robot.connect()
    sim = robot.sim
    sim.task.set_trial(a.trial, a.physics_seed)
    robot.reset()
    res = TactileResidual(replace(residual_preset(a.method), control_rate_hz=float(fps)))
    jac = ContactJacobians()
    q = sim.joint_positions()
    f, pts = robot.read_tactile(q)
    rows = []
    for k in range(traj.ticks):
        frames = jac.fingertip_frames(q) if res.uses_fingertip_frames else None
        out = res.compute(traj.q_tele[k], q, f, pts, jac.compute(q, pts), frames)
        robot.send_joint_array(out.q_final)
        cup = robot.task_state.objects["cup"]
        q = sim.joint_positions()
        f, pts = robot.read_tactile(q)
        gate = res.slip.slipping.copy()
        forces = np.linalg.norm(f[HAND_TIPS[0]], axis=1)
        held = cup.held_by("left")
        rows.append((k, held, cup_tilt(cup), float(cup.pos[2]), gate, forces, out.dq[left].copy()))
    result = robot.stage_result()
    robot.disconnect()
    print(a.method, "trial", a.trial, dict(zip(result.names, result.passed, strict=True)))
    k_max = max(range(len(rows)), key=lambda i: np.abs(rows[i][6]).max())
    dq = rows[k_max][6]
    j = int(np.abs(dq).argmax())
    fired = sum(1 for r in rows[: 6 * fps] if r[4][0])
    print(
        f"largest left-hand residual {JOINT_NAMES[left][j]} {dq[j]:+.2f} rad at "
        f"{k_max / fps:.2f} s; left gate fired on {fired} ticks before 6 s"
    )
    prev = None
    for k, held, tilt, z, gate, forces, _ in rows:
        state = (held, bool(gate[0]), bool(gate[1]), tilt > 0.5)
        if state != prev or k % (fps // 2) == 0:
            print(
                f"{k / fps:6.2f} s held {int(held)} tilt {tilt:.2f} z {z:.3f} "
                f"gate L/R {int(gate[0])}/{int(gate[1])} left forces {np.round(forces, 0)}"
            )
        prev = state


if __name__ == "__main__":
    main()
