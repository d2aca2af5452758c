"""Aggregation against hand-computed values: stage logic, pooled std, Wilson and t intervals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexteleop.evaluation.aggregation import (
    cluster_bootstrap_interval,
    mean_interval,
    pool_stats,
    score_stages,
    wilson_interval,
)
from dexteleop.evaluation.eval_report import summarize_group


def test_sequential_stages_need_the_previous_one() -> None:
    seq = (True, False, False)
    assert score_stages((True, True, True), seq) == (True, True, True)
    # Stage 3 detected but stage 2 not: a sequential stage 3 does not count.
    assert score_stages((True, False, True), seq) == (True, False, False)
    assert score_stages((False, True, True), seq) == (False, False, False)


def test_independent_stages_count_on_their_own() -> None:
    # Stir in Cup: cup_held and spoon_in_cup independent, stirred needs spoon_in_cup.
    ind = (True, True, False)
    assert score_stages((False, True, True), ind) == (False, True, True)
    assert score_stages((True, False, True), ind) == (True, False, False)
    with pytest.raises(ValueError):
        score_stages((True,), ind)


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        # Wilson score interval, z = 1.96, worked by hand:
        # 8/10: centre (0.8 + 0.19208) / 1.38416 = 0.71675, half 0.22653.
        (8, 10, 0.49016, 0.94330),
        # 0/10: upper = (0.19208 + 0.19208) / 1.38416 = 0.27753.
        (0, 10, 0.0, 0.27753),
        (10, 10, 0.72247, 1.0),
        # 50/100: centre 0.5, half 1.96 * sqrt(0.0025 + 0.000096) / 1.038415 = 0.09617.
        (50, 100, 0.40383, 0.59617),
    ],
)
def test_wilson_interval_matches_hand_computed(k: int, n: int, low: float, high: float) -> None:
    i = wilson_interval(k, n)
    assert i.value == pytest.approx(k / n)
    assert i.low == pytest.approx(low, abs=5e-5)
    assert i.high == pytest.approx(high, abs=5e-5)


def test_wilson_rejects_bad_counts_and_empty_is_nan() -> None:
    with pytest.raises(ValueError):
        wilson_interval(11, 10)
    assert math.isnan(wilson_interval(0, 0).value)


def test_pooled_stats_equal_the_concatenated_samples() -> None:
    rng = np.random.default_rng(0)
    parts = [rng.normal(m, s, n) for m, s, n in ((5.0, 1.0, 30), (12.0, 4.0, 70), (0.0, 0.1, 5))]
    pooled = pool_stats((len(p), p.mean(), p.std()) for p in parts)
    allx = np.concatenate(parts)
    assert pooled.n == allx.size
    assert pooled.mean == pytest.approx(allx.mean())
    assert pooled.std == pytest.approx(allx.std())
    # Not the mean of the per-part stds (the former eval's statistic).
    assert pooled.std > np.mean([p.std() for p in parts]) + 1.0
    assert pool_stats([(0, math.nan, math.nan)]).n == 0


def test_mean_interval_is_the_student_t_interval() -> None:
    # mean 3, sample sd sqrt(2.5), t(0.975, 4) = 2.776445 -> half 1.963243.
    i = mean_interval([1, 2, 3, 4, 5])
    assert i.value == pytest.approx(3.0)
    assert i.low == pytest.approx(3.0 - 1.963243, abs=1e-5)
    assert i.high == pytest.approx(3.0 + 1.963243, abs=1e-5)
    assert mean_interval([2.0, math.nan]).value == 2.0  # NaN trials are dropped


def _row(stages: tuple[int, int, int], n: int, mean: float, std: float) -> dict:
    return {
        "stage_1": stages[0],
        "stage_2": stages[1],
        "stage_3": stages[2],
        "thumb_force_n": n,
        "thumb_force_mean": mean,
        "thumb_force_std": std,
        "thumb_contact_n": n // 2,
        "thumb_contact_force_mean": 2 * mean,
        "thumb_contact_force_std": std,
        "stage_names": "a|b|c",
        "wall_s": 1.0,
        **{c: 0.0 for c in ("net_force_imbalance", "net_torque_imbalance", "slip_mm")},
        **{
            c: 0.0
            for c in (
                "slip_drift_mm",
                "time_outside_window_s",
                "time_above_fmax_s",
                "time_below_fmin_s",
                "peak_force",
                "thumb_force_peak",
                "held_s",
                "max_dq_hand",
            )
        },
    }


def test_group_summary_pools_ticks_and_counts_stages() -> None:
    rows = [_row((1, 1, 0), 100, 2.0, 1.0), _row((1, 0, 0), 100, 4.0, 1.0)]
    s = summarize_group(rows)
    assert [st["value"] for st in s["stages"]] == [1.0, 0.5, 0.0]
    assert s["thumb_force"]["mean"] == pytest.approx(3.0)
    # Pooled: E[x^2] = (1 + 4 + 1 + 16) / 2 = 11, var = 11 - 9 = 2.
    assert s["thumb_force"]["std"] == pytest.approx(math.sqrt(2.0))
    assert s["thumb_force"]["ticks"] == 200
    assert s["thumb_force_in_contact"]["mean"] == pytest.approx(6.0)


def test_cluster_interval_holds_the_spread_between_operators() -> None:
    # Two operators, one whose demonstration always works and one whose never does: the
    # pooled rate is 50 % either way, but only the interval that resamples operators says
    # that another pair of operators could give anything from 0 to 100 %.
    split = [[True] * 20, [False] * 20]
    same = [[True, False] * 10, [False, True] * 10]
    wide = cluster_bootstrap_interval(split)
    narrow = cluster_bootstrap_interval(same)
    assert wide.value == narrow.value == 0.5
    assert wide.low < 0.05 and wide.high > 0.95
    trials_only = wilson_interval(20, 40)
    assert narrow.low > 0.25 and narrow.high < 0.75
    assert abs((narrow.high - narrow.low) - (trials_only.high - trials_only.low)) < 0.15
    # Deterministic from its seed.
    assert cluster_bootstrap_interval(split) == wide
