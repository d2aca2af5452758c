"""Trace one closed-loop scripted-operator episode: which fingers touch which object, when.

A debugging aid for operator scripts (not a benchmark figure): runs the teleop path the
evaluation records with (scripted operator -> arm IK -> retargeting -> simulated robot,
the robot's force hold lifted) with one residual method, and prints every ``--every``
ticks the script phase of each hand, each object's height, tilt and per-finger contacts
(``T`` = that finger of that hand touches it, thumb..little, left then right) and pad
forces, the spoon tip in the cup frame for Stir in Cup, and the stage result at the end.
``--shots`` saves PNG frames at the given times (free camera, ``--look`` target).
``--contacts`` adds every contact of each object: the other geom, its normal force [N]
and tangential/normal ratio (at the object's friction coefficient the contact slides).
``--imperfection KEY=VALUE`` sets one operator imperfection (repeatable), so one error at a
time can be isolated: ``--no-imperfections --imperfection fingertip_error_m=0.011``.

Usage::

    python scripts/trace_scripted_episode.py --task stir_in_cup --method none --seed 100
    python scripts/trace_scripted_episode.py --task stir_in_cup --shots 3.0,4.5 --out DIR
    python scripts/trace_scripted_episode.py --seed 0 --contacts --no-imperfections \
        --imperfection palm_error_m=0.003 --imperfection fingertip_error_m=0.006 \
        --imperfection joint_angle_error_rad=0.1
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path

import mujoco
import numpy as np

from dexteleop.errors import ConfigError
from dexteleop.sim_operator.operator_imperfections import OperatorImperfections


def _contacts(flags: np.ndarray) -> str:
    return (
        "".join("T" if f else "." for f in flags[:5])
        + "|"
        + "".join("T" if f else "." for f in flags[5:])
    )


def _tilt(rotation: np.ndarray) -> float:
    return float(math.acos(float(np.clip(rotation[2, 2], -1.0, 1.0))))


def _object_contacts(model, data, body: int) -> str:
    """Each contact of body ``body``: other geom, normal force [N] / tangential ratio."""
    f6 = np.zeros(6)
    out = []
    for i in range(data.ncon):
        c = data.contact[i]
        g1, g2 = int(c.geom1), int(c.geom2)
        if model.geom_bodyid[g1] == body:
            other = g2
        elif model.geom_bodyid[g2] == body:
            other = g1
        else:
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, other) or f"geom{other}"
        ratio = math.hypot(f6[1], f6[2]) / max(f6[0], 1e-9)
        out.append(f"{name.removesuffix('_geom')}:{f6[0]:.1f}/{ratio:.2f}")
    return " ".join(out)


def _imperfections(args: argparse.Namespace) -> OperatorImperfections:
    """The operator's imperfections: default or none, then each ``--imperfection`` set."""
    base = OperatorImperfections.none() if args.no_imperfections else OperatorImperfections()
    fields = {f.name for f in dataclasses.fields(OperatorImperfections)}
    changes: dict[str, float] = {}
    for item in args.imperfection:
        key, sep, value = item.partition("=")
        if not sep or key not in fields:
            raise ConfigError(
                f"--imperfection {item!r}; expected KEY=VALUE with KEY one of {sorted(fields)}"
            )
        try:
            changes[key] = float(value)
        except ValueError:
            raise ConfigError(f"--imperfection {item!r}: {value!r} is not a number") from None
    return dataclasses.replace(base, **changes)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="stir_in_cup")
    p.add_argument("--method", default="none", help="residual preset")
    p.add_argument("--seed", type=int, default=100, help="operator seed")
    p.add_argument("--trial", type=int, default=-1, help="trial index (-1: nominal physics)")
    p.add_argument("--physics-seed", type=int, default=1)
    p.add_argument("--every", type=int, default=15, help="print every N ticks")
    p.add_argument("--max-s", type=float, default=None, help="stop after this many s")
    p.add_argument("--shots", default="", help="times [s] to save frames at, comma-separated")
    p.add_argument("--look", default="0.32,0.05,0.8", help="camera target x,y,z [m]")
    p.add_argument("--view", default="0.8,200,-25", help="camera distance [m], azimuth, elevation")
    p.add_argument("--out", type=Path, default=Path("outputs/trace"))
    p.add_argument("--fps", type=int, default=30)
    p.add_argument("--no-imperfections", action="store_true", help="a perfect operator")
    p.add_argument(
        "--imperfection",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="set one OperatorImperfections field (after --no-imperfections), repeatable",
    )
    p.add_argument("--contacts", action="store_true", help="list every contact of each object")
    p.add_argument("--retarget-preset", default=None, help="hand retargeting preset")
    args = p.parse_args()
    imperfections = _imperfections(args)
    shots = [float(x) for x in args.shots.split(",") if x]
    look = [float(x) for x in args.look.split(",")]
    if len(look) != 3:
        raise ConfigError(f"--look is {args.look!r}; expected x,y,z [m]")

    from dexteleop.collector import DexTeleopQuest, DexTeleopQuestConfig
    from dexteleop.configs.residual import residual_preset
    from dexteleop.evaluation.nominal_trajectory import evaluation_robot_config
    from dexteleop.robots import DexTeleopBimanual
    from dexteleop.tasks.scripted_task_operator import show_scene

    fps = args.fps
    teleop_cfg = DexTeleopQuestConfig(source="scripted", fps=fps)
    teleop_cfg.residual = residual_preset(args.method, control_rate_hz=float(fps))
    teleop_cfg.scripted.task = args.task
    teleop_cfg.scripted.seed = args.seed
    if args.retarget_preset is not None:
        teleop_cfg.retarget_preset = args.retarget_preset
    cpu0 = time.process_time()
    with (
        DexTeleopBimanual(evaluation_robot_config(args.task, fps)) as robot,
        DexTeleopQuest(teleop_cfg) as teleop,
    ):
        task = robot.sim.task
        task.set_trial(None if args.trial < 0 else args.trial, args.physics_seed)
        robot.reset()
        teleop.prepare_episode(task.initial_keypoints())
        source = teleop.source
        source.imperfections = imperfections
        source.reset()
        script = source.script
        ticks = round(fps * (script.duration + 1.0))
        if args.max_s is not None:
            ticks = min(ticks, round(fps * args.max_s))
        sim = robot.sim
        renderer = camera = None
        if shots:
            from PIL import Image

            args.out.mkdir(parents=True, exist_ok=True)
            renderer = mujoco.Renderer(sim.model, 360, 480)
            camera = mujoco.MjvCamera()
            camera.lookat[:] = look
            camera.distance, camera.azimuth, camera.elevation = (
                float(v) for v in args.view.split(",")
            )
        for k in range(ticks):
            teleop.send_feedback(robot.get_observation())
            show_scene(teleop.source, task, sim.model, sim.data)
            robot.send_action(teleop.get_action())
            t = k / fps
            if renderer is not None and any(abs(t - s) < 0.5 / fps for s in shots):
                renderer.update_scene(sim.data, camera)
                Image.fromarray(renderer.render()).save(args.out / f"{args.task}_{t:05.2f}.png")
            if k % args.every:
                continue
            state = task.state(sim.model, sim.data)
            phases = " ".join(f"{s}:{script.label_at(s, t)}" for s in ("left", "right"))
            parts = [f"{t:5.1f}s {phases} ncon={sim.data.ncon}"]
            for name, obj in state.objects.items():
                parts.append(
                    f"{name} z={obj.pos[2]:.3f} tilt={_tilt(obj.rotation()):.2f} "
                    f"{_contacts(obj.finger_contact)} F={np.round(obj.fingertip_force, 1).tolist()}"
                )
                if args.contacts:
                    body = task.object_bodies()[name]
                    bid = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, body)
                    parts.append(f"{name} contacts: {_object_contacts(sim.model, sim.data, bid)}")
            if "cup" in state.objects and "spoon_tip" in state.points:
                cup = state.objects["cup"]
                tip = cup.rotation().T @ (state.points["spoon_tip"] - cup.pos)
                parts.append(f"tip_in_cup={np.round(tip, 3).tolist()}")
            print(" | ".join(parts), flush=True)
        print(robot.episode_metadata().get("stages"))
    print(f"cpu {time.process_time() - cpu0:.2f} s for {ticks} ticks")


if __name__ == "__main__":
    main()
