"""The HTML animation player in a real browser (headless Chromium, driven over the DevTools
protocol through a pipe: nothing to install from PyPI).

It must render its 9 buttons with visible icons, fetch nothing from the network, and play:
clicking "play" advances the frame, "pause" stops it. Skipped only when Chromium is absent
(``apt-get install chromium``); CI installs it and sets DIPC_BROWSER_REQUIRED=1, so there a
missing browser fails instead.
"""

from __future__ import annotations

import base64
import io
import json
import math
import os
import queue
import shutil
import subprocess
import threading
import time

import numpy as np
import pytest
from PIL import Image

import dipc
import dipc.animate as A

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if CHROMIUM is None and os.environ.get("DIPC_BROWSER_REQUIRED"):
    raise RuntimeError("DIPC_BROWSER_REQUIRED is set but no chromium is installed")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium here: apt-get install chromium")

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--force-device-scale-factor=1", "--window-size=900,700",
         "--remote-debugging-pipe"]
TIMEOUT = 60.0


class Browser:
    """Chromium with the DevTools protocol on fds 3 (commands in) and 4 (replies out)."""

    def __init__(self, user_dir):
        cmd_r, cmd_w = os.pipe()
        out_r, out_w = os.pipe()

        def child_fds():
            a, b = os.dup(cmd_r), os.dup(out_w)  # above 4, so the dup2s below cannot clash
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.proc = subprocess.Popen([CHROMIUM, *FLAGS, f"--user-data-dir={user_dir}",
                                      "about:blank"], preexec_fn=child_fds, pass_fds=(3, 4),
                                     stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        os.close(cmd_r)
        os.close(out_w)
        self._w = os.fdopen(cmd_w, "wb", buffering=0)
        self._r = os.fdopen(out_r, "rb", buffering=0)
        self._next = 0
        self.replies: dict[int, dict] = {}
        self.events: list[dict] = []
        self._q: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        buf = b""
        while True:
            chunk = self._r.read(65536)
            if not chunk:
                self._q.put(None)
                return
            buf += chunk
            *msgs, buf = buf.split(b"\0")
            for m in msgs:
                self._q.put(json.loads(m))

    def _pump(self, until):
        deadline = time.monotonic() + TIMEOUT
        while not until():
            try:
                msg = self._q.get(timeout=max(deadline - time.monotonic(), 0.01))
            except queue.Empty:
                raise AssertionError("chromium did not answer in time") from None
            if msg is None:
                raise AssertionError("chromium exited")
            if "id" in msg:
                self.replies[msg["id"]] = msg
            else:
                self.events.append(msg)

    def send(self, method, session=None, **params):
        self._next += 1
        n = self._next
        msg = {"id": n, "method": method, "params": params}
        if session:
            msg["sessionId"] = session
        self._w.write(json.dumps(msg).encode() + b"\0")
        self._pump(lambda: n in self.replies)
        reply = self.replies.pop(n)
        assert "error" not in reply, (method, reply["error"])
        return reply["result"]

    def wait_event(self, method):
        self._pump(lambda: any(e["method"] == method for e in self.events))

    def close(self):
        try:
            self._w.write(json.dumps({"id": 0, "method": "Browser.close"}).encode() + b"\0")
        except OSError:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    """The saved player of a 3-second made-up run, loaded in Chromium: (browser, session)."""
    n = 61
    t = np.linspace(0.0, 3.0, n)
    s = np.zeros((n, 6))
    s[:, 0] = 0.3 * np.sin(t)
    s[:, 2] = math.pi / 2 - 0.5 * np.cos(t)
    u = np.column_stack([np.cos(3 * t), np.sin(2 * t)])
    traj = dipc.Trajectory(t=t, states=s, inputs=u, modes=np.zeros(n, dtype=np.int64),
                           mode_names=("hold",))
    tmp = tmp_path_factory.mktemp("player")
    path = A.save(traj, tmp / "a.html", fps=10, dpi=40)
    br = Browser(tmp / "profile")
    try:
        target = br.send("Target.createTarget", url="about:blank")["targetId"]
        session = br.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Network", "Runtime"):
            br.send(f"{domain}.enable", session)
        br.send("Page.navigate", session, url=path.as_uri())
        br.wait_event("Page.loadEventFired")
        yield br, session, path
    finally:
        br.close()


def js(page, expr):
    br, session, _ = page
    res = br.send("Runtime.evaluate", session, expression=expr, returnByValue=True,
                  awaitPromise=True)
    assert "exceptionDetails" not in res, res
    return res["result"].get("value")


def test_the_page_fetches_nothing(page):
    br, _, path = page
    assert "http" not in path.read_text(encoding="utf-8")
    urls = [e["params"]["request"]["url"] for e in br.events
            if e["method"] == "Network.requestWillBeSent"]
    assert any(u.startswith("file:") for u in urls)  # the page itself was seen
    assert [u for u in urls if not u.startswith(("file:", "data:"))] == []


def test_nine_buttons_with_visible_icons(page):
    br, session, _ = page
    boxes = js(page, """[...document.querySelectorAll('.dipc-player button')].map(b => {
        const r = b.getBoundingClientRect(), i = b.querySelector('svg').getBoundingClientRect();
        return [b.dataset.act, r.x, r.y, r.width, r.height, i.width, i.height]; })""")
    assert len(boxes) == 9
    shot = br.send("Page.captureScreenshot", session, format="png")["data"]
    img = np.asarray(Image.open(io.BytesIO(base64.b64decode(shot))).convert("L"), dtype=int)
    for act, x, y, w, h, iw, ih in boxes:
        assert w > 10 and h > 10 and iw > 5 and ih > 5, act
        inner = img[int(y) + 3:int(y + h) - 3, int(x) + 3:int(x + w) - 3]  # inside the border
        # the icon: dark pixels on the light button face
        assert (inner < 80).sum() >= 15, f"button {act} is blank"
        assert (inner > 200).sum() >= 15, f"button {act} has no face"


def test_play_advances_and_pause_stops(page):
    assert js(page, "document.querySelector('.dipc-player').dataset.frame") == "0"
    first = js(page, "document.querySelector('.dipc-player img').src")
    assert first.startswith("data:image/png;base64,")
    js(page, "document.querySelector('button[data-act=play]').click()")
    deadline = time.monotonic() + 20  # 10 fps: two frames take 0.2 s (more on a busy machine)
    while (frame := int(js(page, "document.querySelector('.dipc-player').dataset.frame"))) < 2:
        assert time.monotonic() < deadline, "playing does not advance the frame"
        time.sleep(0.05)
    assert js(page, "document.querySelector('.dipc-player').dataset.playing") == "1"
    assert js(page, "document.querySelector('.dipc-player img').src") != first
    js(page, "document.querySelector('button[data-act=pause]').click()")
    frame = int(js(page, "document.querySelector('.dipc-player').dataset.frame"))
    assert f"t = {0.1 * frame:.3f} s" in js(page, "document.querySelector('.label').textContent")
    held = js(page, "document.querySelector('.dipc-player').dataset.frame")
    time.sleep(0.4)
    assert js(page, "document.querySelector('.dipc-player').dataset.frame") == held
    js(page, "document.querySelector('button[data-act=last]').click()")
    assert js(page, "document.querySelector('.dipc-player').dataset.frame") == "30"
