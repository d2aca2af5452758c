"""Bad flags of the commands that load LeRobot and torch, each with the line it must get.

The value errors are those of the commands' error tests
(``tests/collector/record/test_record_reliability.py``, ``tests/cli/test_entry_points.py``,
``tests/policies/test_train_args.py``); the unknown-flag and missing-type cases are the
light check's own. ``tests/cli/test_light_flags.py`` checks that each is answered before
LeRobot and torch are imported; ``benchmarks/bench_config_errors.py`` times them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class BadFlag:
    """One bad command line.

    Attributes:
        command: the console script (``dexteleop-record``).
        module: its module (``main`` is the entry point).
        flags: the command line; ``{root}`` is replaced by a dataset folder that must not
            be created.
        expected: part of the one error line.
        same_in_full: the full parse (after the heavy imports) prints the same line.
    """

    command: str
    module: str
    flags: tuple[str, ...]
    expected: str
    same_in_full: bool = True

    def argv(self, root: Path) -> list[str]:
        return [f.replace("{root}", str(root)) for f in self.flags]

    @property
    def id(self) -> str:
        return f"{self.command.removeprefix('dexteleop-')}:{self.flags[-1]}"


# As tests/collector/record/test_record_reliability.py gives them.
RECORD_ARGS = (
    "--robot.type=dexteleop_bimanual",
    '--robot.cameras={"head": {"width": 64, "height": 48}}',
    "--teleop.type=dexteleop_quest",
    "--dataset.root={root}",
    "--dataset.repo_id=local/reliability",
    "--dataset.reset_time_s=0",
    "--dataset.single_task=sway",
    "--keyboard=false",
)


def _record(flag: str, expected: str, same_in_full: bool = True) -> BadFlag:
    return BadFlag(
        "dexteleop-record", "dexteleop.cli.record", (*RECORD_ARGS, flag), expected, same_in_full
    )


BAD_FLAGS: tuple[BadFlag, ...] = (
    _record("--teleop.residual.method=bogus", "--teleop.residual.method 'bogus' is unknown"),
    _record("--teleop.source=bogus", "teleop.source='bogus'; expected one of"),
    _record("--teleop.source=mcap", "teleop.source='mcap' needs teleop.mcap_path"),
    _record("--teleop.fps=abc", "--teleop.fps: Couldn't parse 'abc'"),
    _record("--dataset.fps=0", "dataset.fps=0; expected an integer rate"),
    _record("--teleop.residual.force_gain=2", "--teleop.residual.force_gain is 2.0; expected"),
    _record("--robot.fps=60", "dataset.fps=30 but robot.fps=60; they must be equal"),
    _record("--realtime_priority=120", "realtime_priority=120; expected a SCHED_FIFO priority"),
    _record(
        "--dataset.num_episode=2",
        "unknown flag --dataset.num_episode; did you mean --dataset.num_episodes?",
        same_in_full=False,
    ),
    BadFlag(
        "dexteleop-record",
        "dexteleop.cli.record",
        ("--dataset.root={root}", "--teleop.fps=60"),
        "--teleop.fps needs --teleop.type",
        same_in_full=False,
    ),
    BadFlag("dexteleop-eval", "dexteleop.cli.eval", ("--out={root}", "--trials=-1"), "--trials=-1"),
    BadFlag("dexteleop-eval", "dexteleop.cli.eval", ("--out={root}", "--executor=gpu"), "'gpu'"),
    BadFlag(
        "dexteleop-eval",
        "dexteleop.cli.eval",
        ("--out={root}", "--trails=3"),
        "unknown flag --trails; did you mean --trials?",
        same_in_full=False,
    ),
    BadFlag("dexteleop-train", "dexteleop.cli.train", ("--tactile=maybe",), "--tactile"),
    BadFlag("dexteleop-train", "dexteleop.cli.train", ("--preset=huge",), "training preset 'huge'"),
    BadFlag(
        "dexteleop-rollout",
        "dexteleop.cli.rollout",
        ("--dataset.root={root}", "--n_trials=0"),
        "n_trials=0; expected >= 1",
    ),
    BadFlag(
        "dexteleop-rollout",
        "dexteleop.cli.rollout",
        ("--dataset.root={root}", "--threads=0"),
        "threads=0; expected >= 1",
    ),
    BadFlag(
        "dexteleop-rollout",
        "dexteleop.cli.rollout",
        ("--dataset.root={root}", "--residual.method=bogus"),
        "--residual.method 'bogus' is unknown",
    ),
    BadFlag(
        "dexteleop-viz", "dexteleop.cli.viz", ("--mode=serve", "--image_every=x"), "--image_every"
    ),
    BadFlag(
        "dexteleop-collect",
        "dexteleop.cli.collect",
        ("--root={root}", "--num_demonstrations=3", "--max_attempts=2"),
        "max_attempts=2; expected >= num_demonstrations (3)",
    ),
    BadFlag(
        "dexteleop-collect",
        "dexteleop.cli.collect",
        ("--root={root}", "--cameras={belly: {width: 32, height: 24}}"),
        "cameras ['belly'] unknown",
    ),
)
