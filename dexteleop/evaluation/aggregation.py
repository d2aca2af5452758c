"""Pure statistics of the replay evaluation: stage scoring, pooled force, confidence intervals.

No I/O and no simulator: rows in, numbers out. Conventions:

- A stage that is not ``independent`` counts only if the previous stage counted
  (sequential scoring); an independent stage counts on its own (the paper's rule for
  non-sequential phases such as the two initial grasps of a bimanual task).
- Force statistics pool *ticks*: a trial contributes ``(n, mean, std)`` over its ticks and
  the pooled mean and (population) std are those of all ticks of all trials together.
- Success rates get a Wilson score interval; the mean force gets a Student-t interval over
  the per-trial means (ticks within a trial are strongly autocorrelated, trials are the
  independent units).
- Over several demonstrations (operators) the pooled rate's interval is a two-stage
  (cluster) bootstrap: operators are resampled, then trials within each, so the interval
  holds the spread between operators as well as between trials.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import NamedTuple

import numpy as np
from scipy import stats

Z_95 = 1.959963984540054  # two-sided 95 % standard normal quantile


class Interval(NamedTuple):
    """A point estimate with its 95 % confidence bounds."""

    value: float
    low: float
    high: float


class PooledStats(NamedTuple):
    """Mean and population std over pooled samples, and how many samples [same unit]."""

    n: int
    mean: float
    std: float


def score_stages(passed: Sequence[bool], independent: Sequence[bool]) -> tuple[bool, ...]:
    """Stage successes under the paper's rule: a dependent stage needs the previous one."""
    if len(passed) != len(independent):
        raise ValueError(f"{len(passed)} stage flags but {len(independent)} independence flags")
    out: list[bool] = []
    for k, (p, ind) in enumerate(zip(passed, independent, strict=True)):
        ok = bool(p) and (bool(ind) or k == 0 or out[k - 1])
        out.append(ok)
    return tuple(out)


def wilson_interval(successes: int, n: int, z: float = Z_95) -> Interval:
    """Success rate ``successes / n`` with its Wilson score interval (rates in [0, 1])."""
    if n <= 0:
        return Interval(math.nan, math.nan, math.nan)
    if not 0 <= successes <= n:
        raise ValueError(f"successes={successes} outside [0, n={n}]")
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom
    return Interval(p, max(0.0, centre - half), min(1.0, centre + half))


def pool_stats(parts: Iterable[tuple[int, float, float]]) -> PooledStats:
    """Pool ``(n, mean, std)`` groups (population std each) into one ``PooledStats``.

    Exact: equals the mean and std of the concatenated samples.
    """
    n_tot = 0
    s1 = 0.0
    s2 = 0.0
    for n, mean, std in parts:
        if n <= 0:
            continue
        n_tot += n
        s1 += n * mean
        s2 += n * (std * std + mean * mean)
    if n_tot == 0:
        return PooledStats(0, math.nan, math.nan)
    mean = s1 / n_tot
    var = max(0.0, s2 / n_tot - mean * mean)
    return PooledStats(n_tot, mean, math.sqrt(var))


def mean_interval(values: Sequence[float], confidence: float = 0.95) -> Interval:
    """Mean of ``values`` with a Student-t confidence interval (NaN values are dropped)."""
    xs = [float(v) for v in values if not math.isnan(float(v))]
    n = len(xs)
    if n == 0:
        return Interval(math.nan, math.nan, math.nan)
    mean = sum(xs) / n
    if n == 1:
        return Interval(mean, math.nan, math.nan)
    var = sum((x - mean) ** 2 for x in xs) / (n - 1)
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * math.sqrt(var / n)
    return Interval(mean, mean - half, mean + half)


def cluster_bootstrap_interval(
    clusters: Sequence[Sequence[bool]], draws: int = 4000, seed: int = 0, level: float = 0.95
) -> Interval:
    """Pooled success rate over ``clusters`` (one list of trial outcomes per operator) with
    a two-stage bootstrap percentile interval: resample the operators with replacement,
    then each resampled operator's trials with replacement (deterministic from ``seed``)."""
    groups = [np.asarray(c, dtype=float) for c in clusters if len(c)]
    if not groups:
        return Interval(math.nan, math.nan, math.nan)
    value = float(np.concatenate(groups).mean())
    rng = np.random.default_rng(seed)
    m = len(groups)
    stats_ = np.empty(draws)
    for b in range(draws):
        picks = rng.integers(0, m, m)
        total = n = 0.0
        for i in picks:
            g = groups[i]
            total += g[rng.integers(0, g.size, g.size)].sum()
            n += g.size
        stats_[b] = total / n
    lo, hi = np.quantile(stats_, [(1 - level) / 2, (1 + level) / 2])
    return Interval(value, float(lo), float(hi))
