"""Datasets: LeRobot schema and crash-safe episode writing, MCAP raw streams, Hub push, Rerun.

Names are imported on first use (the episode writer loads LeRobot; the MCAP and schema
modules do not).
"""

from __future__ import annotations

from dexteleop.lazy_exports import lazy_attributes

_EXPORTS = {
    "DatasetSchema": "dexteleop.datasets.dataset_schema",
    "frame_arrays": "dexteleop.datasets.dataset_schema",
    "EpisodeWriter": "dexteleop.datasets.episode_writer",
    "RepairReport": "dexteleop.datasets.episode_writer",
    "SavedEpisode": "dexteleop.datasets.episode_writer",
    "read_episode_records": "dexteleop.datasets.episode_writer",
    "repair_dataset": "dexteleop.datasets.episode_writer",
    "TeleopStep": "dexteleop.datasets.teleop_step",
}

__all__ = sorted(_EXPORTS)

__getattr__ = lazy_attributes(__name__, _EXPORTS)
