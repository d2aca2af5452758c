"""Residual ablation on Ball Assembly: presets x trials, with the balance mechanism metrics.

Per residual preset (``configs/residual.py``: ``none``, ``force_tracking``, ``dexteleop``,
``paper``, the one-change ablations) and trial index, one closed-loop episode: the scripted
operator (imperfections at their frozen defaults, one operator seed) drives
``DexTeleopQuest`` -> ``DexTeleopBimanual`` at 30 Hz with the trial's randomised physics
(``task.set_trial(index, 0)``: ball mass, friction, start). Reported per episode: stages
passed, the right thumb's force over the ticks it touches (> 0.2 N), and the mechanism:

* ``slip_mm``: path length of the ball in the right palm's frame while the right hand
  holds it (a rigidly held ball does not move in the palm frame);
* ``net_force_err_n`` / ``net_torque_err_nm``: mean ``|F - F*|`` and ``|tau - tau*|`` of
  the right hand's contact group over the ticks with balance rows (``F*``, ``tau*`` the
  load targets; for ``none``/``force_tracking``, the same estimator run alongside);
* the residual's counters (QP solves, non-converged solves, balance ticks, guard blends).

Usage: ``python benchmarks/eval_residual_ablation.py [--presets none,force_tracking,...]
[--trials 0-9] [--operator-seed 0]``; writes ``benchmarks/results/eval_residual_ablation.json``.
Tuning used operator seeds 100-104 and trial indices 1000+; the reported runs use other ones.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from dexteleop.collector import DexTeleopQuest, DexTeleopQuestConfig
from dexteleop.collector.residual.contact_state import ContactState, readings_from_observation
from dexteleop.collector.residual.object_load import ObjectLoadEstimator
from dexteleop.configs.residual import residual_preset
from dexteleop.robots import DexTeleopBimanual, DexTeleopBimanualConfig

RESULTS = Path(__file__).resolve().parent / "results"
TASK = "ball_assembly"
RIGHT_THUMB = 5
RIGHT = 1
PRESETS = (
    "none",
    "force_tracking",
    "dexteleop",
    "balance_only",
    "dexteleop_no_guard",
    "dexteleop_arm_hand",
    "dexteleop_zero_targets",
    "paper",
)


def _trials(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(t) for t in text.split(",")]


def run_episode(preset: str, trial: int, operator_seed: int, extra_s: float = 2.0) -> dict:
    """One closed-loop episode; stages, thumb force [N], slip [mm], wrench errors."""
    robot_cfg = DexTeleopBimanualConfig(cameras={}, task=TASK)
    teleop_cfg = DexTeleopQuestConfig(source="scripted")
    teleop_cfg.residual = residual_preset(preset)
    teleop_cfg.scripted.seed = operator_seed
    teleop_cfg.scripted.task = TASK
    t0 = time.perf_counter()
    with DexTeleopBimanual(robot_cfg) as robot, DexTeleopQuest(teleop_cfg) as teleop:
        task = robot.sim.task
        task.set_trial(trial, 0)
        robot.reset()
        teleop.prepare_episode(task.initial_keypoints())
        mass = float(robot.sim.model.body("ball").mass[0])
        site = robot.sim.model.site("right_palm").id
        # The load estimator run alongside, for methods without balance rows.
        shadow_cfg = residual_preset("dexteleop")
        shadow_state = ContactState(shadow_cfg)
        shadow = ObjectLoadEstimator(shadow_cfg, 2)
        ticks = round(robot_cfg.fps * (teleop.source.script.duration + extra_s))
        states, thumb = [], np.empty(ticks)
        slip, prev, f_err, t_err = 0.0, None, [], []
        for tick in range(ticks):
            obs = robot.get_observation()
            teleop.send_feedback(obs)
            robot.send_action(teleop.get_action())
            state = task.state(robot.sim.model, robot.sim.data)
            states.append(state)
            forces, _ = robot.read_tactile()
            thumb[tick] = float(np.linalg.norm(forces[RIGHT_THUMB]))
            ball = state.objects["ball"]
            R = robot.sim.data.site_xmat[site].reshape(3, 3)
            p = R.T @ (ball.pos - robot.sim.data.site_xpos[site])
            if ball.held_by("right"):
                if prev is not None:
                    slip += float(np.linalg.norm(p - prev))
                prev = p
            else:
                prev = None
            rd = readings_from_observation(robot.get_observation())
            contact = shadow_state.compute(rd.forces_world, rd.points_world)
            load = shadow.update(contact)
            idx = [i for i in contact.groups[RIGHT] if contact.active[i]]
            if len(idx) >= 2 and not np.isnan(load.mass[RIGHT]):
                w = contact.weights[idx]
                F = w @ contact.forces[idx]
                tau = w @ np.cross(contact.lever_arms[idx], contact.forces[idx])
                f_err.append(float(np.linalg.norm(F - load.force[RIGHT])))
                if np.isfinite(load.torque[RIGHT]).all():  # NaN until a torque estimate
                    t_err.append(float(np.linalg.norm(tau - load.torque[RIGHT])))
        result = task.stages(states)
        stats = dataclasses.asdict(teleop.residual.stats)
    touching = thumb[thumb > 0.2]
    return {
        "preset": preset,
        "trial": trial,
        "operator_seed": operator_seed,
        "ball_mass_kg": mass,
        "stages_passed": "".join("1" if p else "0" for p in result.passed),
        "thumb_force_mean_n": float(touching.mean()) if touching.size else 0.0,
        "thumb_force_std_n": float(touching.std()) if touching.size else 0.0,
        "slip_mm": 1e3 * slip,
        "net_force_err_n": float(np.mean(f_err)) if f_err else None,
        "net_torque_err_nm": float(np.mean(t_err)) if t_err else None,
        "residual_stats": stats,
        "wall_s": time.perf_counter() - t0,
    }


def summarize(rows: list[dict]) -> dict:
    passed = np.array([[c == "1" for c in r["stages_passed"]] for r in rows])

    def mean(key: str) -> float | None:
        vals = [r[key] for r in rows if r[key] is not None]
        return float(np.mean(vals)) if vals else None

    st = [r["residual_stats"] for r in rows]
    return {
        "n": len(rows),
        "stage_success": passed.mean(axis=0).round(3).tolist(),
        "thumb_force_mean_n": mean("thumb_force_mean_n"),
        "thumb_force_std_n": mean("thumb_force_std_n"),
        "slip_mm": mean("slip_mm"),
        "net_force_err_n": mean("net_force_err_n"),
        "net_torque_err_nm": mean("net_torque_err_nm"),
        "qp_not_converged": int(sum(s["qp_not_converged"] for s in st)),
        "qp_solves": int(sum(s["qp_solves"] for s in st)),
        "guard_blend_share": (
            sum(s["guard_blends"] for s in st) / max(sum(s["balance_ticks"] for s in st), 1)
        ),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", default=",".join(PRESETS))
    parser.add_argument("--trials", default="0-9")
    parser.add_argument("--operator-seed", type=int, default=0)
    parser.add_argument("--out", default=str(RESULTS / "eval_residual_ablation.json"))
    args = parser.parse_args()
    presets = args.presets.split(",")
    trials = _trials(args.trials)
    t0 = time.perf_counter()
    episodes = []
    for preset in presets:
        for trial in trials:
            ep = run_episode(preset, trial, args.operator_seed)
            episodes.append(ep)
            print(
                f"# {preset:24s} trial {trial}: {ep['stages_passed']} thumb "
                f"{ep['thumb_force_mean_n']:.1f}+-{ep['thumb_force_std_n']:.1f} N slip "
                f"{ep['slip_mm']:.1f} mm |F-F*| {ep['net_force_err_n']} guard "
                f"{ep['residual_stats']['guard_blends']}/{ep['residual_stats']['balance_ticks']}",
                flush=True,
            )
    report = {
        "task": TASK,
        "operator_seed": args.operator_seed,
        "trials": trials,
        "methods": {p: summarize([e for e in episodes if e["preset"] == p]) for p in presets},
        "episodes": episodes,
        "runtime_s": time.perf_counter() - t0,
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report["methods"], indent=2))


if __name__ == "__main__":
    main()
