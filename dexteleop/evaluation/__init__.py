"""Trajectory-replay evaluation of the residual methods (``dexteleop-eval``, paper sec. 4.1).

Names are imported on first use: ``dexteleop-eval`` checks its flags
(:mod:`dexteleop.evaluation.eval_config`) before the simulator and LeRobot are loaded.
"""

from __future__ import annotations

from dexteleop.lazy_exports import lazy_attributes

_EXPORTS = {
    "Interval": "dexteleop.evaluation.aggregation",
    "PooledStats": "dexteleop.evaluation.aggregation",
    "mean_interval": "dexteleop.evaluation.aggregation",
    "pool_stats": "dexteleop.evaluation.aggregation",
    "score_stages": "dexteleop.evaluation.aggregation",
    "wilson_interval": "dexteleop.evaluation.aggregation",
    "MethodSpec": "dexteleop.evaluation.method_spec",
    "operator_imperfections": "dexteleop.evaluation.method_spec",
    "NominalTrajectory": "dexteleop.evaluation.nominal_trajectory",
    "load_trajectory": "dexteleop.evaluation.nominal_trajectory",
    "record_scripted": "dexteleop.evaluation.nominal_trajectory",
    "ReplayRunner": "dexteleop.evaluation.replay_runner",
    "TrialOutcome": "dexteleop.evaluation.replay_runner",
    "TrialSpec": "dexteleop.evaluation.replay_runner",
    "ResultsStore": "dexteleop.evaluation.results_store",
    "ForceWindow": "dexteleop.evaluation.trial_metrics",
    "TrialTicks": "dexteleop.evaluation.trial_metrics",
    "trial_metrics": "dexteleop.evaluation.trial_metrics",
}

__all__ = sorted(_EXPORTS)

__getattr__ = lazy_attributes(__name__, _EXPORTS)
