"""Pad contact-point speeds on the ticks the slip gate fires, per recording.

Records one closed-loop episode per operator seed with ``dexteleop_slip`` in the loop
(nominal physics, the default operator) and prints, as one JSON line per seed, the stages,
how many ticks the gate fired on and the distribution of the fastest pad contact-point
speed on those ticks [m/s].

    python studies/residual_slip/gate_pad_speeds.py --task ball_assembly --seeds 1000,1005
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from dexteleop.configs.residual import residual_preset
from dexteleop.evaluation.method_spec import operator_imperfections
from dexteleop.evaluation.nominal_trajectory import record_scripted

# Histogram edges of the fastest pad speed on a firing tick [m/s].
EDGES = [0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 10.0]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", required=True)
    p.add_argument("--seeds", required=True, help="comma-separated operator seeds")
    a = p.parse_args()
    for seed in (int(s) for s in a.seeds.split(",")):
        fired: list[float] = []

        def on_tick(_k: int, _robot, teleop, fired: list[float] = fired) -> None:
            gate = teleop.residual.slip
            if gate.slipping.any():
                fired.append(float(gate.speeds.max()))

        traj = record_scripted(
            a.task,
            seed,
            operator_imperfections({}, enabled=True),
            residual=residual_preset("dexteleop_slip", control_rate_hz=30.0),
            on_tick=on_tick,
        )
        stages = traj.meta["recording_stages"]["stages"]
        f = np.array(fired) if fired else np.zeros(1)
        print(
            json.dumps(
                {
                    "task": a.task,
                    "seed": seed,
                    "stages": "".join("1" if v["passed"] else "0" for v in stages.values()),
                    "ticks_fired": len(fired),
                    "p50_m_s": round(float(np.median(f)), 3),
                    "p90_m_s": round(float(np.percentile(f, 90)), 3),
                    "max_m_s": round(float(f.max()), 3),
                    "histogram_edges_m_s": EDGES,
                    "histogram": np.histogram(f, bins=EDGES)[0].tolist(),
                }
            )
        )


if __name__ == "__main__":
    main()
