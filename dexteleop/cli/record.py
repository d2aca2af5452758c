"""``dexteleop-record``: teleoperate the robot and record LeRobot v3 episodes.

Flags follow ``lerobot-record`` (``--robot.*``, ``--teleop.*``, ``--dataset.*``,
``--resume``, ``--display_data``) plus the recorder's own
(:class:`~dexteleop.collector.record.record_config.DexTeleopRecordConfig`); the session is
:func:`~dexteleop.collector.record.record_session.record`.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from collections.abc import Sequence
from typing import TYPE_CHECKING

from dexteleop.cli.cli_main import Choice, LightFlags, configure_logging, run_cli
from dexteleop.collector.quest_options import DexTeleopQuestOptions
from dexteleop.collector.record.record_options import RecordOptions
from dexteleop.robots.bimanual_options import DexTeleopBimanualOptions

if TYPE_CHECKING:
    from dexteleop.collector.record.record_config import DexTeleopRecordConfig
    from dexteleop.collector.record.record_loop import RecordSummary

logger = logging.getLogger(__name__)

_BIMANUAL = Choice(DexTeleopBimanualOptions, left_out=("id", "calibration_dir", "real"))
LIGHT_FLAGS = LightFlags(
    RecordOptions,
    choices={
        "robot": {None: _BIMANUAL, "dexteleop_bimanual": _BIMANUAL},
        "teleop": {"dexteleop_quest": Choice(DexTeleopQuestOptions, ("id", "calibration_dir"))},
    },
)
"""Checked before LeRobot is imported: all but LeRobot's parts of the robot and teleop."""


def _record(cfg: DexTeleopRecordConfig) -> RecordSummary:
    from dexteleop.collector.record.record_session import record

    return record(cfg)


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point of ``dexteleop-record``."""
    configure_logging()
    summary = run_cli(
        "dexteleop-record",
        "dexteleop.collector.record.record_config:DexTeleopRecordConfig",
        _record,
        argv,
        lerobot_parser=True,
        light=LIGHT_FLAGS,
    )
    saved = [dataclasses.asdict(s) for s in summary.saved]
    logger.info("session: %s", json.dumps({"saved": saved, "rerecorded": summary.rerecorded}))


if __name__ == "__main__":
    main()
