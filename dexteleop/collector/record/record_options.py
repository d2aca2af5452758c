"""The options of ``dexteleop-record`` but the robot and the teleoperator, and their
checks, without LeRobot: the command checks them before it imports LeRobot and torch.
:class:`~dexteleop.collector.record.record_config.DexTeleopRecordConfig` adds the robot
and the teleoperator (LeRobot's registries)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from dexteleop.errors import ConfigError
from dexteleop.realtime_priority import CONTROL_RT_PRIORITY

DISPLAY_MODES = ("auto", "spawn", "serve", "connect")


@dataclass
class RecordDatasetConfig:
    """Where and how episodes are written.

    Attributes:
        repo_id: dataset id ``user/name`` (used as is: no time stamp is appended).
        root: dataset folder; default ``outputs/datasets/<repo_id>``.
        fps: recording and control rate [Hz]; must equal ``--robot.fps``.
        num_episodes: episodes to record (re-recorded ones do not count).
        episode_time_s: length of an episode unless ended early [s].
        reset_time_s: time between episodes for resetting the scene [s].
        single_task: task text stored with every frame; default: the sim task's instruction.
        vcodec: video codec (``h264`` keeps up on a CPU; ``libsvtav1`` is LeRobot's default).
        streaming_encoding: encode video during the episode (near-instant saves).
        encoder_threads: threads per video encoder (None: codec default).
        push_to_hub: upload with LeRobot's ``push_to_hub`` when recording ends.
        private: create the Hub repository as private.
        tags: Hub dataset card tags.
    """

    repo_id: str = "local/dexteleop"
    root: Path | None = None
    fps: int = 30
    num_episodes: int = 2
    episode_time_s: float = 60.0
    reset_time_s: float = 10.0
    single_task: str = ""
    vcodec: str = "h264"
    streaming_encoding: bool = True
    encoder_threads: int | None = None
    push_to_hub: bool = False
    private: bool = False
    tags: list[str] | None = None

    def resolved_root(self) -> Path:
        return Path(self.root) if self.root is not None else Path("outputs/datasets") / self.repo_id


@dataclass
class RecordOptions:
    """``dexteleop-record`` options.

    Attributes:
        dataset: dataset options.
        resume: continue an existing dataset at ``--dataset.root`` (repairs a crashed one).
        display_data: stream to a Rerun viewer while recording.
        display_mode: ``auto`` (spawn with a display, else serve), ``spawn``, ``serve``
            (gRPC server for a remote viewer) or ``connect`` (to ``display_url``).
        display_url: viewer URL for ``connect`` (``rerun+http://host:9876/proxy``).
        rrd_path: also write everything shown to this ``.rrd`` file.
        display_image_every: log camera images every n-th tick (images dominate the cost;
            3 at 30 Hz is a 10 Hz viewer rate).
        display_jpeg_quality: JPEG quality (1-100) of the camera images sent to Rerun; 0 sends
            raw RGB (about 0.9 MB per 640x480 image).
        async_cameras: render the simulated cameras in a worker process off the control path
            (false: render inside the control tick, as stock ``lerobot-record`` does).
        realtime: keep the control tick on time: the control thread runs real-time
            (``realtime_priority``) where permitted, the render worker, frame sink and
            encoder threads run at a lower priority (nice +5), the GIL switch interval is
            1 ms, and full garbage collections wait for the end of each episode.
        helper_nice: with ``realtime``, the nice increment of the render worker, frame sink
            and encoders (0: the control thread's priority).
        realtime_priority: with ``realtime``, the control thread's real-time (``SCHED_FIFO``)
            priority during episodes and resets, 1-99, where the user may (root,
            ``CAP_SYS_NICE`` or an ``rtprio`` limit; otherwise it runs at normal priority and
            says so once); 0 asks for none.
        verbose: print the video encoder's own statistics (libx264 prints ~25 lines per
            stream and episode); otherwise FFmpeg logs only errors.
        keyboard: read keys (right/n next, left/r re-record, esc/q stop) when a TTY exists.
        status_line: print the live status line.
        save_untracked_episodes: save episodes in which no tick had a tracked hand (by
            default they are set aside: MCAP kept in ``raw/interrupted/``, not in the dataset).
    """

    dataset: RecordDatasetConfig = field(default_factory=RecordDatasetConfig)
    resume: bool = False
    display_data: bool = False
    display_mode: str = "auto"
    display_url: str | None = None
    rrd_path: Path | None = None
    display_image_every: int = 3
    display_jpeg_quality: int = 80
    async_cameras: bool = True
    realtime: bool = True
    helper_nice: int = 5
    realtime_priority: int = CONTROL_RT_PRIORITY
    verbose: bool = False
    keyboard: bool = True
    status_line: bool = True
    save_untracked_episodes: bool = False

    def __post_init__(self) -> None:
        if not 0 <= self.helper_nice <= 19:
            raise ConfigError(
                f"helper_nice={self.helper_nice}; expected a nice increment in [0, 19]"
            )
        if not 0 <= self.realtime_priority <= 99:
            raise ConfigError(
                f"realtime_priority={self.realtime_priority}; expected a SCHED_FIFO priority "
                "in [1, 99], or 0 for normal scheduling"
            )
        d = self.dataset
        if not 1 <= d.fps <= 1000:
            raise ConfigError(f"dataset.fps={d.fps}; expected an integer rate in [1, 1000] Hz")
        # The robot is a field of the full config (a LeRobot registry); checked here when known.
        robot_fps = getattr(getattr(self, "robot", None), "fps", d.fps)
        if robot_fps != d.fps:
            raise ConfigError(
                f"dataset.fps={d.fps} but robot.fps={robot_fps}; they must be equal (one frame "
                "per control tick)"
            )
        if d.num_episodes < 1:
            raise ConfigError(f"dataset.num_episodes={d.num_episodes}; expected >= 1")
        if d.episode_time_s <= 0 or d.reset_time_s < 0:
            raise ConfigError(
                f"dataset.episode_time_s={d.episode_time_s} must be > 0 and "
                f"dataset.reset_time_s={d.reset_time_s} >= 0"
            )
        if "/" not in d.repo_id:
            raise ConfigError(f"dataset.repo_id={d.repo_id!r}; expected 'user/name'")
        if self.display_mode not in DISPLAY_MODES:
            raise ConfigError(
                f"display_mode={self.display_mode!r}; expected one of {DISPLAY_MODES}"
            )
        if self.display_mode == "connect" and not self.display_url:
            raise ConfigError("display_mode='connect' needs --display_url")
        if not 0 <= self.display_jpeg_quality <= 100:
            raise ConfigError(
                f"display_jpeg_quality={self.display_jpeg_quality}; expected 1-100, or 0 for raw"
            )
        if self.display_image_every < 1:
            raise ConfigError(f"display_image_every={self.display_image_every}; expected >= 1")
