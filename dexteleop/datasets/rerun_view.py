"""Rerun views of a recording: robot geometry posed by FK, human hands, tactile, plots, cameras.

Entity layout (see :func:`make_blueprint`):

- ``world/scene``: static table, bench (MuJoCo world geoms); ``world/robot/{capsules,boxes,
  cylinders,spheres}``: the robot's MuJoCo geoms, posed each tick by MuJoCo forward
  kinematics from the 56 measured joints;
- ``world/human/<side>/{joints,bones}``: tracked hand joints in the robot world;
- ``world/tactile/{forces,contacts}``: force arrows at the contact points;
- ``plots/joints/<branch>/<joint>``: ``q_tele`` against ``q_final`` [rad];
- ``plots/force/<tip>``: ``|f|`` with the ``[f_min, f_max]`` window [N];
- ``tactile/deform``: the ten fingertip deformation maps (``robot.tactile.images``) as one
  grey mosaic (:func:`deform_mosaic`), JPEG-compressed like the cameras, at the camera rate
  (an all-blank mosaic right after another is not sent again); ``tactile/deform/tips``
  (static): a labelled outline per tile;
- ``cameras/<camera>``: camera images, JPEG-compressed (``jpeg_quality``) every
  ``image_every``-th tick: raw 640x480 frames would be ~0.9 MB each.

Headless use never waits for a display: :func:`open_recording` writes an ``.rrd`` and/or
serves gRPC for a remote viewer; it spawns a viewer only when asked and a display exists.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from numpy.typing import NDArray

from dexteleop.datasets.teleop_step import TeleopStep
from dexteleop.errors import ConfigError
from dexteleop.models.bimanual_constants import (
    BRANCH_SLICES,
    CONTACT_KEYS,
    DEFORM_KEYS,
    FINGERS,
    FINGERTIPS,
    FORCE_KEYS,
    JOINT_KEYS,
    JOINT_NAMES,
)
from dexteleop.models.bimanual_scene import build_bimanual_spec

logger = logging.getLogger(__name__)

FORCE_ARROW_SCALE = 0.02  # m per N: a 5 N force draws as a 10 cm arrow
TIMELINE = "time"
BRANCHES: dict[str, slice] = {
    "left_arm": slice(0, 6),
    "left_hand": slice(6, 28),
    "right_arm": slice(28, 34),
    "right_hand": slice(34, 56),
}
assert BRANCH_SLICES["left"].stop == 28

# OpenXR hand bones as joint-index chains: wrist -> each finger's tip (palm 0, wrist 1).
HAND_CHAINS: tuple[tuple[int, ...], ...] = (
    (1, 2, 3, 4, 5),
    *((1, *range(s, s + 5)) for s in (6, 11, 16, 21)),
)
_SIDE_COLORS = {"left": (60, 140, 255), "right": (255, 120, 60)}

DEFORM_ENTITY = "tactile/deform"
MOSAIC_GAP = 4  # px between tiles
MOSAIC_FILL = 96  # grey level of the gaps: tells a blank map's black edge from its neighbour's


def deform_mosaic(
    maps: Sequence[NDArray[np.uint8]], gap: int = MOSAIC_GAP, fill: int = MOSAIC_FILL
) -> NDArray[np.uint8]:
    """The ten fingertip deformation maps as one grey image, for a single cheap log call.

    Layout, without drawn labels: map ``k`` (``FINGERTIPS`` order) is the tile at row
    ``k // 5`` (0 the left hand, 1 the right), column ``k % 5`` (thumb, index, middle, ring,
    pinky); with (H, W) maps the tile's top-left pixel is ``(row * (H + gap), col * (W +
    gap))``, the mosaic is ``(2 H + gap, 5 W + 4 gap)`` and the gaps hold level ``fill``.

    Args:
        maps: ten (H, W) or (H, W, C) uint8 maps; channel 0 is used (the level is
            replicated in the channels), level 255 = ``DEFORM_RANGE_MM`` indentation.
        gap: pixels between tiles.
        fill: grey level of the gaps.
    """
    if len(maps) != len(FINGERTIPS):
        raise ValueError(f"{len(maps)} deformation maps; expected {len(FINGERTIPS)}")
    h, w = maps[0].shape[:2]
    cols = len(FINGERS)
    rows = len(FINGERTIPS) // cols
    out = np.full((rows * h + (rows - 1) * gap, cols * w + (cols - 1) * gap), fill, np.uint8)
    for k, m in enumerate(maps):
        r, c = divmod(k, cols)
        y, x = r * (h + gap), c * (w + gap)
        out[y : y + h, x : x + w] = m if m.ndim == 2 else m[..., 0]
    return out


class RobotGeometry:
    """The robot's MuJoCo geoms as Rerun primitives, posed by MuJoCo forward kinematics.

    Args:
        model: a compiled scene with the 56 canonical joints (default: the built-in scene).
    """

    def __init__(self, model: mujoco.MjModel | None = None) -> None:
        if model is None:
            model = build_bimanual_spec().compile()
        self.model = model
        self.data = mujoco.MjData(model)
        joint_ids = [model.joint(n).id for n in JOINT_NAMES]
        self._qpos_idx = model.jnt_qposadr[joint_ids]
        G = mujoco.mjtGeom
        self._kinds: dict[str, NDArray[np.int64]] = {}
        self._static: dict[str, NDArray[np.int64]] = {}
        kind_of = {
            int(G.mjGEOM_CAPSULE): "capsules",
            int(G.mjGEOM_BOX): "boxes",
            int(G.mjGEOM_CYLINDER): "cylinders",
            int(G.mjGEOM_SPHERE): "spheres",
        }
        moving: dict[str, list[int]] = {}
        static: dict[str, list[int]] = {}
        self.skipped = 0
        for g in range(model.ngeom):
            kind = kind_of.get(int(model.geom_type[g]))
            if kind is None:  # planes and meshes are not drawn
                self.skipped += 1
                continue
            (static if model.geom_bodyid[g] == 0 else moving).setdefault(kind, []).append(g)
        self._kinds = {k: np.array(v) for k, v in moving.items()}
        self._static = {k: np.array(v) for k, v in static.items()}

    def _pose(self, geoms: NDArray[np.int64]) -> tuple[NDArray, NDArray]:
        pos = self.data.geom_xpos[geoms].copy()
        quats = np.empty((len(geoms), 4))
        for i, g in enumerate(geoms):
            mujoco.mju_mat2Quat(quats[i], self.data.geom_xmat[g])
        return pos, quats[:, [1, 2, 3, 0]]  # Rerun wants (x, y, z, w)

    def _archetype(self, kind: str, geoms: NDArray[np.int64]) -> Any:
        m = self.model
        pos, quat = self._pose(geoms)
        size = m.geom_size[geoms]
        colors = (np.clip(m.geom_rgba[geoms], 0, 1) * 255).astype(np.uint8)
        if kind == "capsules":
            # Rerun's capsule starts at its first hemisphere centre and runs along local +Z.
            axis = self.data.geom_xmat[geoms].reshape(-1, 3, 3)[:, :, 2]
            return rr.Capsules3D(
                lengths=2 * size[:, 1],
                radii=size[:, 0],
                translations=pos - axis * size[:, 1:2],
                quaternions=quat,
                colors=colors,
            )
        if kind == "cylinders":
            return rr.Cylinders3D(
                lengths=2 * size[:, 1],
                radii=size[:, 0],
                centers=pos,
                quaternions=quat,
                colors=colors,
            )
        if kind == "boxes":
            return rr.Boxes3D(
                half_sizes=size, centers=pos, quaternions=quat, colors=colors, fill_mode="solid"
            )
        return rr.Ellipsoids3D(
            half_sizes=np.repeat(size[:, :1], 3, axis=1),
            centers=pos,
            colors=colors,
            fill_mode="solid",
        )

    def set_joints(self, q: NDArray[np.float64]) -> None:
        """Run forward kinematics at joint positions ``q`` (56,) [rad]."""
        self.data.qpos[self._qpos_idx] = q
        mujoco.mj_kinematics(self.model, self.data)

    def static_archetypes(self) -> dict[str, Any]:
        mujoco.mj_kinematics(self.model, self.data)
        return {k: self._archetype(k, g) for k, g in self._static.items()}

    def archetypes(self, q: NDArray[np.float64]) -> dict[str, Any]:
        """Posed primitives of the moving robot geoms, by kind."""
        self.set_joints(q)
        return {k: self._archetype(k, g) for k, g in self._kinds.items()}


def make_blueprint(cameras: Sequence[str], tactile_images: bool = False) -> rrb.Blueprint:
    """3D robot view and cameras on the left; on the right the fingertip deformation maps
    (with ``tactile_images``) above the force and joint plots."""
    left: list[Any] = [rrb.Spatial3DView(origin="world", name="Robot and hands")]
    if cameras:
        left.append(
            rrb.Horizontal(*[rrb.Spatial2DView(origin=f"cameras/{c}", name=c) for c in cameras])
        )
    joints = rrb.Tabs(
        *[
            rrb.TimeSeriesView(origin=f"plots/joints/{b}", name=f"{b}: q_tele vs q_final [rad]")
            for b in BRANCHES
        ]
    )
    right_views: list[Any] = [
        rrb.TimeSeriesView(origin="plots/force", name="Fingertip force |f| and [f_min, f_max] [N]"),
        joints,
    ]
    if tactile_images:
        right_views.insert(
            0,
            rrb.Spatial2DView(
                origin=DEFORM_ENTITY, name="Fingertip deformation (rows: left, right hand)"
            ),
        )
    right = rrb.Vertical(*right_views)
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(*left, row_shares=[3, 1][: len(left)]), right, column_shares=[3, 2]
        ),
        collapse_panels=True,
    )


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def open_recording(
    app_id: str,
    *,
    rrd_path: str | Path | None = None,
    mode: str = "none",
    url: str | None = None,
    blueprint: rrb.Blueprint | None = None,
) -> tuple[rr.RecordingStream, str | None]:
    """A recording stream with the requested sinks; returns it and the serve URL if any.

    ``mode``: ``none`` (file only), ``auto`` (spawn with a display, else serve), ``spawn``,
    ``serve`` (gRPC server a remote viewer connects to) or ``connect`` (to ``url``).
    Never blocks waiting for a display: ``spawn`` without one falls back to ``serve``.
    """
    rec = rr.RecordingStream(app_id)
    if mode == "auto":
        mode = "spawn" if has_display() else "serve"
    if mode == "spawn" and not has_display():
        logger.warning("no display for a Rerun viewer: serving for a remote viewer instead")
        mode = "serve"
    served = None
    if mode == "serve":
        served = rec.serve_grpc(default_blueprint=blueprint)
        if rrd_path is not None:
            logger.warning("--rrd_path is ignored while serving; save from the viewer instead")
    else:
        sinks: list[Any] = []
        if rrd_path is not None:
            Path(rrd_path).parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(rrd_path)))
        if mode == "spawn":
            rec.spawn(connect=False, default_blueprint=blueprint)
            sinks.append(rr.GrpcSink())
        elif mode == "connect":
            sinks.append(rr.GrpcSink(url) if url else rr.GrpcSink())
        elif mode != "none":
            raise ConfigError(f"viewer mode {mode!r}; expected none, auto, spawn, serve or connect")
        if not sinks:
            raise ConfigError("Rerun recording has no sink: give an .rrd path or a viewer mode")
        rec.set_sinks(*sinks, default_blueprint=blueprint)
    if blueprint is not None:
        rec.send_blueprint(blueprint)
    return rec, served


class RerunView:
    """Logs robot, hands, tactile, commands and cameras to a Rerun recording stream.

    Args:
        rec: the recording stream.
        cameras: camera names (for the blueprint).
        force_window: ``(f_min, f_max)`` [N] drawn with every force series.
        image_every: log images every n-th call of :meth:`log_tick` (images dominate cost).
        geometry: robot geometry (default: the built-in scene).
        fps: tick rate for :meth:`log_tick`'s time line [Hz].
        jpeg_quality: JPEG quality (1-100) of logged camera images; None logs raw RGB.
    """

    def __init__(
        self,
        rec: rr.RecordingStream,
        cameras: Sequence[str] = (),
        force_window: tuple[float, float] = (1.0, 6.0),
        image_every: int = 1,
        geometry: RobotGeometry | None = None,
        fps: int = 30,
        jpeg_quality: int | None = 80,
    ) -> None:
        self.rec = rec
        self.cameras = list(cameras)
        self.f_min, self.f_max = force_window
        self.image_every = image_every
        self.geometry = geometry or RobotGeometry()
        self.fps = fps
        if jpeg_quality is not None and not 1 <= jpeg_quality <= 100:
            raise ConfigError(f"jpeg_quality={jpeg_quality}; expected 1-100 or None (raw)")
        self.jpeg_quality = jpeg_quality
        self.log_s: list[float] = []  # wall time of each log_tick [s] (benchmarks read it)
        # Live ticks buffer the plots' rows and send them as columns twice a second: one
        # call per series instead of 66 log calls per tick.
        self.series_every = max(1, fps // 2)
        self._rows: list[tuple[float, int, NDArray, NDArray, NDArray]] = []
        self._tick = 0
        self._deform_tiles_logged = False
        self._deform_blank = False  # the last mosaic logged had no contact on any map
        self._log_static()

    def _log_static(self) -> None:
        rec = self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for kind, arch in self.geometry.static_archetypes().items():
            rec.log(f"world/scene/{kind}", arch, static=True)
        for branch, sl in BRANCHES.items():
            for name in JOINT_NAMES[sl]:
                rec.log(
                    f"plots/joints/{branch}/{name}",
                    rr.SeriesLines(
                        names=["q_tele", "q_final"], colors=[(90, 170, 255), (255, 90, 90)]
                    ),
                    static=True,
                )
        for tip in FINGERTIPS:
            rec.log(
                f"plots/force/{tip}",
                rr.SeriesLines(
                    names=["|f|", "f_min", "f_max"],
                    colors=[(240, 200, 40), (120, 120, 120), (200, 60, 60)],
                    widths=[2.0, 1.0, 1.0],
                ),
                static=True,
            )

    # -------------------------------------------------------------- pieces
    def set_time(self, t: float, frame: int | None = None) -> None:
        self.rec.set_time(TIMELINE, duration=t)
        if frame is not None:
            self.rec.set_time("frame", sequence=frame)

    def log_robot(self, q: NDArray[np.float64]) -> None:
        for kind, arch in self.geometry.archetypes(np.asarray(q, float)).items():
            self.rec.log(f"world/robot/{kind}", arch)

    def log_tactile(
        self, force: NDArray[np.float64], contact: NDArray[np.float64], series: bool = True
    ) -> None:
        """Force (10, 3) [N] at contact points (10, 3) [m]; plus the force series."""
        force = np.asarray(force, float).reshape(-1, 3)
        contact = np.asarray(contact, float).reshape(-1, 3)
        mag = np.linalg.norm(force, axis=1)
        on = mag > 1e-6
        self.rec.log(
            "world/tactile/forces",
            rr.Arrows3D(
                origins=contact[on], vectors=FORCE_ARROW_SCALE * force[on], colors=(240, 200, 40)
            ),
        )
        self.rec.log(
            "world/tactile/contacts", rr.Points3D(contact, radii=0.004, labels=list(FINGERTIPS))
        )
        if not series:
            return
        for tip, m in zip(FINGERTIPS, mag, strict=True):
            self.rec.log(f"plots/force/{tip}", rr.Scalars([m, self.f_min, self.f_max]))

    def log_command(self, q_tele: NDArray[np.float64], q_final: NDArray[np.float64]) -> None:
        for branch, sl in BRANCHES.items():
            for name, a, b in zip(JOINT_NAMES[sl], q_tele[sl], q_final[sl], strict=True):
                self.rec.log(f"plots/joints/{branch}/{name}", rr.Scalars([a, b]))

    def log_hands(
        self, joints: NDArray[np.float64], valid: NDArray[np.bool_], root: str = "world/human"
    ) -> None:
        """Hand joints (2, 26, 3) [m]; an untracked hand is cleared."""
        for k, side in enumerate(("left", "right")):
            if not valid[k]:
                self.rec.log(f"{root}/{side}", rr.Clear(recursive=True))
                continue
            p = np.asarray(joints[k], float)
            color = _SIDE_COLORS[side]
            self.rec.log(f"{root}/{side}/joints", rr.Points3D(p, radii=0.005, colors=color))
            self.rec.log(
                f"{root}/{side}/bones",
                rr.LineStrips3D([p[list(c)] for c in HAND_CHAINS], colors=color),
            )

    def log_quality(self, quality: Mapping[str, Any]) -> None:
        """Tracking quality counters of an episode: numbers as scalars, all as text."""
        for k, v in quality.items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                self.rec.log(f"quality/{k}", rr.Scalars([float(v)]))
        lines = [f"{k}: {v}" for k, v in quality.items()]
        self.rec.log("quality/summary", rr.TextDocument("\n".join(lines)))

    def log_images(
        self,
        images: Mapping[str, NDArray[np.uint8]],
        jpeg: Mapping[str, bytes] | None = None,
    ) -> None:
        """Camera images; ``jpeg`` holds ready JPEG bytes by camera (encoded elsewhere)."""
        jpeg = jpeg or {}
        for name in {**images, **jpeg}:
            if name in jpeg:
                arch: Any = rr.EncodedImage(contents=jpeg[name], media_type="image/jpeg")
            elif self.jpeg_quality is not None:
                arch = rr.Image(images[name]).compress(jpeg_quality=self.jpeg_quality)
            else:
                arch = rr.Image(images[name])
            self.rec.log(f"cameras/{name}", arch)

    def log_deform(self, maps: Sequence[NDArray[np.uint8]]) -> None:
        """The ten fingertip deformation maps (``FINGERTIPS`` order, uint8) as one mosaic."""
        blank = not any(m.any() for m in maps)
        if blank and self._deform_blank:
            return  # the viewer still shows the last blank mosaic: skip the JPEG encode
        mosaic = deform_mosaic(maps)
        if not self._deform_tiles_logged:
            self._log_deform_tiles(maps[0].shape[:2])
        image = rr.Image(mosaic, color_model="L")
        self.rec.log(
            DEFORM_ENTITY,
            image.compress(jpeg_quality=self.jpeg_quality) if self.jpeg_quality else image,
        )
        self._deform_blank = blank

    def _log_deform_tiles(self, shape: tuple[int, ...]) -> None:
        h, w = shape
        cols = len(FINGERS)
        self.rec.log(
            f"{DEFORM_ENTITY}/tips",
            rr.Boxes2D(
                mins=[
                    ((k % cols) * (w + MOSAIC_GAP), (k // cols) * (h + MOSAIC_GAP))
                    for k in range(len(FINGERTIPS))
                ],
                sizes=[(w, h)] * len(FINGERTIPS),
                labels=list(FINGERTIPS),
                colors=[_SIDE_COLORS[t.split("_")[0]] for t in FINGERTIPS],
            ),
            static=True,
        )
        self._deform_tiles_logged = True

    # ---------------------------------------------------------------- ticks
    def log_tick(
        self,
        observation: Mapping[str, Any],
        step: TeleopStep,
        sent: Any = None,
        jpeg: Mapping[str, bytes] | None = None,
    ) -> None:
        """Log one live control tick (time = tick / fps); ``jpeg``: encoded camera images."""
        t0 = time.perf_counter()
        tick = self._tick
        t = tick / self.fps
        force = np.fromiter((observation[k] for k in FORCE_KEYS), float, len(FORCE_KEYS))
        mag = np.linalg.norm(force.reshape(-1, 3), axis=1)
        self._rows.append((t, tick, np.asarray(step.q_tele), np.asarray(step.q_final), mag))
        if len(self._rows) >= self.series_every:
            self.flush_series()
        # The 3D scene and the cameras at the viewer rate (every image_every-th tick).
        if tick % self.image_every == 0 or jpeg:
            self.set_time(t, tick)
            q = np.fromiter((observation[k] for k in JOINT_KEYS), float, len(JOINT_KEYS))
            contact = np.fromiter((observation[k] for k in CONTACT_KEYS), float, len(CONTACT_KEYS))
            self.log_robot(q)
            self.log_tactile(force, contact, series=False)
            self.log_hands(step.human_joints, step.human_valid)
            if jpeg:
                self.log_images({}, jpeg)
            else:
                self.log_images({c: observation[c] for c in self.cameras if c in observation})
            if DEFORM_KEYS[0] in observation:
                self.log_deform([observation[k] for k in DEFORM_KEYS])
        self._tick += 1
        self.log_s.append(time.perf_counter() - t0)

    def flush_series(self) -> None:
        """Send the buffered plot rows of live ticks (called by :meth:`log_tick`; call once
        more at the end of a session)."""
        rows, self._rows = self._rows, []
        if not rows:
            return
        indexes = [
            rr.TimeColumn(TIMELINE, duration=[r[0] for r in rows]),
            rr.TimeColumn("frame", sequence=[r[1] for r in rows]),
        ]
        q_tele = np.stack([r[2] for r in rows])
        q_final = np.stack([r[3] for r in rows])
        mag = np.stack([r[4] for r in rows])
        for branch, sl in BRANCHES.items():
            for j, name in zip(range(sl.start, sl.stop), JOINT_NAMES[sl], strict=True):
                self.rec.send_columns(
                    f"plots/joints/{branch}/{name}",
                    indexes=indexes,
                    columns=rr.Scalars.columns(
                        scalars=np.column_stack([q_tele[:, j], q_final[:, j]])
                    ),
                )
        window = np.broadcast_to([self.f_min, self.f_max], (len(rows), 2))
        for i, tip in enumerate(FINGERTIPS):
            self.rec.send_columns(
                f"plots/force/{tip}",
                indexes=indexes,
                columns=rr.Scalars.columns(scalars=np.column_stack([mag[:, i], window])),
            )

    def log_frame_arrays(
        self,
        t: float,
        frame: int,
        arrays: Mapping[str, NDArray],
        images: Mapping[str, NDArray[np.uint8]] | None = None,
        deform: Sequence[NDArray[np.uint8]] | None = None,
    ) -> None:
        """Log one dataset frame (``dataset_schema.frame_arrays`` output) at time ``t`` [s];
        ``deform``: the ten fingertip deformation maps, as :meth:`log_deform` takes them."""
        self.set_time(t, frame)
        self.log_robot(arrays["q"])
        self.log_tactile(arrays["force"], arrays["contact"])
        self.log_command(arrays["q_tele"], arrays["q_final"])
        self.log_hands(arrays["human_joints"], arrays["human_valid"])
        if images:
            self.log_images(images)
        if deform is not None:
            self.log_deform(deform)
