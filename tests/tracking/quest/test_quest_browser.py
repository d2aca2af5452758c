"""The Quest page in a real browser: headless Chromium + Meta's WebXR emulator (iwer).

Needs Debian's ``chromium`` and ``web/node_modules/iwer`` (``npm install`` in ``web/``);
skipped with the reason when either is missing.
"""

from __future__ import annotations

import itertools
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import websockets.sync.client as ws_client
from websockets.exceptions import InvalidStatus

from dexteleop.tracking.hand_joints import WEBXR_JOINT_NAMES
from dexteleop.tracking.quest.quest_message import FrameMessage, parse_client_message
from dexteleop.tracking.quest.quest_server import QuestServerConfig
from dexteleop.tracking.quest.quest_source import QuestTrackingSource

pytestmark = pytest.mark.browser

REPO = Path(__file__).resolve().parents[3]
IWER_JS = REPO / "web" / "node_modules" / "iwer" / "build" / "iwer.js"
CHROMIUM = os.environ.get("DEXTELEOP_CHROMIUM") or shutil.which("chromium") or ""
LAN_HOST = "quest-host.test"
CHROMIUM_FLAGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    # A host name that is not localhost, for the page as a LAN address serves it: over plain
    # HTTP it is not a secure context (127.0.0.0/8 and localhost are).
    f"--host-resolver-rules=MAP {LAN_HOST} 127.0.0.1",
]

# Installs the emulated Quest 3 before the page runs, and records the emulator's own joint
# poses (via getJointPose, an API the page does not use) on every XR frame, keyed by time.
SETUP_JS = f"""
(() => {{
  const device = new IWER.XRDevice(IWER.metaQuest3);
  device.primaryInputMode = 'hand';
  device.installRuntime({{ forceInstall: true }});
  window.__iwer = device;
  window.__truth = [];
  const JOINTS = {json.dumps(list(WEBXR_JOINT_NAMES))};
  const request = navigator.xr.requestSession.bind(navigator.xr);
  navigator.xr.requestSession = async (...args) => {{
    const session = await request(...args);
    const space = await session.requestReferenceSpace('local-floor');
    session.requestAnimationFrame(function cb(t, frame) {{
      session.requestAnimationFrame(cb);
      const rec = {{ t: t }};
      for (const src of session.inputSources) {{
        if (!src.hand) continue;
        rec[src.handedness] = JOINTS.map((n) => {{
          const jp = frame.getJointPose(src.hand.get(n), space);
          return jp ? [jp.transform.position.x, jp.transform.position.y,
                       jp.transform.position.z] : null;
        }});
      }}
      window.__truth.push(rec);
      if (window.__truth.length > 5000) window.__truth.shift();
    }});
    return session;
  }};
}})();
"""


class RecordingQuestSource(QuestTrackingSource):
    """Keeps every accepted message, to compare against the emulator."""

    def __init__(self, *a, **k) -> None:
        super().__init__(*a, **k)
        self.messages: list[FrameMessage] = []

    def _on_message(self, data, cid) -> None:
        before = self.status().frames_accepted
        super()._on_message(data, cid)
        if self.status().frames_accepted > before:
            msg = parse_client_message(data)
            assert isinstance(msg, FrameMessage)
            self.messages.append(msg)


def _requirements() -> str | None:
    if not CHROMIUM or not Path(CHROMIUM).exists():
        return "Debian chromium not installed (apt-get install chromium)"
    if not IWER_JS.is_file():
        return "web/node_modules/iwer missing (run npm install in web/)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "python playwright not installed"
    return None


@pytest.fixture(scope="module")
def browser():
    reason = _requirements()
    if reason:
        pytest.skip(reason)
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as profile, sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=CHROMIUM_FLAGS
        )
        yield ctx
        ctx.close()


@pytest.fixture()
def source(tmp_path):
    src = RecordingQuestSource(
        QuestServerConfig(https_port=None, http_port=0, cert_dir=str(tmp_path)),
        lost_timeout_s=1.0,
    )
    src.connect()
    yield src
    src.disconnect()


def _emulated_page(browser, source, token: str | None = None):
    """A page on the Quest server with Meta's WebXR emulator installed (``token``: the
    source's own when None)."""
    page = browser.new_page()
    page.add_init_script(path=str(IWER_JS))
    page.add_init_script(SETUP_JS)
    token = source.token if token is None else token
    page.goto(f"http://127.0.0.1:{source.server.http_port}/?token={token}")
    return page


def _wait(pred, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pred():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


@pytest.mark.slow
def test_emulated_quest_streams_hands_matching_the_emulator(browser, source):
    page = _emulated_page(browser, source)
    page.wait_for_function("window.dexteleop && window.dexteleop.connected", timeout=20000)
    page.wait_for_function("!document.getElementById('enter').disabled", timeout=20000)
    page.click("#enter")
    _wait(lambda: len(source.messages) > 10, 30, "first frames")

    # Scripted path: the right hand draws a circle, the left hand pinches halfway.
    n0 = len(source.messages)
    xr0 = page.evaluate("window.dexteleop.xrFrames")
    for k in range(40):
        a = 2 * np.pi * k / 40
        page.evaluate(
            f"window.__iwer.hands.right.position.set({0.2 + 0.1 * np.cos(a)}, "
            f"{1.3 + 0.1 * np.sin(a)}, -0.4)"
        )
        if k == 20:
            page.evaluate("window.__iwer.hands.left.poseId = 'pinch'")
        time.sleep(0.03)
    time.sleep(0.3)
    xr1 = page.evaluate("window.dexteleop.xrFrames")
    # Snapshot the received frames before the emulator's record: the record of a frame is
    # written before the page sends it, so every received frame has its record.
    msgs = source.messages[n0:]
    truth = {rec["t"]: rec for rec in page.evaluate("window.__truth")}

    # Every XR frame is streamed (none dropped on a local link), so the received rate is
    # the emulator's frame rate.
    assert len(msgs) >= 0.9 * (xr1 - xr0) > 0

    matched = 0
    right_x = []
    for m in msgs:
        rec = truth.get(m.t_ms)
        if rec is None:
            continue
        for side in ("left", "right"):
            assert m.hands[side] is not None, f"{side} hand missing in frame {m.seq}"
            want = np.array(rec[side], dtype=float)
            np.testing.assert_allclose(m.hands[side].positions, want, atol=1e-3, rtol=0)
        right_x.append(m.hands["right"].positions[0, 0])
        matched += 1
    assert matched >= 0.95 * len(msgs)
    # The hand really moved along the path (not a static pose matched trivially).
    assert np.ptp(right_x) > 0.1
    # Head pose as the emulator places it, seq strictly increasing, nothing rejected.
    assert abs(msgs[-1].head.position[1] - 1.6) < 0.05
    assert all(b.seq > a.seq for a, b in itertools.pairwise(msgs))
    st = source.status()
    assert st.rejected_total == 0 and not st.lost

    # Feedback reaches the page: force bars and a head-camera image.
    source.send_feedback({"left": np.ones(5), "right": np.zeros(5)}, recording=True)
    img = np.zeros((48, 64, 3), np.uint8)
    img[:, :32] = 255
    source._last_image_t = -np.inf
    assert source.send_image(img)
    page.wait_for_function(
        "window.dexteleop.images >= 1 && window.dexteleop.feedback", timeout=10000
    )
    fb = page.evaluate("window.dexteleop.feedback")
    assert fb["recording"] is True and fb["forces"]["left"] == [1.0] * 5
    page.close()


def test_wrong_token_is_refused(browser, source):
    url = f"ws://127.0.0.1:{source.server.http_port}/ws?token=not-the-token"
    with pytest.raises(InvalidStatus) as e:
        ws_client.connect(url, open_timeout=5).close()
    assert e.value.response.status_code == 403

    page = _emulated_page(browser, source, token="wrong")
    page.wait_for_function("window.dexteleop && window.dexteleop.refused", timeout=20000)
    assert source.server.num_clients == 0 and source.status().frames_accepted == 0
    assert source.server.refused >= 2
    page.close()


# Why "Enter VR" is off, by case: what the page is given before it loads, where it is
# opened from, and the reason it must name.
UNAVAILABLE = {
    "no-webxr": ("delete Navigator.prototype.xr;", "127.0.0.1", "has no WebXR"),
    "no-immersive-vr": (
        "navigator.xr.isSessionSupported = () => Promise.resolve(false);",
        "127.0.0.1",
        "cannot start a VR session",
    ),
    "insecure": (None, LAN_HOST, "is not a secure origin"),
}


@pytest.mark.parametrize("reason", list(UNAVAILABLE))
def test_the_page_says_why_enter_vr_is_unavailable_and_what_to_do(browser, source, reason):
    script, host, why = UNAVAILABLE[reason]
    port = source.server.http_port
    page = browser.new_page()
    if script:
        page.add_init_script(script)
    page.goto(f"http://{host}:{port}/?token={source.token}")
    page.wait_for_selector("#xr-help:not([hidden])", timeout=20000)
    assert page.get_attribute("#xr-help", "data-reason") == reason
    assert page.evaluate("window.dexteleop.xrUnavailable") == reason
    assert page.is_disabled("#enter")
    assert page.evaluate("window.isSecureContext") is (reason != "insecure")
    text = " ".join(page.inner_text("#xr-help").split())
    assert "Enter VR is unavailable: " in text and why in text, text
    for advice in (
        "Meta Quest browser",
        f"adb reverse tcp:{port} tcp:{port}",
        f"http://localhost:{port}/?token={source.token}",
        "https://",
        "accept its certificate first",
        "WebXR emulator",
        "iwer",
    ):
        assert advice in text, (advice, text)
    # The connection status below keeps its own line; the reason stays.
    page.wait_for_function("window.dexteleop.connected", timeout=20000)
    assert page.is_visible("#xr-help")
    page.close()


def test_under_the_emulator_the_page_enters_vr_and_shows_no_reason(browser, source):
    page = _emulated_page(browser, source)
    page.wait_for_function("!document.getElementById('enter').disabled", timeout=20000)
    assert not page.is_visible("#xr-help")
    assert page.evaluate("window.dexteleop.xrUnavailable") is None
    page.click("#enter")
    page.wait_for_function("window.dexteleop.xrFrames > 5", timeout=20000)
    page.close()
