"""The recording encoder: every frame in the video, image statistics on sampled frames."""

from __future__ import annotations

import json
import queue
import threading

import av
import numpy as np
import pytest
from lerobot.datasets.video_utils import RGBEncoderConfig
from small_dataset import write_small_dataset

from dexteleop.datasets.sampled_stats_video_encoder import (
    STATS_STRIDE,
    SampledStatsEncoderThread,
    SampledStatsVideoEncoder,
)

FRAMES = 20  # uniform grey frames of value 10 * i


def _decoded_means(path) -> list[float]:
    with av.open(str(path)) as c:
        return [float(f.to_ndarray(format="rgb24").mean()) for f in c.decode(video=0)]


def test_recorded_dataset_uses_it_and_its_statistics_come_from_every_sixth_frame(tmp_path):
    root = write_small_dataset(tmp_path / "ds", "local/stats", episodes=1, frames=FRAMES)

    stats = json.loads((root / "meta/stats.json").read_text())
    (key,) = [k for k in stats if k.endswith("head")]
    sampled = [10 * i for i in range(0, FRAMES, 6)]  # frames 0, 6, 12, 18: 0, 60, 120, 180
    assert STATS_STRIDE == 6
    for ch in range(3):
        assert np.ravel(stats[key]["mean"])[ch] == pytest.approx(np.mean(sampled) / 255, abs=1e-6)
        assert np.ravel(stats[key]["max"])[ch] == pytest.approx(180 / 255, abs=1e-6)
        assert np.ravel(stats[key]["min"])[ch] == pytest.approx(0.0, abs=1e-6)
    assert np.ravel(stats[key]["count"])[0] == 4 * 64 * 48  # pixels of the 4 sampled frames
    (video,) = list((root / "videos").rglob("*.mp4"))
    means = _decoded_means(video)
    assert len(means) == FRAMES  # the video has every frame, not only the sampled ones
    assert means == pytest.approx([10 * i for i in range(FRAMES)], abs=2.0)


def test_encoder_thread_reports_chw_float_frames_and_a_failure(tmp_path):
    frames: queue.Queue = queue.Queue()
    results: queue.Queue = queue.Queue()
    cfg = RGBEncoderConfig(vcodec="h264", preset="ultrafast")
    t = SampledStatsEncoderThread(
        tmp_path / "v.mp4", 30, cfg, frames, results, threading.Event(), stride=2
    )
    t.start()
    for i in range(4):  # CHW floats in [0, 1], as LeRobot also accepts
        frames.put(np.full((3, 32, 48), 0.2 * i, dtype=np.float32))
    frames.put(None)
    t.join(30)
    status, stats = results.get(timeout=5)
    assert status == "ok" and t.frames == 4 and t.sampled == 2  # frames 0 and 2
    assert np.ravel(stats["mean"])[0] == pytest.approx((0 + int(0.4 * 255)) / 2)
    assert _decoded_means(tmp_path / "v.mp4") == pytest.approx([0, 51, 102, 153], abs=2.0)

    bad: queue.Queue = queue.Queue()
    t = SampledStatsEncoderThread(tmp_path / "b.mp4", 30, cfg, bad, results, threading.Event())
    t.start()
    bad.put(np.zeros((32, 48), np.uint8))  # no channel axis
    t.join(30)
    status, message = results.get(timeout=5)
    assert status == "error" and "(32, 48)" in message and "expected (H, W, 3)" in message


def test_stride_below_one_is_refused():
    with pytest.raises(ValueError, match="stats_stride 0"):
        SampledStatsVideoEncoder(fps=30, stats_stride=0)
