"""Recording: the ``dexteleop-record`` loop, its config and episode control.

Names are imported on first use: ``dexteleop-record`` checks its flags
(:mod:`.record_options`) before it loads LeRobot and torch.
"""

from __future__ import annotations

from dexteleop.lazy_exports import lazy_attributes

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

__getattr__ = lazy_attributes(__name__, _EXPORTS)
