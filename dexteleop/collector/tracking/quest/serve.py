"""``dexteleop-quest-serve``: serve the Quest page and print the frame rate it streams."""

from __future__ import annotations

import argparse
import sys
import time

from dexteleop.collector.tracking.quest.quest_server import QuestServerConfig
from dexteleop.collector.tracking.quest.quest_source import QuestTrackingSource


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="dexteleop-quest-serve",
        description="Serve the dexteleop WebXR page for a Meta Quest 3 and report frames/s.",
    )
    p.add_argument("--host", default="0.0.0.0", help="HTTPS interface (default: all)")
    p.add_argument("--https-port", type=int, default=8443, help="HTTPS port (default 8443)")
    p.add_argument(
        "--http-port",
        type=int,
        default=8080,
        help="plain-HTTP port on 127.0.0.1 for `adb reverse` (default 8080)",
    )
    p.add_argument("--no-https", action="store_true", help="serve only http://localhost")
    p.add_argument("--token", default=None, help="session token (default: random)")
    p.add_argument("--seconds", type=float, default=None, help="stop after this long")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    cfg = QuestServerConfig(
        host=args.host,
        https_port=None if args.no_https else args.https_port,
        http_port=args.http_port,
        token=args.token,
    )
    source = QuestTrackingSource(cfg)
    source.connect()
    print("dexteleop Quest server; open one of these in the Quest browser:", flush=True)
    for url in source.server.urls():
        print(f"  {url}", flush=True)
    if source.server.http_port is not None:
        print(
            f"  (over USB: adb reverse tcp:{source.server.http_port} "
            f"tcp:{source.server.http_port})",
            flush=True,
        )
    t0 = last_t = time.monotonic()
    last_n = 0
    try:
        while args.seconds is None or time.monotonic() - t0 < args.seconds:
            time.sleep(1.0)
            now = time.monotonic()
            st = source.status(now)
            rate = (st.frames_accepted - last_n) / (now - last_t)
            last_n, last_t = st.frames_accepted, now
            for ev in source.poll_events():
                print(f"gesture: {ev.kind.value}", flush=True)
            hands = " ".join(f"{s}={'lost' if lost else 'ok'}" for s, lost in st.hand_lost.items())
            print(
                f"{rate:5.1f} frames/s  clients={source.server.num_clients}  {hands}  "
                f"rejected={st.rejected_total}  refused={source.server.refused}",
                flush=True,
            )
    except KeyboardInterrupt:
        pass
    finally:
        source.disconnect()
    return 0


if __name__ == "__main__":
    sys.exit(main())
