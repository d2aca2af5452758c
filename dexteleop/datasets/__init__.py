"""Datasets: LeRobot schema and crash-safe episode writing, MCAP raw streams, Hub push, Rerun."""

from dexteleop.datasets.dataset_schema import DatasetSchema, frame_arrays
from dexteleop.datasets.episode_writer import (
    EpisodeWriter,
    RepairReport,
    SavedEpisode,
    read_episode_records,
    repair_dataset,
)
from dexteleop.datasets.teleop_step import TeleopStep

__all__ = [
    "DatasetSchema",
    "EpisodeWriter",
    "RepairReport",
    "SavedEpisode",
    "TeleopStep",
    "frame_arrays",
    "read_episode_records",
    "repair_dataset",
]
