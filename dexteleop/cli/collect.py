"""``dexteleop-collect``: scripted demonstrations for policy learning, successes kept.

Example (the low-dimensional recipe's data, docs/policies.md)::

    dexteleop-collect --task=ball_assembly --num_demonstrations=200 --workers=2 \\
        --repo_id=local/balls_demos --root=outputs/demos/balls

Flags: :class:`~dexteleop.policies.collect_options.CollectOptions`; the collection:
:class:`~dexteleop.policies.demonstration_collector.DemonstrationCollector`.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from dexteleop.cli.cli_main import LightFlags, configure_logging, run_cli
from dexteleop.policies.collect_options import CollectOptions

LIGHT_FLAGS = LightFlags(CollectOptions)
"""Checked before LeRobot, torch and MuJoCo are imported: every flag."""


def _collect(opts: CollectOptions) -> None:
    from dexteleop.policies.demonstration_collector import DemonstrationCollector

    report = DemonstrationCollector(opts).run()
    print(
        f"kept {report.num_demonstrations} demonstrations of {report.attempts} attempts "
        f"(yield {100 * report.yield_rate:.0f} %) in {report.wall_s:.0f} s: "
        f"{report.root.resolve()}"
    )
    if not report.complete:
        print(
            f"dexteleop-collect: kept {report.num_demonstrations} of the "
            f"{report.requested} requested before --max_attempts={opts.attempt_limit} ran "
            "out; the dataset holds those (meta/dexteleop.json: collection.complete false). "
            "Collect more with another --scene_seed and merge at training time.",
            file=sys.stderr,
        )
        sys.exit(1)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``dexteleop-collect``; 0 on success, 1 when the attempt cap ran out
    before the count (the kept ones are merged), 2 on errors."""
    configure_logging()
    run_cli(
        "dexteleop-collect",
        "dexteleop.policies.collect_options:CollectOptions",
        _collect,
        argv,
        light=LIGHT_FLAGS,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
