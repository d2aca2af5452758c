"""What touches the ball when a Ball Assembly recording loses it: at the close and in the socket.

Records one closed-loop episode per operator seed (the evaluation's recording, as
``demonstration_yield.py``) and prints per seed, from the simulator's contacts:

- the close: which right fingers touched the ball with a phalanx before their pad did, and
  the ball's fastest speed on the table top over the first 2 s of hand contact (a
  squeezed-out ball leaves at 0.3-0.6 m/s);
- the place: the ball's height over its seat and its offset from the socket axis at the
  last hand contact, whether a finger link rested on the socket ring in the 0.3 s before
  it, and the ball's final offset.

    python studies/operator_model/grasp_release_contacts.py --seeds 1000:1020 --method dexteleop

Residual fields over the preset as ``--residual f_max=12``.
"""

from __future__ import annotations

import argparse
import os
from concurrent.futures import ProcessPoolExecutor

os.environ.setdefault("MUJOCO_GL", "egl")

_FINGERS = ("thumb", "index", "middle", "ring", "pinky")


def _one(job: tuple[int, str, dict[str, float]]) -> str:
    import mujoco
    import numpy as np

    from dexteleop.configs.residual import residual_preset
    from dexteleop.evaluation.method_spec import operator_imperfections
    from dexteleop.evaluation.nominal_trajectory import record_scripted

    seed, method, residual = job
    rows: list[dict] = []
    seats: list = []
    # Geom ids of the holder and of the right hand's links, resolved on the first tick.
    holder: set[int] = set()
    right: set[int] = set()

    def on_tick(k: int, robot, teleop) -> None:
        m, d = robot.sim.model, robot.sim.data
        if not seats:
            seats.append(robot.sim.task.holder_rest_position())
            for g in range(m.ngeom):
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
                body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) or ""
                if name.startswith("holder"):
                    holder.add(g)
                elif body.startswith("right_"):
                    right.add(g)
        ball = robot.sim.task.state(m, d).objects["ball"]
        on_ring = False
        for c in d.contact[: d.ncon]:
            pair = {int(c.geom[0]), int(c.geom[1])}
            on_ring |= bool(pair & holder and pair & right)
        rows.append(
            {
                "pos": ball.pos.copy(),
                "speed": float(np.linalg.norm(ball.linvel)),
                "pad": ball.fingertip_contact[5:].copy(),
                "link": ball.finger_contact[5:].copy(),
                "hand": ball.hand_contact("right"),
                "on_ring": on_ring,
            }
        )

    traj = record_scripted(
        "ball_assembly",
        seed,
        operator_imperfections({}, enabled=True),
        residual=residual_preset(method, control_rate_hz=30.0, **residual),
        on_tick=on_tick,
    )
    seat = seats[0]
    stages = "".join(
        "1" if v["passed"] else "0" for v in traj.meta["recording_stages"]["stages"].values()
    )
    hand = np.array([r["hand"] for r in rows])
    first = int(np.flatnonzero(hand)[0]) if hand.any() else 0
    early = []
    for i, f in enumerate(_FINGERS):
        link = [k for k, r in enumerate(rows) if r["link"][i] and not r["pad"][i]]
        pad = [k for k, r in enumerate(rows) if r["pad"][i]]
        if link and (not pad or link[0] < pad[0]):
            early.append(f)
    # Until the ball has left the table top (lifted, or squeezed out and rolling): 2 s.
    z0 = rows[0]["pos"][2]
    close_speed = max(
        (r["speed"] for r in rows[first : first + 60] if r["pos"][2] < z0 + 0.01), default=0.0
    )
    last = int(np.flatnonzero(hand).max()) if hand.any() else len(rows) - 1
    p, end = rows[last]["pos"], rows[-1]["pos"]
    ring = any(r["on_ring"] for r in rows[max(last - 9, 0) : last + 1])
    return (
        f"{seed} stages {stages} | close: links before pads {','.join(early) or '-'}, "
        f"fastest {close_speed:.2f} m/s | last hand contact: {1000 * (p[2] - seat[2]):+.0f} mm "
        f"over the seat, {1000 * np.hypot(*(p[:2] - seat[:2])):.0f} mm off axis, "
        f"finger on ring {'yes' if ring else 'no'} | "
        f"end {1000 * np.hypot(*(end[:2] - seat[:2])):.0f} mm off axis"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", required=True, help="FIRST:STOP (stop excluded)")
    p.add_argument("--method", default="dexteleop")
    p.add_argument("--residual", action="append", default=[], help="FIELD=NUMBER")
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args()
    first, stop = (int(v) for v in a.seeds.split(":"))
    residual = {k: float(v) for k, v in (kv.split("=", 1) for kv in a.residual)}
    with ProcessPoolExecutor(a.workers) as pool:
        for line in pool.map(_one, [(s, a.method, residual) for s in range(first, stop)]):
            print(line, flush=True)


if __name__ == "__main__":
    main()
