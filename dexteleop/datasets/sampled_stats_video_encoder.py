"""Streaming video encoding that keeps up on a small machine: statistics on sampled frames.

Why: LeRobot's streaming encoder thread updates the running image statistics (histograms
and quantiles per channel) on every frame. For a 640x480 frame that is about 3 ms of the
6.6 ms of CPU the thread spends (x264 ``ultrafast``), so three cameras at 30 Hz spent about
9 ms of every 33 ms tick on statistics. Stock LeRobot's other path (PNG frames encoded at
save time) computes the same statistics on sampled frames (``sample_indices``: 275 of an
1800-frame episode). :class:`SampledStatsVideoEncoder` updates them on every
``stats_stride``-th frame (the first frame included), which samples at least as many for
episodes of 30 s and longer, and hands each frame to PyAV as an array instead of through a
PIL image (one copy less). The video itself is encoded from every frame, as before.

:class:`RecordingDataset` is a ``LeRobotDataset`` whose writer uses this encoder; the files
it writes are stock LeRobot v3 datasets.
"""

from __future__ import annotations

import logging
import queue
import tempfile
import threading
from fractions import Fraction
from pathlib import Path
from typing import Any

import av
import numpy as np
from lerobot.datasets.compute_stats import RunningQuantileStats, auto_downsample_height_width
from lerobot.datasets.lerobot_dataset import LeRobotDataset
from lerobot.datasets.video_utils import (
    DepthEncoderConfig,
    RGBEncoderConfig,
    StreamingVideoEncoder,
    VideoEncoderConfig,
)

logger = logging.getLogger(__name__)

# Frames between statistics updates. At 30 fps, 1800 // 6 = 300 samples for a 60 s episode
# (LeRobot's sampled path: 275) and 100 for 20 s (its minimum: 100).
STATS_STRIDE = 6


class SampledStatsEncoderThread(threading.Thread):
    """Encodes one camera's frames from a queue into an MP4; statistics every ``stride``.

    Puts ``("ok", stats)`` (``RunningQuantileStats.get_statistics()``: per-channel
    statistics of uint8 pixels) or ``("error", message)`` on ``result_queue`` when the
    queue yields ``None`` or ``stop_event`` is set.
    """

    def __init__(
        self,
        video_path: Path,
        fps: int,
        video_encoder: VideoEncoderConfig,
        frame_queue: queue.Queue,
        result_queue: queue.Queue,
        stop_event: threading.Event,
        encoder_threads: int | None = None,
        stride: int = STATS_STRIDE,
    ) -> None:
        super().__init__(daemon=True, name=f"dexteleop-encoder-{video_path.stem}")
        if stride < 1:
            raise ValueError(f"statistics stride {stride}; expected >= 1")
        self.video_path = video_path
        self.fps = fps
        self.video_encoder = video_encoder
        self.frame_queue = frame_queue
        self.result_queue = result_queue
        self.stop_event = stop_event
        self.encoder_threads = encoder_threads
        self.stride = stride
        self.frames = 0
        self.sampled = 0

    def run(self) -> None:
        container: Any = None
        stream: Any = None
        stats = RunningQuantileStats()
        # FFmpeg's own log callback (as LeRobot's encoder threads install it): messages go
        # to stderr filtered by FFmpeg's global level, which ``--verbose`` controls
        # (datasets.ffmpeg_log), without a trip through Python logging per message.
        av.logging.restore_default_callback()
        try:
            while True:
                try:
                    image = self.frame_queue.get(timeout=1.0)
                except queue.Empty:
                    if self.stop_event.is_set():
                        break
                    continue
                if image is None:  # end of episode
                    break
                image = _hwc_uint8(image)
                if container is None:
                    container, stream = self._open(image.shape[1], image.shape[0])
                frame = av.VideoFrame.from_ndarray(image, format="rgb24")
                frame.pts = self.frames
                frame.time_base = Fraction(1, self.fps)
                for packet in stream.encode(frame):
                    container.mux(packet)
                if self.frames % self.stride == 0:
                    small = auto_downsample_height_width(image.transpose(2, 0, 1))
                    stats.update(small.reshape(small.shape[0], -1).T)
                    self.sampled += 1
                self.frames += 1
            if stream is not None:
                for packet in stream.encode():  # flush
                    container.mux(packet)
            if container is not None:
                container.close()
                container = None
            self.result_queue.put(("ok", stats.get_statistics() if self.sampled else None))
        except Exception as e:  # reported to the dataset writer, which raises it
            logger.exception("video encoder for %s failed", self.video_path.name)
            self.result_queue.put(("error", f"{type(e).__name__}: {e}"))
        finally:
            if container is not None:
                container.close()

    def _open(self, width: int, height: int) -> tuple[Any, Any]:
        self.video_path.parent.mkdir(parents=True, exist_ok=True)
        container = av.open(str(self.video_path), "w")
        options = self.video_encoder.get_codec_options(self.encoder_threads, as_strings=True)
        stream = container.add_stream(self.video_encoder.vcodec, self.fps, options=options)
        stream.pix_fmt = self.video_encoder.pix_fmt
        stream.width, stream.height = width, height
        stream.time_base = Fraction(1, self.fps)
        return container, stream


def _hwc_uint8(image: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 from HWC or CHW, uint8 or [0, 1] floats (as LeRobot accepts)."""
    if image.ndim != 3:
        raise ValueError(f"camera image of shape {image.shape}; expected (H, W, 3) or (3, H, W)")
    if image.shape[0] == 3 and image.shape[2] != 3:
        image = image.transpose(1, 2, 0)
    if image.dtype != np.uint8:
        image = (image * 255).astype(np.uint8)
    return np.ascontiguousarray(image)


class SampledStatsVideoEncoder(StreamingVideoEncoder):
    """LeRobot's streaming encoder with :class:`SampledStatsEncoderThread` per RGB camera.

    Depth cameras keep LeRobot's own threads (their quantisation lives there).
    """

    def __init__(self, *args: Any, stats_stride: int = STATS_STRIDE, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if stats_stride < 1:
            raise ValueError(f"stats_stride {stats_stride}; expected >= 1")
        self.stats_stride = stats_stride

    def start_episode(
        self, video_keys: list[str], temp_dir: Path, depth_video_keys: list[str] | None = None
    ) -> None:
        if depth_video_keys:
            super().start_episode(video_keys, temp_dir, depth_video_keys)
            return
        if self._episode_active:
            self.cancel_episode()
        self._dropped_frames.clear()
        for key in video_keys:
            frames: queue.Queue = queue.Queue(maxsize=self.queue_maxsize)
            results: queue.Queue = queue.Queue(maxsize=1)
            stop = threading.Event()
            path = Path(tempfile.mkdtemp(dir=temp_dir)) / f"{key.replace('/', '_')}_streaming.mp4"
            thread = SampledStatsEncoderThread(
                path,
                self.fps,
                self._rgb_encoder,
                frames,
                results,
                stop,
                self._encoder_threads,
                self.stats_stride,
            )
            thread.start()
            self._frame_queues[key] = frames
            self._result_queues[key] = results
            self._threads[key] = thread  # type: ignore[assignment]
            self._stop_events[key] = stop
            self._video_paths[key] = path
        self._episode_active = True


class RecordingDataset(LeRobotDataset):
    """``LeRobotDataset`` whose streaming writer is a :class:`SampledStatsVideoEncoder`."""

    @staticmethod
    def _build_streaming_encoder(
        fps: int,
        rgb_encoder: RGBEncoderConfig | None,
        depth_encoder: DepthEncoderConfig | None,
        encoder_queue_maxsize: int,
        encoder_threads: int | None,
    ) -> StreamingVideoEncoder:
        return SampledStatsVideoEncoder(
            fps=fps,
            rgb_encoder=rgb_encoder,
            depth_encoder=depth_encoder,
            queue_maxsize=encoder_queue_maxsize,
            encoder_threads=encoder_threads,
        )
