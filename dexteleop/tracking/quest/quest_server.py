"""HTTPS + WebSocket server for the Quest page (I/O only; parsing is in quest_message).

Serves the page from ``static/`` and a WebSocket endpoint ``/ws?token=...``:

- HTTPS on ``host:https_port`` with the self-signed certificate from
  :func:`ensure_certificate` (for the headset on the LAN);
- plain HTTP on ``127.0.0.1:http_port`` (for ``adb reverse tcp:PORT tcp:PORT``, which the
  Quest browser treats as a secure ``localhost`` origin).

A random token is created at start (or given); WebSocket upgrades without it get HTTP 403.
The asyncio loop runs in one daemon thread; callbacks run on that thread.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import logging
import secrets
import ssl
import threading
import time
import urllib.parse
from collections.abc import Callable
from dataclasses import dataclass
from http import HTTPStatus
from pathlib import Path
from typing import Any

from websockets.asyncio.server import Server, ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response

from dexteleop.errors import ConfigError, TrackingError
from dexteleop.tracking.quest.self_signed_cert import ensure_certificate, local_addresses

log = logging.getLogger(__name__)
# Failed handshakes (scanners, floods, evicted half-open sockets) are counted, not logged
# with a traceback each.
_ws_log = logging.getLogger(__name__ + ".websockets")
_ws_log.setLevel(logging.CRITICAL)

STATIC_DIR = Path(__file__).parent / "static"
_STATIC_FILES = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/index.html": ("index.html", "text/html; charset=utf-8"),
    "/teleop.js": ("teleop.js", "text/javascript; charset=utf-8"),
}
WS_PATH = "/ws"
# Hard limit at the transport: larger frames close the connection (code 1009). Smaller
# oversized messages are rejected and counted by the parser instead.
TRANSPORT_MAX_BYTES = 1 << 20
# Connections accepted but not yet past the token check (TLS and HTTP handshakes under
# way). Beyond this the oldest plain-HTTP one is closed (so a real page still gets in),
# or the new one when all are TLS handshakes: a flood cannot grow memory without bound.
MAX_PENDING_CONNECTIONS = 64
HANDSHAKE_TIMEOUT_S = 5.0


class _ConnectionLimitError(Exception):
    """Raised from the protocol factory: asyncio then closes the accepted socket."""


@dataclass(frozen=True)
class QuestServerConfig:
    """Where and how the headset page is served.

    Attributes:
        host: interface for HTTPS (``0.0.0.0`` = all, so the headset can reach it).
        https_port: HTTPS port; 0 picks a free one; ``None`` disables HTTPS.
        http_port: plain-HTTP port on 127.0.0.1 (``adb reverse``); 0 picks a free one;
            ``None`` disables it.
        token: session token; a random one is made when ``None``.
        cert_dir: where the self-signed certificate is kept (user config dir when ``None``).
        max_pending: most connections in their TLS / HTTP handshake at once, per port.
        handshake_timeout_s: a connection not past the token check by then is closed [s].
    """

    host: str = "0.0.0.0"
    https_port: int | None = 8443
    http_port: int | None = 8080
    token: str | None = None
    cert_dir: str | None = None
    max_pending: int = MAX_PENDING_CONNECTIONS
    handshake_timeout_s: float = HANDSHAKE_TIMEOUT_S

    def __post_init__(self) -> None:
        if not (isinstance(self.max_pending, int) and self.max_pending >= 1):
            raise ConfigError(f"max_pending is {self.max_pending!r}; expected an integer >= 1")
        if not self.handshake_timeout_s > 0:
            raise ConfigError(
                f"handshake_timeout_s is {self.handshake_timeout_s!r}; expected > 0 s"
            )
        if self.https_port is None and self.http_port is None:
            raise ConfigError("https_port and http_port are both None; enable at least one")
        for name in ("https_port", "http_port"):
            p = getattr(self, name)
            if p is not None and not (isinstance(p, int) and 0 <= p <= 65535):
                raise ConfigError(f"{name} is {p!r}; expected an integer port 0..65535 or None")


MessageCallback = Callable[[str | bytes, int], None]
ConnCallback = Callable[[int], None]


class QuestServer:
    """Serves the page and relays WebSocket messages to callbacks.

    Args:
        config: ports, host, token.
        on_message: ``(data, connection_id)`` for every message from an authorised page.
        on_connect / on_disconnect: ``(connection_id)``; ``on_disconnect`` also gets
            called with the close code in :attr:`last_close_code`.
    """

    def __init__(
        self,
        config: QuestServerConfig | None = None,
        on_message: MessageCallback | None = None,
        on_connect: ConnCallback | None = None,
        on_disconnect: ConnCallback | None = None,
    ) -> None:
        self.config = config or QuestServerConfig()
        self.token = self.config.token or secrets.token_urlsafe(16)
        self._on_message = on_message or (lambda d, c: None)
        self._on_connect = on_connect or (lambda c: None)
        self._on_disconnect = on_disconnect or (lambda c: None)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._servers: list[Server] = []
        self._clients: dict[int, ServerConnection] = {}
        self._tasks: set[asyncio.Future] = set()
        self._next_id = 0
        self.refused = 0
        self.refused_pending = 0  # closed at accept: too many handshakes under way
        self.oversized_closes = 0
        self.closes = 0
        self.evicted_pending = 0  # oldest handshakes closed to make room for a new one
        # id(connection) -> (accept time (monotonic), connection)
        self._pending: dict[str, dict[int, tuple[float, ServerConnection]]] = {}
        self.https_port: int | None = None
        self.http_port: int | None = None
        self._pages = {k: (STATIC_DIR / f).read_bytes() for k, (f, _) in _STATIC_FILES.items()}

    # -- lifecycle -------------------------------------------------------------------
    def start(self) -> None:
        """Bind the ports and start serving in a background thread."""
        if self._thread is not None:
            return
        ready = threading.Event()
        error: list[BaseException] = []

        def run() -> None:
            loop = asyncio.new_event_loop()
            self._loop = loop
            try:
                loop.run_until_complete(self._bind())
            except BaseException as e:  # reported to the caller of start()
                error.append(e)
                ready.set()
                loop.close()
                return
            ready.set()
            loop.run_forever()
            loop.run_until_complete(self._shutdown())
            loop.close()

        self._thread = threading.Thread(target=run, name="quest-server", daemon=True)
        self._thread.start()
        ready.wait()
        if error:
            self._thread = None
            raise TrackingError(f"Quest server could not start: {error[0]}") from error[0]

    def stop(self) -> None:
        """Close all connections and free the ports."""
        if self._thread is None or self._loop is None:
            return
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=5)
        self._thread = None

    def _pending_count(self, now: float, pool: str | None = None) -> int:
        """Handshakes under way on one listener (``https``/``http``) or on all."""
        # Handshakes end by the timeout at the latest (TLS or HTTP), so older entries are
        # connections whose end asyncio never reported to the protocol (failed TLS).
        horizon = self.config.handshake_timeout_s + 0.5
        n = 0
        for name, entries in self._pending.items():
            for k in [k for k, (t, _) in entries.items() if now - t > horizon]:
                del entries[k]
            n += len(entries) if pool in (None, name) else 0
        return n

    def _make_room(self, now: float, pool: str) -> bool:
        """Free a slot on ``pool``: close its oldest handshake whose socket is reachable
        (plain HTTP; a TLS handshake is not, until it completes or times out)."""
        if self._pending_count(now, pool) < self.config.max_pending:
            return True
        entries = self._pending[pool]
        for k, (_, conn) in sorted(entries.items(), key=lambda kv: kv[1][0]):
            transport = getattr(conn, "transport", None)
            if transport is not None:
                transport.abort()
                del entries[k]
                self.evicted_pending += 1
                return True
        return False

    def _connection_class(self, pool: str) -> type[ServerConnection]:
        """Connections of one listener; each listener has its own pending pool, so a flood
        on the LAN port never locks out the ``adb reverse`` localhost port."""
        server = self
        entries = self._pending.setdefault(pool, {})

        class LimitedConnection(ServerConnection):
            # Constructed at TCP accept, before any TLS or HTTP byte is read.
            def __init__(self, *args: Any, **kwargs: Any) -> None:
                now = time.monotonic()
                if not server._make_room(now, pool):
                    server.refused_pending += 1
                    raise _ConnectionLimitError
                super().__init__(*args, **kwargs)
                entries[id(self)] = (now, self)

            def connection_lost(self, exc: Exception | None) -> None:
                entries.pop(id(self), None)
                super().connection_lost(exc)

        return LimitedConnection

    def _loop_exception(self, loop: asyncio.AbstractEventLoop, context: dict[str, Any]) -> None:
        if isinstance(context.get("exception"), _ConnectionLimitError):
            return  # counted in refused_pending; the socket is already closed
        loop.default_exception_handler(context)

    async def _bind(self) -> None:
        asyncio.get_running_loop().set_exception_handler(self._loop_exception)
        kw = dict(
            process_request=self._process_request,
            max_size=TRANSPORT_MAX_BYTES,
            compression=None,  # per-message deflate costs latency for small JSON frames
            ping_interval=5,
            ping_timeout=10,
            open_timeout=self.config.handshake_timeout_s,
            logger=_ws_log,
        )
        if self.config.https_port is not None:
            cert, key = ensure_certificate(self.config.cert_dir)
            ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
            ctx.load_cert_chain(cert, key)
            # No TLS 1.3 session tickets: they arrive after the handshake, while a threaded
            # client (websockets' sync client: a reader thread beside the writer) sends its
            # upgrade request, and that exchange was then lost in 5 of 550 connections on a
            # busy 2-core machine (0 of 800 without tickets; an asyncio client, which never
            # reads and writes at once, 0 of 800 either way). A page connects once, so
            # resumption saves nothing.
            ctx.num_tickets = 0
            s = await serve(
                self._handler,
                self.config.host,
                self.config.https_port,
                ssl=ctx,
                create_connection=self._connection_class("https"),
                **kw,
            )
            self._servers.append(s)
            self.https_port = s.sockets[0].getsockname()[1]
        if self.config.http_port is not None:
            s = await serve(
                self._handler,
                "127.0.0.1",
                self.config.http_port,
                create_connection=self._connection_class("http"),
                **kw,
            )
            self._servers.append(s)
            self.http_port = s.sockets[0].getsockname()[1]

    async def _shutdown(self) -> None:
        for s in self._servers:
            s.close()
        for s in self._servers:
            await s.wait_closed()
        self._servers.clear()

    # -- HTTP ------------------------------------------------------------------------
    def _token_ok(self, query: str) -> bool:
        got = urllib.parse.parse_qs(query).get("token", [""])[0]
        return hmac.compare_digest(got.encode(), self.token.encode())

    def _process_request(self, connection: ServerConnection, request: Request) -> Response | None:
        for entries in self._pending.values():  # past the handshake: not pending any more
            entries.pop(id(connection), None)
        url = urllib.parse.urlsplit(request.path)
        if url.path == WS_PATH:
            if not self._token_ok(url.query):
                self.refused += 1
                return _response(HTTPStatus.FORBIDDEN, b"wrong or missing token\n", "text/plain")
            return None  # continue the WebSocket handshake
        if url.path in self._pages:
            _, ctype = _STATIC_FILES[url.path]
            return _response(HTTPStatus.OK, self._pages[url.path], ctype)
        return _response(HTTPStatus.NOT_FOUND, b"not found\n", "text/plain")

    # -- WebSocket -------------------------------------------------------------------
    async def _handler(self, ws: ServerConnection) -> None:
        cid = self._next_id
        self._next_id += 1
        self._clients[cid] = ws
        self._on_connect(cid)
        try:
            async for data in ws:
                try:
                    self._on_message(data, cid)
                except Exception:  # a callback bug must not kill the connection
                    log.exception("quest message callback failed")
        except ConnectionClosed:
            pass
        finally:
            # The close frame is known whether the loop ended quietly or by an exception.
            codes = {f.code for f in (ws.protocol.close_rcvd, ws.protocol.close_sent) if f}
            self.closes += 1
            if 1009 in codes:
                self.oversized_closes += 1
            self._clients.pop(cid, None)
            self._on_disconnect(cid)

    def send_to(self, cid: int, data: str | bytes) -> None:
        """Send to one page (any thread)."""
        ws, loop = self._clients.get(cid), self._loop
        if ws is not None and loop is not None:
            loop.call_soon_threadsafe(lambda: self._spawn(_safe_send(ws, data)))

    def close_client(self, cid: int, code: int, reason: str) -> None:
        """Close one page's connection after what was sent to it (any thread)."""
        ws, loop = self._clients.get(cid), self._loop
        if ws is not None and loop is not None:
            loop.call_soon_threadsafe(lambda: self._spawn(ws.close(code, reason[:120])))

    def _spawn(self, coro: Any) -> None:
        task = asyncio.ensure_future(coro)
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)

    @property
    def num_clients(self) -> int:
        return len(self._clients)

    def send(self, data: str | bytes) -> bool:
        """Send to every connected page from any thread; ``False`` if none is connected.

        Fire and forget: messages to a page whose socket buffer is still full are dropped
        (latest wins) so that a slow link never delays the control loop.
        """
        loop = self._loop
        if loop is None or not self._clients:
            return False

        def go() -> None:
            for ws in list(self._clients.values()):
                transport = ws.transport
                if transport is not None and transport.get_write_buffer_size() > (1 << 20):
                    continue
                task = asyncio.ensure_future(_safe_send(ws, data))
                self._tasks.add(task)
                task.add_done_callback(self._tasks.discard)

        loop.call_soon_threadsafe(go)
        return True

    # -- addresses -------------------------------------------------------------------
    def urls(self) -> list[str]:
        """Page URLs carrying the token: HTTPS per LAN address, then the localhost one."""
        q = urllib.parse.urlencode({"token": self.token})
        out = []
        if self.https_port is not None:
            hosts = (
                [a for a in local_addresses() if a != "127.0.0.1"] or ["127.0.0.1"]
                if self.config.host in ("0.0.0.0", "")
                else [self.config.host]
            )
            out += [f"https://{h}:{self.https_port}/?{q}" for h in hosts]
        if self.http_port is not None:
            out.append(f"http://localhost:{self.http_port}/?{q}")
        return out


async def _safe_send(ws: ServerConnection, data: str | bytes) -> None:
    with contextlib.suppress(ConnectionClosed):
        await ws.send(data)


def _response(status: HTTPStatus, body: bytes, ctype: str) -> Response:
    headers = Headers(
        [
            ("Content-Type", ctype),
            ("Content-Length", str(len(body))),
            ("Cache-Control", "no-store"),
            ("Connection", "close"),
        ]
    )
    return Response(status.value, status.phrase, headers, body)
