"""Scripted demonstrations at scale: varied layouts, the whole pipeline, successes kept.

:class:`DemonstrationCollector` runs ``dexteleop-collect`` (:class:`CollectOptions`). Each
worker process owns a shard dataset and the attempts ``k = w, w + W, w + 2W, ...`` (worker
``w`` of ``W``): it lays the table out as trial ``k`` (``task.set_trial(k, scene_seed,
vary_start=True)``: start poses and physics), lets the scripted operator (seed
``operator_seed + k``) plan from the layout it sees and teleoperate through arm IK,
retargeting and the residual, unpaced (simulated time, as fast as the machine runs),
records every tick as the recorder does, and keeps the episode only if every stage
passed. The split of attempts and the per-worker quotas depend on the options alone, so
a collection is reproducible. The shards are merged with LeRobot's ``aggregate_datasets``;
the merge's ``meta/dexteleop.json`` holds the kept and discarded counts.
"""

from __future__ import annotations

import json
import logging
import multiprocessing
import os
import shutil
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from dexteleop.errors import ConfigError
from dexteleop.policies.collect_options import CollectOptions

logger = logging.getLogger(__name__)

COLLECTION_KEY = "collection"
"""Key of the collection summary in ``meta/dexteleop.json``."""


@dataclass
class ShardReport:
    """What one worker collected.

    Attributes:
        worker: worker index.
        root: its shard dataset (None when it kept nothing).
        kept: attempt indices kept, in order.
        discarded: attempt indices discarded, with the stages they passed.
        ticks: control ticks simulated, kept and discarded episodes together.
        attempt_s: wall time of each attempt, its save or discard included [s].
        wall_s: the worker's wall time [s].
    """

    worker: int
    root: Path | None
    kept: list[int] = field(default_factory=list)
    discarded: list[dict[str, Any]] = field(default_factory=list)
    ticks: int = 0
    attempt_s: list[float] = field(default_factory=list)
    wall_s: float = 0.0


@dataclass
class CollectionReport:
    """What a collection did (also written to ``meta/dexteleop.json``)."""

    root: Path
    num_demonstrations: int
    attempts: int
    discarded: int
    wall_s: float
    ticks: int
    shards: list[ShardReport]
    requested: int

    @property
    def complete(self) -> bool:
        """Whether the requested number was kept before the attempt cap."""
        return self.num_demonstrations >= self.requested

    @property
    def yield_rate(self) -> float:
        """Kept per attempt."""
        return self.num_demonstrations / max(self.attempts, 1)

    def summary(self, opts: CollectOptions) -> dict[str, Any]:
        """The JSON summary of the collection."""
        return {
            "kept": self.num_demonstrations,
            "requested": self.requested,
            "complete": self.complete,
            "discarded": self.discarded,
            "attempts": self.attempts,
            "yield": round(self.yield_rate, 4),
            "kept_attempts": sorted(k for s in self.shards for k in s.kept),
            "discarded_attempts": sorted(
                (d for s in self.shards for d in s.discarded), key=lambda d: d["attempt"]
            ),
            "wall_s": round(self.wall_s, 2),
            "simulated_s": round(self.ticks / opts.fps, 2),
            "options": _options_dict(opts),
        }


def _options_dict(opts: CollectOptions) -> dict[str, Any]:
    d = asdict(opts)
    d["root"] = str(opts.resolved_root())
    d["cameras"] = {n: [c.width, c.height] for n, c in opts.cameras.items()}
    return d


def worker_quotas(num_demonstrations: int, workers: int) -> list[int]:
    """Demonstrations each worker keeps: an even split, the first ones take the remainder."""
    base, extra = divmod(num_demonstrations, workers)
    return [base + (w < extra) for w in range(workers)]


def worker_attempts(worker: int, workers: int, attempt_limit: int) -> range:
    """The attempt indices worker ``worker`` may use (interleaved, disjoint across workers)."""
    return range(worker, attempt_limit, workers)


class DemonstrationCollector:
    """Collects ``opts.num_demonstrations`` successful scripted demonstrations."""

    def __init__(self, opts: CollectOptions) -> None:
        self.opts = opts
        self.root = opts.resolved_root()

    def run(self, worker_setup: Callable[[int], None] | None = None) -> CollectionReport:
        """Collect, merge and write the summary; returns the report (``complete`` False
        when the attempt cap ran out first: the kept demonstrations are merged all the
        same). Raises :class:`ConfigError` when none was kept.

        Args:
            worker_setup: called with the worker index in each worker process before it
                collects (a picklable module-level callable; with one worker, in this
                process), e.g. to perturb what the robot executes in a study.
        """
        opts = self.opts
        if self.root.exists():
            raise ConfigError(
                f"dataset folder {str(self.root)!r} already exists; choose another --root"
            )
        workers = min(opts.workers, opts.num_demonstrations)
        shard_dir = self.root.with_name(self.root.name + ".shards")
        shutil.rmtree(shard_dir, ignore_errors=True)
        quotas = worker_quotas(opts.num_demonstrations, workers)
        jobs = [
            (worker_setup, opts, w, workers, quotas[w], shard_dir / f"worker_{w}")
            for w in range(workers)
        ]
        t0 = time.perf_counter()
        if workers == 1:
            shards = [_setup_and_collect(*jobs[0])]
        else:
            # Spawned, not forked: a fork of a process with threads (torch's, a test
            # runner's) can inherit a held lock and hang.
            spawn = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(workers, mp_context=spawn) as pool:
                shards = list(pool.map(_setup_and_collect, *zip(*jobs, strict=True)))
        kept = sum(len(s.kept) for s in shards)
        if kept == 0:
            shutil.rmtree(shard_dir, ignore_errors=True)
            raise ConfigError(
                f"kept 0 of {opts.num_demonstrations} demonstrations in "
                f"{opts.attempt_limit} attempts; raise --max_attempts or lower "
                "--operator_scale"
            )
        # Short of the count (the attempt cap ran out): the kept ones are merged all the
        # same, hours of collection are not left in shards, and the summary says so.
        merge_shards([s.root for s in shards if s.root is not None], self.root, opts.repo_id)
        shutil.rmtree(shard_dir, ignore_errors=True)
        report = CollectionReport(
            root=self.root,
            num_demonstrations=kept,
            attempts=sum(len(s.kept) + len(s.discarded) for s in shards),
            discarded=sum(len(s.discarded) for s in shards),
            wall_s=time.perf_counter() - t0,
            ticks=sum(s.ticks for s in shards),
            shards=shards,
            requested=opts.num_demonstrations,
        )
        info_path = self.root / "meta" / "dexteleop.json"
        info = json.loads(info_path.read_text())
        info[COLLECTION_KEY] = report.summary(opts)
        info_path.write_text(json.dumps(info, indent=2))
        return report


def make_demonstrator(opts: CollectOptions) -> tuple[Any, Any, Any]:
    """The simulated robot (with the objects' poses), the scripted teleoperator and the
    operator's imperfections of a collection, not connected yet."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from dexteleop.collector import DexTeleopQuest, DexTeleopQuestConfig
    from dexteleop.configs.residual import residual_preset
    from dexteleop.evaluation.method_spec import operator_imperfections
    from dexteleop.robots import DexTeleopBimanual
    from dexteleop.robots.config_dexteleop_bimanual import DexTeleopBimanualConfig

    robot_cfg = DexTeleopBimanualConfig(
        fps=opts.fps, cameras=dict(opts.cameras), task=opts.task, object_state=True
    )
    teleop_cfg = DexTeleopQuestConfig(source="scripted", fps=opts.fps)
    teleop_cfg.residual = residual_preset(opts.residual, control_rate_hz=float(opts.fps))
    teleop_cfg.scripted.task = opts.task
    teleop_cfg.scripted.seed = opts.operator_seed
    imperfections = operator_imperfections({"scale": opts.operator_scale}, enabled=True)
    return DexTeleopBimanual(robot_cfg), DexTeleopQuest(teleop_cfg), imperfections


def _setup_and_collect(
    worker_setup: Callable[[int], None] | None,
    opts: CollectOptions,
    worker: int,
    workers: int,
    quota: int,
    root: Path,
) -> ShardReport:
    """:func:`collect_shard` after the caller's per-worker setup (if any)."""
    if worker_setup is not None:
        worker_setup(worker)
    return collect_shard(opts, worker, workers, quota, root)


def collect_shard(
    opts: CollectOptions, worker: int, workers: int, quota: int, root: Path
) -> ShardReport:
    """Worker ``worker``'s share: attempts until ``quota`` demonstrations are kept."""
    from dexteleop.datasets.dataset_schema import DatasetSchema
    from dexteleop.datasets.episode_writer import EpisodeWriter
    from dexteleop.datasets.ffmpeg_log import quiet_libraries

    t0 = time.perf_counter()
    quiet_libraries()
    report = ShardReport(worker, None)
    robot, teleop, imperfections = make_demonstrator(opts)
    root.parent.mkdir(parents=True, exist_ok=True)
    residual = teleop.config.residual
    with robot, teleop:
        writer = EpisodeWriter(
            opts.repo_id,
            root,
            DatasetSchema.from_robot_config(robot.config),
            opts.fps,
            robot_type=robot.name,
            vcodec=opts.vcodec,
            dataset_info={
                "force_window": [residual.f_min, residual.f_max],
                "task": robot.sim.task.instruction,
            },
            # A shard is generated data: a killed collection is run again, so the
            # per-episode commit (about 2 s an episode) is not needed.
            durable=False,
        )
        try:
            for k in worker_attempts(worker, workers, opts.attempt_limit):
                if len(report.kept) >= quota:
                    break
                t_attempt = time.perf_counter()
                passed, ticks, extra = run_attempt(opts, robot, teleop, writer, imperfections, k)
                report.ticks += ticks
                if all(passed.values()):
                    writer.save_episode(extra)
                    report.kept.append(k)
                else:
                    writer.discard_episode()
                    report.discarded.append({"attempt": k, "stages": passed})
                report.attempt_s.append(time.perf_counter() - t_attempt)
                logger.info(
                    "worker %d attempt %d: %s (%d/%d kept)",
                    worker,
                    k,
                    "kept" if all(passed.values()) else f"discarded {passed}",
                    len(report.kept),
                    quota,
                )
        finally:
            writer.close()
    report.root = root if report.kept else None
    report.wall_s = time.perf_counter() - t0
    return report


def run_attempt(
    opts: CollectOptions,
    robot: Any,
    teleop: Any,
    writer: Any,
    imperfections: Any,
    k: int,
) -> tuple[dict[str, bool], int, dict[str, Any]]:
    """One demonstration attempt, recorded into the writer's open episode (``writer``
    None: not recorded); returns the stages passed, the ticks run and the episode's
    metadata."""
    from dexteleop.evaluation.nominal_trajectory import scripted_tick_cap
    from dexteleop.tasks.scripted_task_operator import show_scene

    task = robot.sim.task
    task.set_trial(k, opts.scene_seed, vary_start=True)
    robot.reset()
    # The operator plans from the table as laid out (what a person sees), seed + k.
    teleop.prepare_episode(robot.scene_layout(), seed_offset=k)
    source = teleop.source
    source.imperfections = imperfections
    source.reset()  # the imperfections apply from the first sample
    cap = scripted_tick_cap(source, imperfections, opts.fps)  # as the evaluation's recording
    tail = max(round(opts.fps * opts.tail_s), 1)
    ticks = 0
    while ticks < cap and tail > 0:
        obs = robot.get_observation()
        teleop.send_feedback(obs)
        show_scene(source, task, robot.sim.model, robot.sim.data)
        action = teleop.get_action()
        if writer is not None:
            writer.add_frame(obs, teleop.last_step, task.instruction)
        robot.send_action(action)
        ticks += 1
        if source.finished:
            tail -= 1
    meta = robot.episode_metadata()
    stages = meta.get("stages", {}).get("stages", {})
    passed = {name: bool(s["passed"]) for name, s in stages.items()}
    extra = {
        **meta,
        "attempt": k,
        "operator": {"seed": opts.operator_seed + k, "scale": opts.operator_scale},
        "residual": opts.residual,
        "retries": dict(getattr(source, "retries", {})),
    }
    return passed, ticks, extra


def merge_shards(shards: list[Path], root: Path, repo_id: str) -> None:
    """Merge shard datasets into ``root`` with LeRobot's ``aggregate_datasets``, then the
    dexteleop metadata: the episode records (re-indexed) and their MCAP files."""
    from dexteleop.datasets.episode_writer import (
        DATASET_JSON,
        EPISODES_JSONL,
        mcap_relpath,
        read_episode_records,
    )

    if len(shards) == 1:
        shutil.move(str(shards[0]), root)
        return
    from lerobot.datasets.aggregate import aggregate_datasets

    from dexteleop.datasets.ffmpeg_log import quiet_libraries

    quiet_libraries()
    # LeRobot's merge logs each step and shows tqdm bars: quiet unless asked.
    logging.getLogger("lerobot.datasets.aggregate").setLevel(logging.WARNING)
    os.environ.setdefault("TQDM_DISABLE", "1")
    aggregate_datasets([repo_id] * len(shards), repo_id, roots=shards, aggr_root=root)
    shutil.copy(shards[0] / DATASET_JSON, root / DATASET_JSON)
    (root / "raw").mkdir(exist_ok=True)
    index = 0
    with open(root / EPISODES_JSONL, "w") as out:
        for shard in shards:
            for record in read_episode_records(shard):
                src = shard / record["mcap"]
                record["episode_index"] = index
                record["mcap"] = mcap_relpath(index)
                if src.is_file():
                    shutil.move(str(src), root / record["mcap"])
                out.write(json.dumps(record) + "\n")
                index += 1
