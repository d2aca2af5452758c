"""MCAP raw streams: record and replay tracking frames and episode events."""

from dexteleop.datasets.mcap.mcap_replay_source import McapReplaySource
from dexteleop.datasets.mcap.mcap_stream_reader import McapStreamReader, StreamMessage
from dexteleop.datasets.mcap.mcap_stream_writer import McapStreamWriter
from dexteleop.datasets.mcap.tracking_codec import EVENT_TOPIC, HAND_TOPICS, HEAD_TOPIC
from dexteleop.datasets.mcap.tracking_recorder import record_source

__all__ = [
    "EVENT_TOPIC",
    "HAND_TOPICS",
    "HEAD_TOPIC",
    "McapReplaySource",
    "McapStreamReader",
    "McapStreamWriter",
    "StreamMessage",
    "record_source",
]
