"""Render each simulated task at its key stages as PNGs (and optionally a short MP4).

Ball Assembly is played by the scripted joint-space grasp (grasp, lift, carry, place,
release) and the frames where the detector's stages pass are saved. Stir in Cup has no
joint-space script here (the scripted operator drives it through teleoperation); its
start is rendered, plus a *staged* frame with the spoon placed in the cup by setting its
pose, labelled as such.

Usage::

    dexteleop-render-tasks --out renders/
    python -m dexteleop.collector.tracking.scripted.render_stages --out renders/  # same
    dexteleop-render-tasks --out renders/ --video --task ball_assembly

Writes ``<out>/<task>_<stage>.png`` and, with ``--video``, ``<out>/<task>.mp4``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

import dexteleop  # noqa: F401  (sets MUJOCO_GL before mujoco creates a context)
from dexteleop.collector.tracking.scripted.scripted_grasp import (
    BALL_IN_PALM,
    GRASP_PITCH,
    PowerGrasp,
    grasp_waypoints,
    hand_pose,
    interpolate,
    solve_palm_ik,
)
from dexteleop.robots.models.bimanual_scene import build_bimanual_spec
from dexteleop.robots.models.robot_kinematics import RobotKinematics
from dexteleop.robots.sim.bimanual_sim import BimanualSim
from dexteleop.robots.sim.tasks.ball_assembly import BallAssemblyTask
from dexteleop.robots.sim.tasks.stir_in_cup import StirInCupTask
from dexteleop.robots.sim.tasks.task_base import TaskBase
from dexteleop.robots.sim.tasks.task_registry import make_task

FPS = 30


class _Recorder:
    """Renders a free camera aimed at the table; keeps frames for the video."""

    def __init__(
        self, sim: BimanualSim, width: int, height: int, lookat: tuple[float, float, float]
    ) -> None:
        self.sim = sim
        self.renderer = mujoco.Renderer(sim.model, height=height, width=width)
        self.camera = mujoco.MjvCamera()
        self.camera.lookat[:] = lookat
        self.camera.distance, self.camera.azimuth, self.camera.elevation = 0.95, 200.0, -32.0
        self.frames: list[NDArray[np.uint8]] = []

    def frame(self) -> NDArray[np.uint8]:
        self.renderer.update_scene(self.sim.data, self.camera)
        return self.renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()


def _save_png(image: NDArray[np.uint8], path: Path) -> None:
    from PIL import Image

    Image.fromarray(image).save(path)
    print(f"wrote {path}")


def _save_mp4(frames: list[NDArray[np.uint8]], path: Path) -> None:
    import av

    with av.open(str(path), mode="w") as container:
        stream = container.add_stream("libx264", rate=FPS)
        stream.height, stream.width = frames[0].shape[:2]
        stream.pix_fmt = "yuv420p"
        for image in frames:
            for packet in stream.encode(av.VideoFrame.from_ndarray(image, format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    print(f"wrote {path}")


def _sim_for(task: TaskBase) -> BimanualSim:
    spec = build_bimanual_spec()
    task.add_to_spec(spec)
    sim = BimanualSim(spec.compile(), 1.0 / FPS, task=task)
    sim.reset()
    return sim


def ball_assembly_waypoints(
    task: BallAssemblyTask, sim: BimanualSim
) -> list[tuple[float, NDArray[np.float64]]]:
    """Scripted grasp, lift, carry over the holder, lower, release and retreat (right arm)."""
    kin = RobotKinematics.default()
    q0 = sim.joint_positions()
    ball = task.initial_object_poses()["ball"].pos
    wps = grasp_waypoints(kin, q0, "right", ball, lift=0.12)
    q_lifted = wps[-1][1]
    c, s = np.cos(GRASP_PITCH), np.sin(GRASP_PITCH)
    R = (
        np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        @ kin.frame_pose(q0, "right_palm")[:3, :3]
    )
    rest = task.holder_rest_position()
    palm_at = rest - R @ np.asarray(BALL_IN_PALM)
    q_over = solve_palm_ik(kin, q_lifted, "right", palm_at + [0.0, 0.0, 0.06], R)
    q_down = solve_palm_ik(kin, q_over, "right", palm_at + [0.0, 0.0, 0.008], R)
    q_open = hand_pose(q_down, "right", PowerGrasp(), 0.1)
    q_up = solve_palm_ik(kin, q_open, "right", palm_at + [0.0, 0.0, 0.10], R)
    return [*wps, (2.0, q_over), (1.0, q_down), (0.7, q_open), (1.0, q_up), (1.0, q_up)]


def render_ball_assembly(out: Path, width: int, height: int, video: bool) -> None:
    task = make_task("ball_assembly")
    assert isinstance(task, BallAssemblyTask)
    sim = _sim_for(task)
    rec = _Recorder(sim, width, height, lookat=(0.32, -0.13, 0.82))
    _save_png(rec.frame(), out / "ball_assembly_0_start.png")
    detector = task.stage_detector()
    saved = [False, False, False]
    for q in interpolate(ball_assembly_waypoints(task, sim), sim.joint_positions(), 1.0 / FPS):
        sim.step(q)
        detector.update(task.state(sim.model, sim.data))
        image = rec.frame()
        if video:
            rec.frames.append(image)
        result = detector.result()
        for k, passed in enumerate(result.passed):
            if passed and not saved[k]:
                _save_png(image, out / f"ball_assembly_{k + 1}_{result.names[k]}.png")
                saved[k] = True
    print("ball_assembly stages:", detector.result().as_dict())
    if video and rec.frames:
        _save_mp4(rec.frames, out / "ball_assembly.mp4")
    rec.close()
    sim.close()


def render_stir_in_cup(out: Path, width: int, height: int, video: bool) -> None:
    del video  # no rollout to film: see the module docstring
    task = make_task("stir_in_cup")
    assert isinstance(task, StirInCupTask)
    sim = _sim_for(task)
    rec = _Recorder(sim, width, height, lookat=(0.31, 0.02, 0.82))
    _save_png(rec.frame(), out / "stir_in_cup_0_start.png")
    # Staged: the spoon set upright in the cup (pose written, then a few settling steps).
    cup = task.initial_object_poses()["cup"].pos
    qadr = sim.model.jnt_qposadr[sim.model.joint("spoon_free").id]
    sim.data.qpos[qadr : qadr + 3] = cup + np.array([0.012, 0.0, task.preset.cup_wall + 0.002])
    sim.data.qpos[qadr + 3 : qadr + 7] = (1.0, 0.0, 0.0, 0.0)
    mujoco.mj_forward(sim.model, sim.data)
    for _ in range(15):
        sim.step(sim.joint_targets())
    inside = task.stage_detector().tip_inside(
        task.state(sim.model, sim.data).objects["cup"],
        task.state(sim.model, sim.data).points["spoon_tip"],
    )
    print(f"stir_in_cup staged frame: spoon tip inside cup = {inside}")
    _save_png(rec.frame(), out / "stir_in_cup_staged_spoon_in_cup.png")
    rec.close()
    sim.close()


RENDERERS = {"ball_assembly": render_ball_assembly, "stir_in_cup": render_stir_in_cup}


def main(argv: list[str] | None = None) -> None:
    """Command line entry point (``dexteleop-render-tasks``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="output folder for PNGs / MP4")
    parser.add_argument(
        "--task", choices=sorted(RENDERERS), action="append", help="task(s); default all"
    )
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument(
        "--video", action="store_true", help="also write an MP4 of the scripted rollout"
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name in args.task or sorted(RENDERERS):
        RENDERERS[name](args.out, args.width, args.height, args.video)


if __name__ == "__main__":
    main()
