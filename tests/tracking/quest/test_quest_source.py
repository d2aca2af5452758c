"""The Quest source behind its server, driven by a Python WebSocket client."""

from __future__ import annotations

import json
import ssl
import time

import numpy as np
import pytest
import websockets.sync.client as ws_client
from websockets.exceptions import InvalidStatus

from dexteleop.sim_operator import OperatorImperfections, ScriptedOperator
from dexteleop.tasks.ball_assembly.operator_script import ball_assembly_script
from dexteleop.tracking.quest import (
    QuestServerConfig,
    QuestTrackingSource,
    encode_frame_message,
    ensure_certificate,
)


@pytest.fixture(scope="module")
def frames():
    s = ball_assembly_script((0.35, -0.1, 0.78), 0.03, (0.4, 0.15, 0.82))
    return list(ScriptedOperator(s, OperatorImperfections.none(), seed=0).frames(1.0))


@pytest.fixture()
def source(tmp_path):
    # The server's handshake timeout as generous as the clients' below: on a loaded 2-core
    # machine a TLS handshake has taken over the default 5 s, and the server then closed
    # the connection before the client's own timeout (these tests are not about speed).
    src = QuestTrackingSource(
        QuestServerConfig(
            https_port=0, http_port=0, cert_dir=str(tmp_path), handshake_timeout_s=30.0
        ),
        lost_timeout_s=0.3,
    )
    src.connect()
    yield src
    src.disconnect()


def _wait(pred, timeout_s=5.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not pred():
        time.sleep(0.01)
    return pred()


def test_bad_input_is_counted_and_never_breaks_the_stream(source, frames):
    url = f"ws://127.0.0.1:{source.server.http_port}/ws?token={source.token}"
    with ws_client.connect(url) as ws:
        ws.send(encode_frame_message(frames[0]))
        bad = json.loads(encode_frame_message(frames[1]))
        bad["right"]["p"][0] = 1e400  # json writes Infinity
        ws.send(json.dumps(bad))
        ws.send(encode_frame_message(frames[0]))  # replayed seq: out of order
        ws.send("{not json")
        ws.send("x" * 100_000)  # oversized but under the transport limit
        nohand = json.loads(encode_frame_message(frames[2]))
        del nohand["left"]
        ws.send(json.dumps(nohand))
        ws.send(encode_frame_message(frames[3]))
        assert _wait(lambda: source.status().frames_accepted == 2)
        assert _wait(lambda: source.status().rejected_total == 5)
    st = source.status()
    assert st.rejected == {
        "malformed": 1,
        "oversized": 1,
        "non_finite": 1,
        "missing_hand": 1,
        "out_of_order": 1,
    }
    f = source.read()
    assert f is not None and f.seq == frames[3].seq
    np.testing.assert_allclose(
        f.right.joint_positions[1:], frames[3].right.joint_positions[1:], atol=2e-6
    )
    assert source.read() is None  # nothing new


def test_tracking_lost_after_timeout_and_recovered(source, frames):
    url = f"ws://127.0.0.1:{source.server.http_port}/ws?token={source.token}"
    hello = json.dumps({"v": 1, "type": "hello", "client": "tab-1"})
    with ws_client.connect(url) as ws:
        ws.send(hello)
        ws.send(encode_frame_message(frames[0]))
        assert _wait(lambda: source.status().frames_accepted == 1)
        assert not source.status().lost
        assert _wait(lambda: source.status().lost, 3.0)
        ws.send(encode_frame_message(frames[1]))
        assert _wait(lambda: not source.status().lost)
    st = source.status()
    assert st.lost_count >= 1 and st.recovered_count == 1
    # The same page reloaded (same client id) keeps the session and restarts seq from 0.
    with ws_client.connect(url) as ws:
        ws.send(hello)
        ws.send(encode_frame_message(frames[0]))
        assert _wait(lambda: source.status().frames_accepted == 3)


def test_https_with_the_kept_self_signed_certificate(source, tmp_path, frames):
    cert, key = ensure_certificate(tmp_path)
    assert (key.stat().st_mode & 0o077) == 0  # private key readable by the owner only
    again = ensure_certificate(tmp_path)
    assert again == (cert, key)  # kept, not regenerated
    ctx = ssl.create_default_context(cafile=str(cert))
    ctx.check_hostname = False  # the test connects by IP, the cert names this host
    url = f"wss://127.0.0.1:{source.server.https_port}/ws?token={source.token}"
    # A generous handshake timeout: the TLS handshake once took over the default 10 s on a
    # loaded 2-core machine; this test is about the certificate, not about speed.
    with ws_client.connect(url, ssl=ctx, open_timeout=30) as ws:
        ws.send(encode_frame_message(frames[0]))
        assert _wait(lambda: source.status().frames_accepted == 1)
    with pytest.raises(InvalidStatus) as e:
        ws_client.connect(url.replace(source.token, "x"), ssl=ctx, open_timeout=5)
    assert e.value.response.status_code == 403
    assert any(u.startswith("https://") and source.token in u for u in source.server.urls())


def test_https_sends_no_session_tickets(source, tmp_path):
    # TLS 1.3 tickets arrive after the handshake, racing a threaded client's first request.
    import socket

    cert, _ = ensure_certificate(tmp_path)
    ctx = ssl.create_default_context(cafile=str(cert))
    ctx.check_hostname = False
    ctx.minimum_version = ssl.TLSVersion.TLSv1_3
    raw = socket.create_connection(("127.0.0.1", source.server.https_port), timeout=30)
    with ctx.wrap_socket(raw) as tls:
        tls.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
        reply = b""
        while chunk := tls.recv(65536):  # reads past anything sent after the handshake
            reply += chunk
        assert reply.startswith(b"HTTP/1.1 200") and tls.version() == "TLSv1.3"
        assert tls.session is not None and not tls.session.has_ticket
