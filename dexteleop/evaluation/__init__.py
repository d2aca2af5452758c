"""Trajectory-replay evaluation of the residual methods (``dexteleop-eval``, paper sec. 4.1)."""

from dexteleop.evaluation.aggregation import (
    Interval,
    PooledStats,
    mean_interval,
    pool_stats,
    score_stages,
    wilson_interval,
)
from dexteleop.evaluation.method_spec import MethodSpec, operator_imperfections
from dexteleop.evaluation.nominal_trajectory import (
    NominalTrajectory,
    load_trajectory,
    record_scripted,
)
from dexteleop.evaluation.replay_runner import ReplayRunner, TrialOutcome, TrialSpec
from dexteleop.evaluation.results_store import ResultsStore
from dexteleop.evaluation.trial_metrics import ForceWindow, TrialTicks, trial_metrics

__all__ = [
    "ForceWindow",
    "Interval",
    "MethodSpec",
    "NominalTrajectory",
    "PooledStats",
    "ReplayRunner",
    "ResultsStore",
    "TrialOutcome",
    "TrialSpec",
    "TrialTicks",
    "load_trajectory",
    "mean_interval",
    "operator_imperfections",
    "pool_stats",
    "record_scripted",
    "score_stages",
    "trial_metrics",
    "wilson_interval",
]
