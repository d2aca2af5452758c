"""Read MCAP raw streams sequentially, tolerating truncated and corrupt files.

The reader never needs the file's summary: it walks the records in order (chunk CRCs
checked), skipping chunks that end before a seek time without decompressing them. When
the file breaks (truncated, bad CRC, garbage) everything before the break is yielded and
then a :class:`RecordingError` names the byte offset, the last good log time and the
cause.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from dexteleop.collector.tracking.episode_event import EpisodeEvent
from dexteleop.collector.tracking.tracking_frame import TrackingFrame
from dexteleop.datasets.mcap.tracking_codec import (
    EVENT_TOPIC,
    HAND_TOPICS,
    HEAD_TOPIC,
    message_to_event,
    messages_to_frame,
)
from dexteleop.errors import RecordingError

_MAX_RECORD_BYTES = 256 << 20


@dataclass(frozen=True)
class StreamMessage:
    """One decoded JSON message."""

    topic: str
    log_time_ns: int
    data: dict[str, Any]


class McapStreamReader:
    """Sequential reader of a dexteleop MCAP file.

    Attributes after iterating: ``messages_read`` and, if the file broke, ``error``
    (the :class:`RecordingError` that was raised).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise RecordingError(f"MCAP file {str(self.path)!r} does not exist")
        self.messages_read = 0
        self.error: RecordingError | None = None

    def messages(
        self, start_ns: int | None = None, topics: set[str] | None = None
    ) -> Iterator[StreamMessage]:
        """Messages in file order with ``log_time >= start_ns``; raises at a break."""
        self.error = None
        self.messages_read = 0
        channels: dict[int, Channel] = {}
        last_ns: int | None = None
        with open(self.path, "rb") as f:
            offset = 0
            reader = StreamReader(
                f, validate_crcs=True, emit_chunks=True, record_size_limit=_MAX_RECORD_BYTES
            )
            records = reader.records
            while True:
                try:
                    rec = next(records)
                except StopIteration:
                    return
                except Exception as e:  # mcap raises many kinds on damaged input
                    self._fail(offset, last_ns, e)
                try:
                    if isinstance(rec, Chunk):
                        if start_ns is not None and rec.message_end_time < start_ns:
                            inner: list[Any] = [
                                r
                                for r in breakup_chunk(rec, False)
                                if isinstance(r, (Schema, Channel))
                            ]
                        else:
                            inner = breakup_chunk(rec, validate_crc=True)
                    else:
                        inner = [rec]
                    decoded = []
                    for r in inner:
                        if isinstance(r, Channel):
                            channels[r.id] = r
                        elif isinstance(r, Message):
                            if start_ns is not None and r.log_time < start_ns:
                                continue
                            ch = channels.get(r.channel_id)
                            if ch is None:
                                raise RecordingError(
                                    f"message on unknown channel id {r.channel_id}"
                                )
                            if topics is not None and ch.topic not in topics:
                                continue
                            decoded.append(StreamMessage(ch.topic, r.log_time, json.loads(r.data)))
                except Exception as e:
                    self._fail(offset, last_ns, e)
                # Yield a chunk's messages only once all of it decoded cleanly.
                for m in decoded:
                    last_ns = m.log_time_ns
                    self.messages_read += 1
                    yield m
                offset = f.tell()

    def _fail(self, offset: int, last_ns: int | None, cause: Exception) -> None:
        where = "before any message" if last_ns is None else f"after log time {last_ns} ns"
        err = RecordingError(
            f"MCAP file {str(self.path)!r} is truncated or corrupt at byte offset {offset} "
            f"({where}, {self.messages_read} messages read): "
            f"{type(cause).__name__}: {cause}"
        )
        self.error = err
        raise err from cause

    def frames(self, start_ns: int | None = None) -> Iterator[TrackingFrame]:
        """Tracking frames with log time >= ``start_ns`` (episode events skipped)."""
        yield from (item for item in self.items(start_ns) if isinstance(item, TrackingFrame))

    def items(self, start_ns: int | None = None) -> Iterator[TrackingFrame | EpisodeEvent]:
        """Frames and episode events in log order; a frame cut by a break is dropped."""
        topics = {HEAD_TOPIC, EVENT_TOPIC, *HAND_TOPICS.values()}
        parts: dict[str, dict[str, Any]] = {}
        seq = None
        for m in self.messages(start_ns, topics):
            if m.topic == EVENT_TOPIC:
                yield message_to_event(m.data)
                continue
            s = m.data.get("seq")
            if s != seq:
                parts, seq = {}, s
            parts[m.topic] = m.data
            if len(parts) == 3:
                yield messages_to_frame(
                    parts[HEAD_TOPIC], parts[HAND_TOPICS["left"]], parts[HAND_TOPICS["right"]]
                )
                parts, seq = {}, None

    def first_log_time_ns(self) -> int | None:
        """Log time of the first message (None for an empty file)."""
        try:
            for m in self.messages():
                return m.log_time_ns
        except RecordingError:
            return None
        return None
