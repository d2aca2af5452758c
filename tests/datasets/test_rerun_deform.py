"""Fingertip deformation maps in Rerun: the mosaic layout, ``log_tick`` and ``dexteleop-viz``."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rerun as rr
import rerun.blueprint as rrb
import rerun.experimental as rrx
from PIL import Image

from dexteleop.cli.viz import VizConfig, run
from dexteleop.datasets.dataset_schema import DatasetSchema
from dexteleop.datasets.episode_writer import EpisodeWriter
from dexteleop.datasets.rerun_view import (
    DEFORM_ENTITY,
    MOSAIC_FILL,
    MOSAIC_GAP,
    RerunView,
    deform_mosaic,
    make_blueprint,
)
from dexteleop.datasets.teleop_step import TeleopStep
from dexteleop.models.bimanual_constants import (
    CONTACT_KEYS,
    DEFORM_KEYS,
    FINGERTIPS,
    FORCE_KEYS,
    JOINT_KEYS,
)
from dexteleop.models.sharpa_wave_constants import DEFORM_SHAPE

H, W = DEFORM_SHAPE


def _tile(mosaic: np.ndarray, k: int, h: int, w: int, gap: int = MOSAIC_GAP) -> np.ndarray:
    """Tile ``k`` as the docstring of ``deform_mosaic`` places it (written out, not reused)."""
    row, col = k // 5, k % 5
    return mosaic[row * (h + gap) : row * (h + gap) + h, col * (w + gap) : col * (w + gap) + w]


def test_mosaic_puts_each_map_at_its_documented_tile():
    h, w = 6, 8  # not square: a swapped height and width shows
    # A distinct level per map; half the maps as (H, W, 3) with other levels in channels 1-2.
    maps = [
        np.full((h, w), 10 * (k + 1), np.uint8)
        if k % 2
        else np.dstack([np.full((h, w), 10 * (k + 1), np.uint8), np.full((h, w, 2), 255, np.uint8)])
        for k in range(10)
    ]
    mosaic = deform_mosaic(maps)
    assert mosaic.shape == (2 * h + MOSAIC_GAP, 5 * w + 4 * MOSAIC_GAP)
    assert mosaic.dtype == np.uint8
    covered = np.zeros(mosaic.shape, bool)
    for k, tip in enumerate(FINGERTIPS):
        assert (_tile(mosaic, k, h, w) == 10 * (k + 1)).all(), tip
        _tile(covered, k, h, w)[:] = True
    assert (mosaic[~covered] == MOSAIC_FILL).all()  # the gaps
    assert FINGERTIPS[:5] == tuple(
        f"left_{f}" for f in ("thumb", "index", "middle", "ring", "pinky")
    )
    with pytest.raises(ValueError, match="expected 10"):
        deform_mosaic(maps[:9])


def _observation(maps: list[np.ndarray] | None) -> dict[str, Any]:
    obs: dict[str, Any] = {k: 0.0 for k in (*JOINT_KEYS, *FORCE_KEYS, *CONTACT_KEYS)}
    if maps is not None:
        obs |= dict(zip(DEFORM_KEYS, maps, strict=True))
    return obs


def _step() -> TeleopStep:
    return TeleopStep.passthrough(
        np.zeros(56), human_joints=np.zeros((2, 26, 3)), human_valid=np.array([False, False])
    )


def _entity_paths(rrd: Path) -> set[str]:
    return {str(p) for p in rrx.RrdReader(str(rrd)).store().schema().entity_paths()}


def _mosaics(rrd: Path) -> dict[int, np.ndarray]:
    """The decoded ``tactile/deform`` images of an .rrd by frame number."""
    out: dict[int, np.ndarray] = {}
    for chunk in rrx.RrdReader(str(rrd)).store().stream().to_chunks():
        if str(chunk.entity_path) != "/" + DEFORM_ENTITY:
            continue
        batch = chunk.to_record_batch()
        blobs = batch.column("EncodedImage:blob").to_pylist()
        for frame, blob in zip(batch.column("frame").to_pylist(), blobs, strict=True):
            out[frame] = np.asarray(Image.open(io.BytesIO(bytes(blob[0]))))
    return out


def _planted(levels: dict[int, int]) -> list[np.ndarray]:
    return [np.full((H, W, 3), levels.get(k, 0), np.uint8) for k in range(10)]


def test_log_tick_logs_the_mosaic_and_skips_repeated_blank_ones(tmp_path):
    rrd = tmp_path / "live.rrd"
    rec = rr.RecordingStream("test_deform")
    rec.set_sinks(rr.FileSink(str(rrd)))
    view = RerunView(rec, image_every=1)
    blank = _planted({})
    contact = _planted({3: 200, 7: 120})  # left ring, right middle
    for maps in (blank, blank, blank, contact, blank):
        view.log_tick(_observation(maps), _step())
    rec.flush()
    rec.disconnect()
    assert {"/tactile/deform", "/tactile/deform/tips"} <= _entity_paths(rrd)
    mosaics = _mosaics(rrd)
    # Ticks 1 and 2 repeat the blank mosaic of tick 0: not encoded again.
    assert sorted(mosaics) == [0, 3, 4]
    m = mosaics[3]
    assert m.shape == (2 * H + MOSAIC_GAP, 5 * W + 4 * MOSAIC_GAP)
    for k in range(10):
        expected = {3: 200, 7: 120}.get(k, 0)
        assert abs(float(_tile(m, k, H, W).mean()) - expected) < 3, FINGERTIPS[k]
    assert _tile(mosaics[4], 3, H, W).max() < 10


def test_no_deform_entity_without_maps(tmp_path):
    rrd = tmp_path / "plain.rrd"
    rec = rr.RecordingStream("test_no_deform")
    rec.set_sinks(rr.FileSink(str(rrd)))
    view = RerunView(rec, image_every=1)
    view.log_tick(_observation(None), _step())
    rec.flush()
    rec.disconnect()
    paths = _entity_paths(rrd)
    assert "/world/tactile/forces" in paths
    assert not any(p.startswith("/tactile") for p in paths)


def _views(node: Any) -> list[Any]:
    if isinstance(node, rrb.Blueprint):
        return _views(node.root_container)
    if isinstance(node, rrb.Container):
        return [v for c in node.contents for v in _views(c)]
    return [node]


def test_blueprint_has_a_deform_view_only_with_tactile_images():
    def origins(bp: rrb.Blueprint) -> list[str]:
        return [str(v.origin) for v in _views(bp) if isinstance(v, rrb.Spatial2DView)]

    assert DEFORM_ENTITY in origins(make_blueprint(["head"], tactile_images=True))
    assert DEFORM_ENTITY not in origins(make_blueprint(["head"]))


def _write_deform_dataset(root: Path, repo_id: str, frames: int = 4) -> Path:
    """One episode of ``frames`` frames with deformation maps: tip ``k`` at level
    ``20 (k + 1)`` from frame 1 on (frame 0 blank)."""
    schema = DatasetSchema({}, tactile_images=True)
    with EpisodeWriter(repo_id, root, schema, 30, "dexteleop_bimanual") as w:
        for i in range(frames):
            levels = {k: 20 * (k + 1) for k in range(10)} if i else {}
            w.add_frame(_observation(_planted(levels)), _step(), "press")
        w.save_episode()
    return root


def test_viz_shows_a_datasets_deform_maps(tmp_path):
    root = _write_deform_dataset(tmp_path / "ds", "local/viz_deform")
    rrd = tmp_path / "viz.rrd"
    out = run(VizConfig(repo_id="local/viz_deform", root=root, save=rrd))
    assert out["logged"] == 4
    assert {"/tactile/deform", "/tactile/deform/tips"} <= _entity_paths(rrd)
    mosaics = _mosaics(rrd)
    assert 0 in mosaics and 3 in mosaics
    assert _tile(mosaics[0], 9, H, W).max() < 10
    for k in range(10):
        # Video (and JPEG) coding moves levels by a few steps.
        assert abs(float(_tile(mosaics[3], k, H, W).mean()) - 20 * (k + 1)) < 6, FINGERTIPS[k]
