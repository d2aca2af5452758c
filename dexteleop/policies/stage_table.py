"""Per-stage success over trials, and the markdown table the evaluation tools print.

Each trial contributes a stage result as ``StageResult.as_dict()`` (``{"stages": {name:
{"passed": bool, ...}}, "success": bool}``); a row of the table is one method or policy.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from dexteleop.errors import ConfigError


@dataclass(frozen=True)
class StageSuccess:
    """Stage success rates of one method over its trials.

    Attributes:
        label: method or policy name.
        names: stage names, in the task's order.
        passed: trials passing each stage.
        successes: trials passing every stage.
        trials: number of trials.
    """

    label: str
    names: tuple[str, ...]
    passed: tuple[int, ...]
    successes: int
    trials: int

    @property
    def rates(self) -> tuple[float, ...]:
        """Fraction of trials passing each stage."""
        return tuple(p / self.trials if self.trials else 0.0 for p in self.passed)

    @property
    def success_rate(self) -> float:
        """Fraction of trials passing every stage."""
        return self.successes / self.trials if self.trials else 0.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "trials": self.trials,
            "stage_success": dict(zip(self.names, self.rates, strict=True)),
            "success_rate": self.success_rate,
        }


def stage_success(label: str, results: Sequence[Mapping[str, Any]]) -> StageSuccess:
    """Tally stage results (``StageResult.as_dict()`` each) of one method's trials."""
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
        for i, name in enumerate(names):
            passed[i] += bool(stages[name]["passed"])
        successes += bool(result.get("success", False))
    return StageSuccess(label, names, tuple(passed), successes, len(results))


def format_stage_table(rows: Sequence[StageSuccess]) -> str:
    """A markdown table: one row per method, one column per stage (rate and count)."""
    if not rows:
        return ""
    names = rows[0].names
    head = ["method", "trials", *(f"stage {i + 1}: {n}" for i, n in enumerate(names)), "all"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        cells = [row.label, str(row.trials)]
        cells += [f"{r:.2f} ({p}/{row.trials})" for r, p in zip(row.rates, row.passed, strict=True)]
        cells.append(f"{row.success_rate:.2f} ({row.successes}/{row.trials})")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
