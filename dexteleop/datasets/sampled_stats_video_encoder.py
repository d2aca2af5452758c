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

Grey streams (the fingertip deformation maps ``observation.tactile.deform.*``: one level
written into all three channels) are encoded from their one grey plane, by one codec
thread, the ten of them in one encoder thread; statistics from channel 0 on every second row and
column (120 x 120 of a 240 x 240 map, as many pixels as LeRobot samples of a 640 x 480
camera), repeated for the three channels. Their three channels are equal, so this is the
per-channel statistics of the subsample; full 3-channel statistics of ten 240 x 240 maps
(LeRobot does not downsample below 300 px) cost about 15 ms per map and sample, which is
more than the two cores of a small recording PC have to spare at 30 Hz.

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

from dexteleop.datasets.dataset_schema import DEFORM_PREFIX

logger = logging.getLogger(__name__)

# Frames between statistics updates. At 30 fps, 1800 // 6 = 300 samples for a 60 s episode
# (LeRobot's sampled path: 275) and 100 for 20 s (its minimum: 100).
STATS_STRIDE = 6


class StreamEncoder:
    """One video stream: frames into an MP4, statistics every ``stride``-th frame.

    Args:
        video_path: the MP4 to write.
        fps: frame rate [Hz].
        video_encoder: codec settings.
        encoder_threads: threads of the codec (None: its default).
        stride: frames between statistics updates.
        grey: a grey stream (three equal channels): statistics from channel 0 on every
            second row and column, repeated for the three channels (see the module
            docstring).
    """

    def __init__(
        self,
        video_path: Path,
        fps: int,
        video_encoder: VideoEncoderConfig,
        encoder_threads: int | None = None,
        stride: int = STATS_STRIDE,
        grey: bool = False,
    ) -> None:
        if stride < 1:
            raise ValueError(f"statistics stride {stride}; expected >= 1")
        self.video_path = video_path
        self.fps = fps
        self.video_encoder = video_encoder
        self.encoder_threads = encoder_threads
        self.stride = stride
        self.grey = grey
        self.frames = 0
        self.sampled = 0
        self._stats = RunningQuantileStats()
        self._container: Any = None
        self._stream: Any = None

    def add(self, image: np.ndarray) -> None:
        """Encode one frame (and sample its statistics on the stride)."""
        image = _hwc_uint8(image)
        if self._container is None:
            self._open(image.shape[1], image.shape[0])
        if self.grey:
            # One plane in: the conversion to the codec's YUV is then a copy of the luma
            # plane, half the encoder's time for a 240 x 240 map (vs. from RGB).
            frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(image[..., 0]), format="gray")
        else:
            frame = av.VideoFrame.from_ndarray(image, format="rgb24")
        frame.pts = self.frames
        frame.time_base = Fraction(1, self.fps)
        for packet in self._stream.encode(frame):
            self._container.mux(packet)
        if self.frames % self.stride == 0:
            if self.grey:
                self._stats.update(_grey_sample(image))
            else:
                small = auto_downsample_height_width(image.transpose(2, 0, 1))
                self._stats.update(small.reshape(small.shape[0], -1).T)
            self.sampled += 1
        self.frames += 1

    def finish(self) -> dict[str, np.ndarray] | None:
        """Flush and close the MP4; the statistics (None without a sampled frame)."""
        if self._stream is not None:
            for packet in self._stream.encode():
                self._container.mux(packet)
        self.close()
        result = self._stats.get_statistics() if self.sampled else None
        if result is not None and self.grey:
            result = {k: v if k == "count" else np.repeat(v, 3) for k, v in result.items()}
        return result

    def close(self) -> None:
        if self._container is not None:
            self._container.close()
            self._container = None

    def _open(self, width: int, height: int) -> None:
        self.video_path.parent.mkdir(parents=True, exist_ok=True)
        container = av.open(str(self.video_path), "w")
        options = self.video_encoder.get_codec_options(self.encoder_threads, as_strings=True)
        stream = container.add_stream(self.video_encoder.vcodec, self.fps, options=options)
        stream.pix_fmt = self.video_encoder.pix_fmt
        stream.width, stream.height = width, height
        stream.time_base = Fraction(1, self.fps)
        self._container, self._stream = container, stream


class GroupEncoderThread(threading.Thread):
    """Encodes one or several streams, each from its own frame queue, in one thread.

    The ten fingertip maps share one thread: ten threads each waking per frame cost more
    in thread switches and the interpreter lock than the encoding itself. Frames are
    taken round robin (one per stream per round, as the writer feeds them). Puts
    ``("ok", stats)`` (per-channel statistics of uint8 pixels, or None) or
    ``("error", message)`` on each stream's result queue when its queue yields ``None``,
    or when ``stop_event`` is set.
    """

    def __init__(
        self,
        streams: list[tuple[StreamEncoder, queue.Queue, queue.Queue]],
        stop_event: threading.Event,
        name: str = "",
    ) -> None:
        super().__init__(daemon=True, name=f"dexteleop-encoder-{name}")
        self.streams = streams
        self.stop_event = stop_event

    def run(self) -> None:
        # FFmpeg's own log callback (as LeRobot's encoder threads install it): messages go
        # to stderr filtered by FFmpeg's global level, which ``--verbose`` controls
        # (datasets.ffmpeg_log), without a trip through Python logging per message.
        av.logging.restore_default_callback()
        live = list(range(len(self.streams)))
        failed: str | None = None
        try:
            while live and not failed:
                for i in list(live):
                    encoder, frames, results = self.streams[i]
                    image = self._next(frames)
                    if image is _STOPPED:
                        live = []
                        break
                    if image is None:  # end of this stream's episode
                        results.put(("ok", encoder.finish()))
                        live.remove(i)
                        continue
                    encoder.add(image)
        except Exception as e:  # reported to the dataset writer, which raises it
            logger.exception("video encoder thread %s failed", self.name)
            failed = f"{type(e).__name__}: {e}"
        finally:
            for encoder, _, results in self.streams:
                encoder.close()
                if results.empty() and (failed or self.stop_event.is_set()):
                    results.put(("error", failed) if failed else ("ok", None))

    def _next(self, frames: queue.Queue) -> Any:
        while True:
            try:
                return frames.get(timeout=1.0)
            except queue.Empty:
                if self.stop_event.is_set():
                    return _STOPPED


_STOPPED = object()


class SampledStatsEncoderThread(GroupEncoderThread):
    """One camera's frames from a queue into an MP4; statistics every ``stride``."""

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
        grey: bool = False,
    ) -> None:
        encoder = StreamEncoder(video_path, fps, video_encoder, encoder_threads, stride, grey)
        super().__init__([(encoder, frame_queue, result_queue)], stop_event, video_path.stem)
        self.encoder = encoder

    @property
    def frames(self) -> int:
        return self.encoder.frames

    @property
    def sampled(self) -> int:
        return self.encoder.sampled


def _grey_sample(image: np.ndarray) -> np.ndarray:
    """Pixels (N, 1) of a grey (H, W, 3) frame's channel 0, every second row and column."""
    if not (
        np.array_equal(image[..., 0], image[..., 1])
        and np.array_equal(image[..., 0], image[..., 2])
    ):
        raise ValueError("a grey stream (tactile deformation map) got unequal colour channels")
    return image[::2, ::2, 0].reshape(-1, 1)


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
        grey = [k for k in video_keys if k.startswith(DEFORM_PREFIX)]
        groups = [[k] for k in video_keys if k not in grey] + ([grey] if grey else [])
        for keys in groups:
            stop = threading.Event()
            streams = []
            for key in keys:
                frames: queue.Queue = queue.Queue(maxsize=self.queue_maxsize)
                results: queue.Queue = queue.Queue(maxsize=1)
                path = (
                    Path(tempfile.mkdtemp(dir=temp_dir)) / f"{key.replace('/', '_')}_streaming.mp4"
                )
                encoder = StreamEncoder(
                    path,
                    self.fps,
                    self._rgb_encoder,
                    # x264's thread hand-offs cost more than they save on a 240 x 240 map.
                    1 if key in grey else self._encoder_threads,
                    self.stats_stride,
                    grey=key in grey,
                )
                streams.append((encoder, frames, results))
                self._frame_queues[key] = frames
                self._result_queues[key] = results
                self._stop_events[key] = stop
                self._video_paths[key] = path
            thread = GroupEncoderThread(streams, stop, keys[0] if len(keys) == 1 else "tactile")
            thread.start()
            for key in keys:
                self._threads[key] = thread  # type: ignore[assignment]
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
