"""Recording: the ``dexteleop-record`` loop, its config and episode control."""

from dexteleop.collector.record.episode_control import EpisodeControl
from dexteleop.collector.record.record_config import DexTeleopRecordConfig, RecordDatasetConfig
from dexteleop.collector.record.record_loop import PhaseResult, RecordLoop, RecordSummary
from dexteleop.collector.record.status_line import RecordStatus, StatusLine

__all__ = [
    "DexTeleopRecordConfig",
    "EpisodeControl",
    "PhaseResult",
    "RecordDatasetConfig",
    "RecordLoop",
    "RecordStatus",
    "RecordSummary",
    "StatusLine",
]
