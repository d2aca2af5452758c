"""results.csv: appended rows read back typed; a torn last line is cut, not misread."""

from __future__ import annotations

import math
from pathlib import Path

from dexteleop.evaluation.results_store import COLUMNS, ResultsStore


def _row(trial: int) -> dict:
    row = {c: 0.0 for c in COLUMNS}
    row.update(
        task="ball_assembly",
        method="dexteleop:lambda_tb=0,lambda_fb=0",
        operator="default",
        trajectory=0,
        trial=trial,
        physics_seed=1,
        stage_1=1,
        stage_2=0,
        stage_3=0,
        thumb_force_n=10,
        thumb_contact_n=3,
        ticks=10,
        net_force_imbalance=float("nan"),
        stage_names="a|b|c",
        physics='{"mass_kg": {"ball": 0.1}}',
        mass=0.1234567890123,
    )
    return row


def test_rows_round_trip(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path / "results.csv")
    store.append([_row(0)])
    store.append([_row(1)])
    rows = store.read()
    assert [r["trial"] for r in rows] == [0, 1]
    assert rows[0]["method"] == "dexteleop:lambda_tb=0,lambda_fb=0"
    assert rows[0]["mass"] == 0.1234567890123  # repr keeps every digit
    assert math.isnan(rows[0]["net_force_imbalance"])
    assert store.done_keys() == {
        ("ball_assembly", "dexteleop:lambda_tb=0,lambda_fb=0", "default", 0, t) for t in (0, 1)
    }


def test_a_torn_last_line_is_cut_on_reopen(tmp_path: Path) -> None:
    path = tmp_path / "results.csv"
    ResultsStore(path).append([_row(0), _row(1)])
    data = path.read_bytes()
    path.write_bytes(data[:-40])  # killed while writing row 1
    store = ResultsStore(path)
    assert [r["trial"] for r in store.read()] == [0]
    store.append([_row(1)])
    assert [r["trial"] for r in store.read()] == [0, 1]
