"""Where the fingertip pads hold the ball, and how close each contact is to sliding.

Replays recorded Ball Assembly trajectories (``dexteleop-eval``'s ``trajectories/*.npz``)
exactly as the evaluation does (``ReplayRunner``), and on every tick on which the ball is
in the air and touched only by a hand (no table, no holder), records from the simulator,
per contact between a fingertip pad and the ball:

* the normal force ``f_n`` [N] and the tangential force ``|f_t|`` [N];
* the cone ratio ``|f_t| / (mu f_n)`` (1 = on the edge of the friction cone: sliding);
* the contact latitude [deg]: the angle of the contact point above the ball's equator
  (world z up); a pad above ``atan(mu)`` pushes the ball upwards out of a pinch whatever
  the squeeze (the wedge the issue asks to measure);
* the pad (fingertip name).

It then summarises per trial (stage outcome, friction, mass) and per pad, split by
outcome: median latitude, median cone ratio, share of held ticks at >= 0.95 of the cone.

Usage (the reported run's demonstrations, diagnostic only; nothing is tuned on it)::

    python studies/residual_cones/contact_cone_probe.py \
        --trajectories docs/evaluation/trajectories --methods none dexteleop --trials 8 \
        --physics-seed 2 --out studies/residual_cones/results
"""

from __future__ import annotations

import argparse
import json
import math
from collections import defaultdict
from pathlib import Path
from typing import Any, ClassVar

import mujoco
import numpy as np

import dexteleop.evaluation.replay_runner as replay_runner
from dexteleop.configs.residual import residual_preset
from dexteleop.evaluation.contact_wrench_probe import ContactWrenches, ContactWrenchProbe
from dexteleop.evaluation.replay_runner import ReplayRunner, TrialSpec
from dexteleop.models.bimanual_constants import FINGERTIPS

TASK = "ball_assembly"
SLIDING = 0.95  # cone ratio counted as sliding


class ConeProbe(ContactWrenchProbe):
    """``ContactWrenchProbe`` that also logs every pad-ball contact of free-held ticks."""

    log: ClassVar[list[list[tuple[int, float, float, float, float]]]] = []

    def read(self, data: mujoco.MjData) -> ContactWrenches:
        out = super().read(data)
        m = self._model
        ball = next(iter(self._object_body.values()))
        centre = data.xipos[ball]
        rows: list[tuple[int, float, float, float, float]] = []
        other = False
        w = np.zeros(6)
        for c in range(data.ncon):
            con = data.contact[c]
            g1, g2 = int(con.geom1), int(con.geom2)
            on_ball = [g for g in (g1, g2) if int(m.geom_bodyid[g]) == ball]
            if not on_ball or con.exclude != 0:
                continue
            partner = g2 if on_ball[0] == g1 else g1
            pad = self._pad_index.get(partner)
            if pad is None:
                other = other or not self._hand_geom[partner]
                continue
            mujoco.mj_contactForce(m, data, c, w)
            fn, ft = float(w[0]), float(math.hypot(w[1], w[2]))
            mu = float(con.friction[0])
            r = con.pos - centre
            lat = math.degrees(math.asin(max(-1.0, min(1.0, r[2] / max(np.linalg.norm(r), 1e-9)))))
            rows.append((pad, fn, ft, mu, lat))
        lifted = centre[2] > self.rest_height + 0.005
        self.log.append(rows if (rows and lifted and not other) else [])
        return out

    rest_height: ClassVar[float] = 0.0


def run(args: argparse.Namespace) -> list[dict[str, Any]]:
    replay_runner.ContactWrenchProbe = ConeProbe  # the replay builds its probe per trial
    runner = ReplayRunner()
    rows: list[dict[str, Any]] = []
    paths = sorted(Path(args.trajectories).glob(f"{TASK}__default__*.npz"))
    try:
        for path in paths[: args.max_trajectories]:
            traj_index = int(path.stem.rsplit("__", 1)[1])
            for method in args.methods:
                for trial in range(args.first_trial, args.first_trial + args.trials):
                    spec = TrialSpec(
                        TASK,
                        method,
                        residual_preset(method),
                        traj_index,
                        str(path),
                        trial,
                        args.physics_seed,
                    )
                    ConeProbe.log = []
                    # The ball's resting height: the start pose of the task.
                    robot = runner._robot(TASK, 30)
                    task = robot.sim.task
                    task.set_trial(trial, args.physics_seed)
                    robot.reset()
                    ball_id = robot.sim.model.body(next(iter(task.object_bodies().values()))).id
                    ConeProbe.rest_height = float(robot.sim.data.xipos[ball_id][2])
                    out = runner.run(spec)
                    rows.append(_summarise(out.row, ConeProbe.log))
                    r = rows[-1]
                    print(
                        f"{path.stem} {method:10s} trial {trial}: "
                        f"S1/S3 {r['stage_1']}/{r['stage_3']} "
                        f"mu {r['friction']:.2f} held {r['free_held_ticks']} ticks; "
                        + ", ".join(
                            f"{p}: lat {v['latitude_deg']:.0f} cone {v['cone_ratio']:.2f}"
                            for p, v in r["pads"].items()
                        )
                    )
    finally:
        runner.close()
    return rows


def _summarise(
    row: dict[str, Any], log: list[list[tuple[int, float, float, float, float]]]
) -> dict[str, Any]:
    per_pad: dict[str, list[tuple[float, float, float]]] = defaultdict(list)
    held = 0
    for rows in log:
        if not rows:
            continue
        held += 1
        for pad, fn, ft, mu, lat in rows:
            if fn > 0.2:
                per_pad[FINGERTIPS[pad]].append((lat, ft / max(mu * fn, 1e-9), fn))
    pads = {}
    for name, vals in sorted(per_pad.items()):
        a = np.asarray(vals)
        pads[name] = {
            "ticks": len(a),
            "latitude_deg": float(np.median(a[:, 0])),
            "cone_ratio": float(np.median(a[:, 1])),
            "sliding_share": float(np.mean(a[:, 1] >= SLIDING)),
            "normal_n": float(np.median(a[:, 2])),
        }
    return {
        "trajectory": int(row["trajectory"]),
        "method": row["method"],
        "trial": int(row["trial"]),
        "friction": float(row["friction"]),
        "mass": float(row["mass"]),
        "wedge_deg": math.degrees(math.atan(float(row["friction"]))),
        "stage_1": int(row["stage_1"]),
        "stage_3": int(row["stage_3"]),
        "free_held_ticks": held,
        "pads": pads,
    }


def table(rows: list[dict[str, Any]]) -> str:
    """Per method and stage-1 outcome, over trials: pads above the wedge, cone ratios."""
    lines = [
        "| method | stage 1 | trials | held ticks (median) | pad contacts above atan(mu) | "
        "median cone ratio | contacts sliding (>= 0.95) share of held ticks |",
        "|---|---|---|---|---|---|---|",
    ]
    for method in sorted({r["method"] for r in rows}):
        for ok in (1, 0):
            sel = [r for r in rows if r["method"] == method and r["stage_1"] == ok]
            if not sel:
                continue
            pads = [(p, r["wedge_deg"]) for r in sel for p in r["pads"].values()]
            above = [p["latitude_deg"] > w for p, w in pads]
            nan = float("nan")
            cone = np.median([p["cone_ratio"] for p, _ in pads]) if pads else nan
            sliding = np.mean([p["sliding_share"] for p, _ in pads]) if pads else nan
            lines.append(
                f"| {method} | {'pass' if ok else 'fail'} | {len(sel)} | "
                f"{np.median([r['free_held_ticks'] for r in sel]):.0f} | "
                f"{(np.mean(above) if above else nan):.0%} of {len(pads)} | "
                f"{cone:.2f} | {sliding:.0%} |"
            )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trajectories", type=Path, required=True)
    ap.add_argument("--methods", nargs="+", default=["none", "dexteleop"])
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--first-trial", type=int, default=0)
    ap.add_argument("--physics-seed", type=int, default=2)
    ap.add_argument("--max-trajectories", type=int, default=5)
    ap.add_argument("--out", type=Path, default=Path("studies/residual_cones/results"))
    args = ap.parse_args()
    rows = run(args)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "contact_cones.json").write_text(json.dumps(rows, indent=1) + "\n")
    text = table(rows)
    (args.out / "contact_cones.md").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
