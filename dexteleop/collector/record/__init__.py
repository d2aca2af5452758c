"""Recording: the ``dexteleop-record`` loop, its config and episode control.

Names are imported on first use: ``dexteleop-record`` checks its flags
(:mod:`.record_options`) before it loads LeRobot and torch.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "DexTeleopRecordConfig": "dexteleop.collector.record.record_config",
    "EpisodeControl": "dexteleop.collector.record.episode_control",
    "PhaseResult": "dexteleop.collector.record.record_loop",
    "RecordDatasetConfig": "dexteleop.collector.record.record_options",
    "RecordLoop": "dexteleop.collector.record.record_loop",
    "RecordStatus": "dexteleop.collector.record.status_line",
    "RecordSummary": "dexteleop.collector.record.record_loop",
    "StatusLine": "dexteleop.collector.record.status_line",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
