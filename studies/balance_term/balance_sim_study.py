"""Can the sim show what l_B is for? force_tracking vs dexteleop under sim/operator changes.

The paper's DexTeleop-0 (l_F + l_B) beats Force Tracking (l_F) on Ball Assembly; here they
tie. This study replays one scripted Ball Assembly trajectory (development seeds only)
through ``none``, ``force_tracking`` and ``dexteleop`` under:

* ``base``: the default sim and operator;
* ``low_spin``: the ball's torsional / rolling friction at the values a ~4 mm fingertip
  contact patch gives (task ``ball_assembly_low_spin``), same trajectory;
* ``point_contact``: condim 3, no torsional or rolling resistance at all (task
  ``ball_assembly_point_contact``), same trajectory;
* ``finger_bias``: the operator with a slow (3 s) ~1 cm offset per finger
  (``OperatorImperfections.finger_bias_m`` of the operator model before the tracking error
  was rebuilt on the hand skeleton; that field is gone, so this change no longer runs: the
  new model's per-finger error is ``own_finger_share``, see studies/operator_model/).

Each is a ``dexteleop-eval`` run (``OUT/<change>/``: ``results.csv``, ``table.md``); then
``studies/balance_term/balance_mechanism_probe.py``'s replay of ``dexteleop`` measures how much l_B
acts (``OUT/probe_<change>.json``), and ``OUT/study.md`` tabulates method x change.

Usage (development seeds; the defaults)::

    python studies/balance_term/balance_sim_study.py --out outputs/balance_study \
        --operator-seed 100 --physics-seed 0 --first-trial 1000 --trials 10
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from dexteleop.cli.eval import main as eval_main
from dexteleop.evaluation.nominal_trajectory import NominalTrajectory

METHODS = ("none", "force_tracking", "dexteleop")
CONTACT_TASKS = {
    "low_spin": "ball_assembly_low_spin",
    "point_contact": "ball_assembly_point_contact",
}
COLUMNS = (
    ("net_torque_imbalance", "net torque [N m]", "{:.4f}"),
    ("net_force_imbalance", "net force [N]", "{:.3f}"),
    ("slip_mm", "slip path [mm]", "{:.0f}"),
    ("slip_drift_mm", "max drift [mm]", "{:.0f}"),
    ("thumb_contact_force_mean", "thumb in contact [N]", "{:.1f}"),
)
PROBE = (
    ("torque_err_p90_Nm", "p90 |tau-tau*| [N m]", "{:.3f}"),
    ("torque_row_active_share", "torque rows on", "{:.2f}"),
    ("force_row_active_share", "force rows on", "{:.2f}"),
    ("lb_step_p90_mm", "l_B step p90 [mm]", "{:.3f}"),
    ("lb_step_unguarded_p90_mm", "unguarded p90 [mm]", "{:.3f}"),
    ("guard_zero_share", "guard s=0", "{:.2f}"),
    ("ball_torque_from_contact_torques_Nm", "contact torques [N m]", "{:.4f}"),
    ("ball_torque_total_Nm", "forces + contact torques [N m]", "{:.4f}"),
)


def _mean(values: list[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


def _eval(argv: list[str]) -> None:
    code = eval_main(argv)
    if code:
        raise SystemExit(code)


def study_table(out: Path, changes: list[str]) -> str:
    """Markdown: one row per (change, method) from each change's ``results.csv`` and probe."""
    head = ["change", "method", "n", "stage 1/2/3 [%]"] + [t for _, t, _ in COLUMNS]
    head += [t for _, t, _ in PROBE]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for change in changes:
        rows: dict[str, list[dict[str, str]]] = defaultdict(list)
        with (out / change / "results.csv").open() as fh:
            for row in csv.DictReader(fh):
                rows[row["method"]].append(row)
        probe_path = out / f"probe_{change}.json"
        probe = json.loads(probe_path.read_text()) if probe_path.exists() else []
        for method in METHODS:
            rs = rows.get(method, [])
            if not rs:
                continue
            stages = "/".join(
                f"{100 * np.mean([int(r[f'stage_{s}']) for r in rs]):.0f}" for s in (1, 2, 3)
            )
            cells = [change, method, str(len(rs)), stages]
            cells += [f.format(_mean([float(r[k]) for r in rs])) for k, _, f in COLUMNS]
            if method == "dexteleop" and probe:
                cells += [
                    f.format(_mean([float(t.get(k, math.nan)) for t in probe])) for k, _, f in PROBE
                ]
            else:
                cells += [""] * len(PROBE)
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--operator-seed", type=int, default=100)
    p.add_argument("--physics-seed", type=int, default=0)
    p.add_argument("--first-trial", type=int, default=1000)
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--finger-bias", type=float, default=0.01, help="finger_bias_m [m]")
    p.add_argument("--changes", nargs="+", default=["base", *CONTACT_TASKS])
    p.add_argument("--no-probe", action="store_true")
    p.add_argument("--workers", type=int, default=1)
    args = p.parse_args()
    if args.operator_seed == 200 or args.physics_seed == 1:
        raise SystemExit("operator seed 200 / physics seed 1 are the reported seeds: not here")
    common = [
        f"--methods=[{','.join(METHODS)}]", f"--trials={args.trials}",
        f"--first_trial={args.first_trial}", f"--physics_seed={args.physics_seed}",
        f"--operator_seed={args.operator_seed}", f"--workers={args.workers}",
        "--plots=false", "--progress=false",
    ]  # fmt: skip
    out = args.out
    base_traj = out / "base" / "trajectories" / "ball_assembly__default__0.npz"
    for change in args.changes:
        run = out / change
        if (run / "summary.json").exists():
            continue  # done (rerun by deleting the folder)
        if change == "base":
            _eval([f"--out={run}", "--tasks=[ball_assembly]", *common])
        elif change in CONTACT_TASKS:
            task = CONTACT_TASKS[change]
            # The same recorded q_tele, relabelled for the variant task: only the physics differ.
            traj = dataclasses.replace(NominalTrajectory.load_npz(base_traj), task=task)
            path = out / f"trajectory_{change}.npz"
            traj.save(path)
            _eval([f"--out={run}", f"--tasks=[{task}]", f"--trajectory=[{task}={path}]", *common])
        elif change == "finger_bias":
            bias = [f"--operator=[finger_bias_m={args.finger_bias}]"]
            _eval([f"--out={run}", "--tasks=[ball_assembly]", *bias, *common])
        else:
            raise SystemExit(f"unknown change {change!r}")
    if not args.no_probe:
        import subprocess
        import sys

        probe = Path(__file__).with_name("balance_mechanism_probe.py")
        for change in args.changes:
            dest = out / f"probe_{change}.json"
            if dest.exists():
                continue
            traj = next((out / change / "trajectories").glob("*.npz"))
            task = CONTACT_TASKS.get(change, "ball_assembly")
            cmd = [
                sys.executable, str(probe), "--trajectory", str(traj), "--task", task,
                "--first-trial", str(args.first_trial), "--trials", str(args.trials),
                "--physics-seed", str(args.physics_seed), "--json", str(dest),
            ]  # fmt: skip
            subprocess.run(cmd, check=True)
    table = study_table(out, args.changes)
    (out / "study.md").write_text(table)
    print(table)


if __name__ == "__main__":
    main()
