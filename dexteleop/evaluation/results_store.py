"""``results.csv``: one row per trial, appended and synced as each trial finishes.

A crash or Ctrl-C loses at most the trials still running; a half-written last line (a
kill during a write) is cut off when the file is reopened, and ``--resume`` skips every
trial whose key is already present.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from dexteleop.errors import ConfigError

KEY_COLUMNS: tuple[str, ...] = ("task", "method", "operator", "trajectory", "trial")
COLUMNS: tuple[str, ...] = (
    *KEY_COLUMNS,
    "physics_seed",
    "mass",
    "friction",
    "stage_1",
    "stage_2",
    "stage_3",
    "thumb_force_mean",
    "thumb_force_std",
    "thumb_force_n",
    "thumb_contact_force_mean",
    "thumb_contact_force_std",
    "thumb_contact_n",
    "thumb_force_peak",
    "peak_force",
    "time_outside_window_s",
    "time_above_fmax_s",
    "time_below_fmin_s",
    "net_force_imbalance",
    "net_torque_imbalance",
    "free_hold_s",
    "held_s",
    "slip_mm",
    "slip_drift_mm",
    "unsensed_force_share",
    "max_dq_arm",
    "max_dq_hand",
    "ticks",
    "stage_names",
    "physics",
    "wall_s",
    "cpu_s",
)
_INT_COLUMNS = {"trajectory", "trial", "physics_seed", "thumb_force_n", "thumb_contact_n", "ticks"}
_STR_COLUMNS = {"task", "method", "operator", "stage_names", "physics"}

RowKey = tuple[str, str, str, int, int]


def row_key(row: Mapping[str, Any]) -> RowKey:
    """The unique key of a row: ``(task, method, operator, trajectory, trial)``."""
    return (
        str(row["task"]),
        str(row["method"]),
        str(row["operator"]),
        int(row["trajectory"]),
        int(row["trial"]),
    )


def _parse(column: str, text: str) -> Any:
    if column in _STR_COLUMNS:
        return text
    if text == "":
        return None
    if column in _INT_COLUMNS or column.startswith("stage_"):
        return int(text)
    return float(text)


class ResultsStore:
    """Append-only CSV of trial rows at ``path``.

    Args:
        path: the CSV file (created with a header if missing).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._repair()

    def _repair(self) -> None:
        """Cut a torn last line (no newline) left by a kill during a write."""
        if not self.path.is_file():
            return
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            self.path.write_bytes(data[: data.rfind(b"\n") + 1])

    def read(self) -> list[dict[str, Any]]:
        """Every complete row, typed (ints, floats; NaN stays NaN)."""
        if not self.path.is_file():
            return []
        with self.path.open(newline="") as f:
            reader = csv.DictReader(f)
            if reader.fieldnames is not None and tuple(reader.fieldnames) != COLUMNS:
                raise ConfigError(
                    f"{self.path} has columns {reader.fieldnames}; expected {list(COLUMNS)} "
                    "(a results file of another version: use a new --out)"
                )
            rows = []
            for raw in reader:
                if None in raw or any(v is None for v in raw.values()):
                    continue  # short or long line: not a complete row
                rows.append({c: _parse(c, raw[c]) for c in COLUMNS})
            return rows

    def done_keys(self) -> set[RowKey]:
        """Keys of the trials already in the file."""
        return {row_key(r) for r in self.read()}

    def append(self, rows: Iterable[Mapping[str, Any]]) -> None:
        """Append ``rows`` and sync them to disk before returning."""
        new = not self.path.is_file() or self.path.stat().st_size == 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="raise")
            if new:
                writer.writeheader()
            for row in rows:
                writer.writerow({c: _format(row.get(c, "")) for c in COLUMNS})
            f.flush()
            os.fsync(f.fileno())


def _format(value: Any) -> Any:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return value
