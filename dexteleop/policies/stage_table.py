"""Per-stage success over trials, and the markdown table the evaluation tools print.

Each trial contributes a stage result as ``StageResult.as_dict()`` (``{"stages": {name:
{"passed": bool, "independent": bool, ...}}, "success": bool}``). A stage counts for a
trial when it passed and either is scored on its own (``independent``) or the previous
stage counted, as the paper scores its stages. The table follows ``dexteleop-eval``'s
layout (scene, method, stage 1-3 success with a 95 % Wilson interval, tactile force,
trials), with its stage scoring and Wilson intervals (``dexteleop.evaluation.aggregation``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from dexteleop.errors import ConfigError
from dexteleop.evaluation.aggregation import score_stages, wilson_interval


@dataclass(frozen=True)
class StageSuccess:
    """Stage success of one method over its trials.

    Attributes:
        label: method or policy name.
        task: task (scene) name.
        names: stage names, in the task's order.
        passed: trials in which each stage counted.
        successes: trials in which every stage counted.
        trials: number of trials.
        force_mean_n, force_std_n: right-thumb force magnitude over the ticks it touched
            something, all trials pooled [N] (None without contact).
    """

    label: str
    task: str
    names: tuple[str, ...]
    passed: tuple[int, ...]
    successes: int
    trials: int
    force_mean_n: float | None = None
    force_std_n: float | None = None

    @property
    def rates(self) -> tuple[float, ...]:
        """Fraction of trials in which each stage counted."""
        return tuple(p / self.trials if self.trials else 0.0 for p in self.passed)

    @property
    def success_rate(self) -> float:
        """Fraction of trials in which every stage counted."""
        return self.successes / self.trials if self.trials else 0.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "task": self.task,
            "trials": self.trials,
            "stage_success": dict(zip(self.names, self.rates, strict=True)),
            "stage_interval_95": {
                n: wilson_interval(p, self.trials)
                for n, p in zip(self.names, self.passed, strict=True)
            },
            "success_rate": self.success_rate,
            "thumb_force_n": {"mean": self.force_mean_n, "std": self.force_std_n},
        }


def stage_success(
    label: str,
    results: Sequence[Mapping[str, Any]],
    task: str = "",
    forces_n: Sequence[float] = (),
) -> StageSuccess:
    """Tally stage results (``StageResult.as_dict()`` each) of one method's trials;
    ``forces_n``: right-thumb force magnitudes [N] over the in-contact ticks."""
    names: tuple[str, ...] = ()
    passed: list[int] = []
    successes = 0
    for result in results:
        stages = result.get("stages", {})
        if not names:
            names = tuple(stages)
            passed = [0] * len(names)
        if tuple(stages) != names:
            raise ConfigError(
                f"trials of {label!r} have different stages: {list(stages)} vs {list(names)}"
            )
        counted = score_stages(
            [bool(stages[n]["passed"]) for n in names],
            [bool(stages[n].get("independent", False)) for n in names],
        )
        for i, c in enumerate(counted):
            passed[i] += c
        successes += all(counted)
    mean = std = None
    if len(forces_n):
        mean = sum(forces_n) / len(forces_n)
        std = math.sqrt(sum((f - mean) ** 2 for f in forces_n) / len(forces_n))
    return StageSuccess(label, task, names, tuple(passed), successes, len(results), mean, std)


def _pct(successes: int, n: int) -> str:
    if n == 0:
        return "—"
    _, low, high = wilson_interval(successes, n)
    return f"{100 * successes / n:.0f}% [{100 * low:.0f}–{100 * high:.0f}]"


def format_stage_table(rows: Sequence[StageSuccess]) -> str:
    """Markdown, ``dexteleop-eval``'s layout: one row per method, stages 1-3 in columns."""
    if not rows:
        return ""
    width = max(len(r.names) for r in rows)
    head = ["Scene", "Method", *(f"Stage {i + 1}" for i in range(width))]
    head += ["Tactile force ↓ (N)", "trials"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        cells = [row.task, row.label]
        cells += [_pct(p, row.trials) for p in row.passed]
        cells += ["—"] * (width - len(row.passed))
        force = (
            "—" if row.force_mean_n is None else f"{row.force_mean_n:.2f} ± {row.force_std_n:.2f}"
        )
        cells += [force, str(row.trials)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
