"""``dexteleop-eval``: the paper's trajectory-replay evaluation of the residual methods.

Example (the reported run, see docs/evaluation.md)::

    dexteleop-eval --out=outputs/eval --tasks='[ball_assembly,stir_in_cup]' \\
        --methods='[none,pd,force_tracking,dexteleop]' --trajectories=5 --trials=20
    python -m dexteleop.cli.eval ...        # same, without the console script

Flags: :class:`~dexteleop.evaluation.eval_config.EvalConfig`; the run:
:class:`~dexteleop.evaluation.evaluation_run.EvaluationRun`.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from dexteleop.cli.cli_main import LightFlags, run_cli
from dexteleop.evaluation.eval_config import EvalConfig

# The config and its package are LeRobot-free (the package imports its modules on use).
LIGHT_FLAGS = LightFlags(EvalConfig)
"""Checked before the evaluation (torch, LeRobot, MuJoCo) is imported: every flag."""


def _evaluate(cfg: EvalConfig) -> None:
    from dexteleop.evaluation.evaluation_run import EvaluationRun

    EvaluationRun(cfg).run()
    print(f"# wrote {cfg.out}/table.md, summary.json, results.csv", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``dexteleop-eval``; 0 on success (errors exit with 2, Ctrl-C 130)."""
    run_cli(
        "dexteleop-eval",
        "dexteleop.evaluation.eval_config:EvalConfig",
        _evaluate,
        argv,
        light=LIGHT_FLAGS,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
