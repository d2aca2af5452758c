"""Byte-level MCAP test vectors: files assembled here record by record from the MCAP
specification (not by the project's writer), and the project's writer checked against
hand-written JSON through the stock ``mcap`` reader. Either side alone going wrong (a
quaternion order, swapped event times, an unchecked chunk CRC) fails a test."""

from __future__ import annotations

import json
import struct
import zlib

import numpy as np
from mcap.reader import make_reader

from dexteleop.collector.tracking import EpisodeEvent, EpisodeEventKind
from dexteleop.collector.tracking.tracking_frame import HandFrame, Pose, TrackingFrame
from dexteleop.datasets.mcap import McapStreamReader, McapStreamWriter

H = 0.7071067811865476  # sqrt(1/2)
MAGIC = b"\x89MCAP0\r\n"
TOPICS = ("/tracking/head", "/tracking/left_hand", "/tracking/right_hand", "/episode/events")


def _record(opcode: int, body: bytes) -> bytes:
    return bytes([opcode]) + struct.pack("<Q", len(body)) + body


def _string(s: str) -> bytes:
    b = s.encode()
    return struct.pack("<I", len(b)) + b


def _schema(sid: int) -> bytes:
    return _record(
        0x03, struct.pack("<H", sid) + _string("s") + _string("jsonschema") + _string("{}")
    )


def _channel(cid: int, topic: str) -> bytes:
    body = struct.pack("<HH", cid, 1) + _string(topic) + _string("json") + struct.pack("<I", 0)
    return _record(0x04, body)


def _message(cid: int, seq: int, log_ns: int, payload: dict) -> bytes:
    return _record(
        0x05, struct.pack("<HIQQ", cid, seq, log_ns, log_ns) + json.dumps(payload).encode()
    )


def _chunk(records: bytes, start_ns: int, end_ns: int, crc: int | None = None) -> bytes:
    crc = zlib.crc32(records) if crc is None else crc
    body = struct.pack("<QQQI", start_ns, end_ns, len(records), crc) + _string("")
    return _record(0x06, body + struct.pack("<Q", len(records)) + records)


def _file(chunk: bytes) -> bytes:
    header = _record(0x01, _string("") + _string("handmade"))
    data_end = _record(0x0F, struct.pack("<I", 0))  # 0: data section CRC not computed
    footer = _record(0x02, struct.pack("<QQI", 0, 0, 0))  # no summary
    return MAGIC + header + chunk + data_end + footer + MAGIC


def _hand_json(side: str, tracked: bool) -> dict:
    # Joint i at (0.01 i, 0.5, -0.001 i) m, identity orientation except joint 1 (the
    # wrist), radius 1 cm; joint 2 not valid.
    quats = [1.0, 0.0, 0.0, 0.0] * 26
    quats[4:8] = [0.8, 0.0, 0.0, 0.6]
    return {
        "timestamp": {"sec": 1700000000, "nsec": 250000000},
        "frame_id": "xr",
        "seq": 4,
        "t_monotonic": 12.5,
        "t_wall": 1700000000.25,
        "side": side,
        "tracked": tracked,
        "positions": [c for i in range(26) for c in (0.01 * i, 0.5, -0.001 * i)],
        "orientations_wxyz": quats,
        "valid": [True, True, False] + [True] * 23,
        "radii": [0.01] * 26,
    }


HEAD_JSON = {
    "timestamp": {"sec": 1700000000, "nsec": 250000000},
    "frame_id": "xr",
    "seq": 4,
    "t_monotonic": 12.5,
    "t_wall": 1700000000.25,
    # Turned 90 deg about +Y: Foxglove orientation fields x, y, z, w.
    "pose": {
        "position": {"x": 0.1, "y": 1.6, "z": -0.2},
        "orientation": {"x": 0.0, "y": H, "z": 0.0, "w": H},
    },
}
EVENT_JSON = {
    "timestamp": {"sec": 1700000001, "nsec": 500000000},
    "kind": "stop",
    "origin": "gesture",
    "t_monotonic": 13.0,
    "t_wall": 1700000001.5,
}


def _records() -> bytes:
    t0 = 1_700_000_000_250_000_000
    out = _schema(1) + b"".join(_channel(i + 1, t) for i, t in enumerate(TOPICS))
    out += _message(1, 0, t0, HEAD_JSON)
    out += _message(2, 1, t0, _hand_json("left", True))
    out += _message(3, 2, t0, _hand_json("right", False))
    out += _message(4, 3, t0 + 1_250_000_000, EVENT_JSON)
    return out


T_FIRST, T_LAST = 1_700_000_000_250_000_000, 1_700_000_001_500_000_000


def test_reader_decodes_a_handmade_file(tmp_path) -> None:
    path = tmp_path / "handmade.mcap"
    path.write_bytes(_file(_chunk(_records(), T_FIRST, T_LAST)))
    frame, event = list(McapStreamReader(path).items())
    assert isinstance(frame, TrackingFrame) and isinstance(event, EpisodeEvent)
    assert (frame.seq, frame.t_monotonic, frame.t_wall, frame.frame_id) == (
        4,
        12.5,
        1700000000.25,
        "xr",
    )
    np.testing.assert_array_equal(frame.head.position, [0.1, 1.6, -0.2])
    np.testing.assert_array_equal(frame.head.quat_wxyz, [H, 0.0, H, 0.0])
    left = frame.left
    assert left.tracked and not frame.right.tracked
    np.testing.assert_allclose(left.joint_positions[25], [0.25, 0.5, -0.025])
    np.testing.assert_array_equal(left.joint_quats_wxyz[1], [0.8, 0.0, 0.0, 0.6])
    assert np.flatnonzero(~left.joint_valid).tolist() == [2]
    np.testing.assert_array_equal(left.joint_radii, np.full(26, 0.01))
    assert event == EpisodeEvent(EpisodeEventKind.STOP, 13.0, 1700000001.5, "gesture")


def test_reader_rejects_a_chunk_whose_crc_does_not_match(tmp_path) -> None:
    records = _records()
    good = zlib.crc32(records)
    path = tmp_path / "bad_crc.mcap"
    # The records are intact; only the chunk's CRC disagrees with them.
    path.write_bytes(_file(_chunk(records, T_FIRST, T_LAST, crc=good ^ 0x1)))
    reader = McapStreamReader(path)
    # Nothing from the damaged chunk is handed out; the skip is reported with its cause.
    assert list(reader.items()) == []
    report = reader.report
    assert report.chunks_skipped == 1 and report.messages_read == 0
    assert any("crc" in r.reason.lower() for r in report.skipped)


def test_writer_output_read_by_the_stock_reader_matches_hand_written_json(tmp_path) -> None:
    left = HandFrame(
        "left",
        True,
        np.reshape(_hand_json("left", True)["positions"], (26, 3)),
        np.reshape(_hand_json("left", True)["orientations_wxyz"], (26, 4)),
        np.array(_hand_json("left", True)["valid"]),
        np.full(26, 0.01),
    )
    head = Pose(np.array([0.1, 1.6, -0.2]), np.array([H, 0.0, H, 0.0]))
    frame = TrackingFrame(12.5, 1700000000.25, head, left, HandFrame.untracked("right"), "xr", 4)
    path = tmp_path / "written.mcap"
    with McapStreamWriter(path) as w:
        w.write_frame(frame)
        w.write_event(EpisodeEvent(EpisodeEventKind.STOP, 13.0, 1700000001.5, "gesture"))
    with open(path, "rb") as f:
        got = {
            ch.topic: (json.loads(m.data), m.log_time)
            for _, ch, m in make_reader(f).iter_messages(log_time_order=False)
        }
    assert got["/tracking/head"][0] == HEAD_JSON
    assert got["/tracking/left_hand"][0] == _hand_json("left", True)
    right = got["/tracking/right_hand"][0]
    assert right["side"] == "right" and right["tracked"] is False and right["seq"] == 4
    assert got["/episode/events"][0] == EVENT_JSON
    # Log times: wall clock at the first message plus monotonic time since, in ns (to
    # float64 resolution, ~0.2 us at today's epoch).
    assert abs(got["/tracking/head"][1] - T_FIRST) < 1000
    assert abs(got["/episode/events"][1] - (T_FIRST + 500_000_000)) < 1000
