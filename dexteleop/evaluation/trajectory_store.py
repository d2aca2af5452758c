"""The evaluation's trajectories: recorded once per task and operator setting, then reused.

``<out>/trajectories/<task>__<operator>__<k>.npz`` holds trajectory ``k``: the ``k``-th file
given with ``trajectory``, or a scripted demonstration. With ``choose`` (the default) the
demonstrations are chosen as the paper's was, one an operator succeeded with: operator
seeds are recorded in turn from ``operator_seed`` (with ``record_method`` in the loop)
and trajectory ``k`` is the ``k``-th that passes every stage (after ``choose_tries``
failures in a row, the one with the most stages, marked as not passing). Every try is
logged in ``<task>__<operator>__choice.json`` with the yield (passes per try). Without
``choose`` trajectory ``k`` is operator seed ``operator_seed + k`` whatever its stages. A
cached scripted trajectory is reused only when the same operator recorded it (its
fingerprint: script, operator code, seed, imperfections, tail, rate, tick cap, recording
residual, MuJoCo version).
"""

from __future__ import annotations

import json
import re
import sys
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from dexteleop.configs.residual import residual_preset
from dexteleop.errors import ConfigError
from dexteleop.evaluation.eval_config import EvalConfig
from dexteleop.evaluation.nominal_trajectory import (
    NominalTrajectory,
    load_trajectory,
    operator_fingerprint,
    record_scripted,
)


def safe_name(text: str) -> str:
    """``text`` with every character a file name should not hold replaced by ``_``."""
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", text)


class TrajectoryStore:
    """Trajectories of one run under ``folder``, recorded or loaded as ``cfg`` says."""

    def __init__(self, folder: Path, cfg: EvalConfig) -> None:
        self.folder = folder
        self.cfg = cfg

    def paths(self, task: str, label: str, imp: Any, sources: Sequence[str] | None) -> list[Path]:
        """The ``.npz`` files of ``task`` under operator setting ``label`` (imperfections
        ``imp``), each recorded, chosen or loaded unless a valid cached copy exists."""
        if self.cfg.choose and not sources:
            return self._chosen(task, label, imp)
        count = len(sources) if sources else self.cfg.trajectories
        paths = []
        for k in range(count):
            path = self._path(task, label, k)
            if path.is_file() and not sources:
                self._check_cached(path, task, self.cfg.operator_seed + k, imp)
            if not path.is_file():
                self._record_or_load(path, task, label, k, imp, sources)
            paths.append(path)
        return paths

    def _path(self, task: str, label: str, k: int | str) -> Path:
        return self.folder / f"{safe_name(task)}__{safe_name(label)}__{k}.npz"

    def choice_log(self, task: str, label: str) -> Path:
        """Where the tries behind the chosen demonstrations of ``task`` are logged."""
        return self._path(task, label, "choice").with_suffix(".json")

    def _chosen(self, task: str, label: str, imp: Any) -> list[Path]:
        """Demonstrations that pass every stage, from successive operator seeds."""
        c = self.cfg
        paths = [self._path(task, label, k) for k in range(c.trajectories)]
        log_path = self.choice_log(task, label)
        if log_path.is_file() and all(p.is_file() for p in paths):
            log = json.loads(log_path.read_text())
            chosen = log.get("chosen_seeds", [])
            if len(chosen) == len(paths) and all(
                self._cached_ok(p, task, seed, imp) for p, seed in zip(paths, chosen, strict=True)
            ):
                return paths
        t0 = time.perf_counter()
        self.folder.mkdir(parents=True, exist_ok=True)
        tries: list[dict[str, Any]] = []
        chosen_seeds: list[int] = []
        results = self._recordings(task, imp, c.operator_seed)
        for k, path in enumerate(paths):
            best: tuple[int, NominalTrajectory] | None = None
            for _ in range(c.choose_tries):
                seed, traj = next(results)
                stages = stage_flags(traj)
                passed = bool(stages) and all(stages)
                tries.append({"trajectory": k, "seed": seed, "stages": stages, "passed": passed,
                              "retries": traj.meta.get("retries")})  # fmt: skip
                if best is None or sum(stages) > best[0]:
                    best = (sum(stages), traj)
                if passed:
                    break
            assert best is not None
            traj = best[1]
            traj.meta["chosen"] = {"passed_every_stage": all(stage_flags(traj)), "slot": k}
            traj.save(path)
            chosen_seeds.append(int(traj.meta["operator_seed"]))
        results.close()
        passes = sum(t["passed"] for t in tries)
        log = {
            "task": task,
            "record_method": c.record_method,
            "first_seed": c.operator_seed,
            "choose_tries": c.choose_tries,
            "chosen_seeds": chosen_seeds,
            "tries": tries,
            "passes": passes,
            "yield": passes / len(tries),
        }
        log_path.write_text(json.dumps(log, indent=2) + "\n")
        print(
            f"# {task} [{label}]: {len(paths)} demonstrations chosen from {len(tries)} "
            f"recordings ({passes} passed every stage; {time.perf_counter() - t0:.1f} s)",
            file=sys.stderr,
        )
        return paths

    def _recordings(self, task: str, imp: Any, first_seed: int) -> Iterator[tuple[int, Any]]:
        """``(seed, trajectory)`` for successive seeds, recorded ``workers`` at a time."""
        c = self.cfg
        seed = first_seed
        with ProcessPoolExecutor(max_workers=c.workers) as pool:
            while True:
                seeds = list(range(seed, seed + c.workers))
                jobs = [
                    (task, s, imp, c.tail_s, c.fps, c.max_ticks, c.record_method) for s in seeds
                ]
                yield from zip(seeds, pool.map(_record_one, jobs), strict=True)
                seed += c.workers

    def _cached_ok(self, path: Path, task: str, seed: int, imp: Any) -> bool:
        """Whether ``path`` is still the demonstration of ``seed`` (a stale one is removed)."""
        self._check_cached(path, task, seed, imp)
        return path.is_file()

    def _record_or_load(
        self,
        path: Path,
        task: str,
        label: str,
        k: int,
        imp: Any,
        sources: Sequence[str] | None,
    ) -> None:
        """Trajectory ``k`` of ``task``: loaded from ``sources[k]`` or recorded by the
        scripted operator (seed ``operator_seed + k``), truncated to ``max_ticks``, saved."""
        t0 = time.perf_counter()
        c = self.cfg
        if sources:
            traj = load_trajectory(sources[k], task, c.fps, c.episode)
        else:
            traj = _record_one(
                (task, c.operator_seed + k, imp, c.tail_s, c.fps, c.max_ticks, c.record_method)
            )
        if c.max_ticks is not None and traj.ticks > c.max_ticks:
            traj = NominalTrajectory(
                traj.task, traj.fps, traj.q_tele[: c.max_ticks], traj.source, traj.meta
            )
        traj.save(path)
        print(
            f"# trajectory {task} [{label}] #{k}: {traj.ticks} ticks from "
            f"{traj.source} ({time.perf_counter() - t0:.1f} s)",
            file=sys.stderr,
        )

    def _check_cached(self, path: Path, task: str, seed: int, imp: Any) -> None:
        """A cached scripted trajectory is reused only if the same operator recorded it.

        A changed script or operator code, seed, imperfections, ``--max-ticks`` or MuJoCo
        version makes it stale: a new run records it again; ``--resume`` refuses, since the
        rows already in ``results.csv`` replayed the old one.
        """
        a = self.cfg
        got = NominalTrajectory.load_npz(path).meta.get("operator_fingerprint")
        want = operator_fingerprint(task, seed, imp, a.tail_s, a.fps, a.max_ticks, a.record_method)
        if got == want:
            return
        if a.resume:
            raise ConfigError(
                f"{path} was recorded by another scripted operator (fingerprint {got}; this "
                f"run: {want}): the script, operator code, seed, imperfections, "
                "--max-ticks or MuJoCo version changed since; rerun without --resume in a "
                "new --out"
            )
        print(
            f"# {path.name}: recorded by another operator or MuJoCo version; recording it again",
            file=sys.stderr,
        )
        path.unlink()


def stage_flags(traj: NominalTrajectory) -> list[bool]:
    """Which stages the demonstration passed while it was recorded (task order)."""
    stages = traj.meta.get("recording_stages", {}).get("stages", {})
    return [bool(v["passed"]) for v in stages.values()]


def _record_one(job: tuple[str, int, Any, float, int, int | None, str]) -> NominalTrajectory:
    """One scripted recording (a worker process's job)."""
    task, seed, imp, tail_s, fps, max_ticks, method = job
    residual = residual_preset(method, control_rate_hz=float(fps))
    return record_scripted(task, seed, imp, tail_s, fps, max_ticks=max_ticks, residual=residual)
