"""Replay page, video and viewer command.

The browser tests drive headless Chromium (Debian packages ``chromium``) through the
DevTools protocol over ``--remote-debugging-pipe`` (NUL-delimited JSON on fds 3/4), so they
need no pip package. Without Chromium they are skipped locally and fail under CI.
"""

from __future__ import annotations

import base64
import io
import json
import os
import queue
import shutil
import subprocess
import tempfile
import threading
import time
import urllib.request
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from redundancy.exceptions import InputError
from redundancy.outputs import replay as replay_mod
from redundancy.outputs import video as video_mod
from redundancy.outputs import view as view_mod
from redundancy.outputs.replay import ReplayData, write_replay
from redundancy.outputs.video import write_video

# one pytest-xdist worker runs the whole module: one headless Chromium for the module
pytestmark = pytest.mark.xdist_group("test_replay")

# ---------------------------------------------------------------- synthetic 3-link arm

L1, L2, L3 = 0.40, 0.35, 0.30  # link lengths [m]
OBST_R, SOI_R = 0.07, 0.20  # obstacle and surface-of-influence radii [m]


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    return m


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    m = np.eye(4)
    m[0, 0], m[0, 2], m[2, 0], m[2, 2] = c, s, -s, c
    return m


def _trans(x: float, y: float, z: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = x, y, z
    return m


def fk(q: np.ndarray) -> np.ndarray:
    """(4, 4, 4) world poses: joint frames 1..3 (turntable, shoulder, elbow) and the EE."""
    f0 = _rot_z(q[0])
    f1 = f0 @ _trans(0, 0, L1) @ _rot_y(q[1])
    f2 = f1 @ _trans(L2, 0, 0) @ _rot_y(q[2])
    f3 = f2 @ _trans(L3, 0, 0)
    return np.stack([f0, f1, f2, f3])


def joint_path(t: np.ndarray) -> np.ndarray:
    return np.stack(
        [1.2 * np.sin(0.8 * t), -0.7 + 0.35 * np.sin(1.1 * t), 1.0 + 0.5 * np.cos(0.9 * t)], axis=1
    )


# Bodies in link frames: [frame, kind, p0, p1, radius]
BODIES = np.array(
    [
        [0, 2, 0, 0, 0, 0, 0, L1, 0.05],  # column: cylinder
        [1, 0, 0, 0, 0, 0, 0, 0, 0.06],  # shoulder: sphere
        [1, 1, 0, 0, 0, L2, 0, 0, 0.04],  # upper arm: capsule
        [2, 1, 0, 0, 0, L3, 0, 0, 0.035],  # forearm: capsule
        [3, 0, 0, 0, 0, 0, 0, 0, 0.045],  # end effector: sphere
    ],
    dtype=float,
)


def _closest_on_segment(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    d = b - a
    s = np.clip(np.dot(p - a, d) / np.dot(d, d), 0.0, 1.0)
    return a + s * d


def make_data(n: int = 41, duration: float = 4.0) -> tuple[ReplayData, np.ndarray]:
    """Synthetic run and its (n, 4, 4, 4) frames computed by the FK above."""
    t = np.linspace(0.0, duration, n)
    q = joint_path(t)
    frames = np.stack([fk(qi) for qi in q])
    ee = frames[:, -1, :3, 3]
    centre = np.stack([0.45 + 0 * t, 0.5 - 0.25 * t, 0.45 + 0 * t], axis=1)  # moving sphere
    obstacles = np.zeros((n, 1, 8))
    obstacles[:, 0, 1:4] = centre
    obstacles[:, 0, 7] = OBST_R
    soi = obstacles.copy()
    soi[:, 0, 7] = SOI_R
    critical = np.full((n, 1, 7), np.nan)
    for i in range(n):
        a, b = frames[i, 2, :3, 3], frames[i, 3, :3, 3]  # forearm axis
        pa = _closest_on_segment(a, b, centre[i])
        u = (pa - centre[i]) / np.linalg.norm(pa - centre[i])
        dist = np.linalg.norm(pa - centre[i]) - OBST_R - BODIES[3, 8]
        if dist < SOI_R:
            critical[i, 0] = [*(pa - BODIES[3, 8] * u), *(centre[i] + OBST_R * u), dist]
    desired = ee + 0.02 * np.stack([np.sin(3 * t), np.cos(3 * t), 0 * t], axis=1)
    data = ReplayData(
        t=t,
        frames=frames,
        bodies=BODIES.copy(),
        obstacles=obstacles,
        obstacle_soi=soi,
        ee_desired=desired,
        ee_actual=ee.copy(),
        critical=critical,
        title="3-link test arm",
    )
    return data, frames


# ---------------------------------------------------------------- write_replay


def test_write_replay_embeds_json(tmp_path: Path) -> None:
    data, _ = make_data(n=12)
    out = write_replay(tmp_path / "sub" / "replay.html", data)
    text = out.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    assert "https://" not in text.split('<script id="replay-data"')[0]  # no external assets
    start = text.index('type="application/json">') + len('type="application/json">')
    page = json.loads(text[start : text.index("</script>", start)])
    np.testing.assert_array_equal(np.array(page["frames"]), data.frames)
    np.testing.assert_array_equal(np.array(page["t"]), data.t)
    inactive = int(np.flatnonzero(np.isnan(data.critical[:, 0, 0]))[0])
    assert page["critical"][inactive][0] == [None] * 7
    assert page["title"] == "3-link test arm"


def test_write_replay_escapes_script_end(tmp_path: Path) -> None:
    data, _ = make_data(n=3)
    data.title = "</script><b>x</b>"
    text = write_replay(tmp_path / "r.html", data).read_text(encoding="utf-8")
    assert text.count("</script>") == 2  # only the two real script elements end


def test_write_replay_subsamples(tmp_path: Path) -> None:
    data, frames = make_data(n=57)
    text = write_replay(tmp_path / "r.html", data, max_samples=10).read_text(encoding="utf-8")
    start = text.index('type="application/json">') + len('type="application/json">')
    page = json.loads(text[start : text.index("</script>", start)])
    idx = page["sample_index"]
    assert len(page["t"]) == len(idx) <= 10
    assert idx[0] == 0 and idx[-1] == 56
    np.testing.assert_array_equal(np.array(page["frames"]), frames[idx])


@pytest.mark.parametrize(
    ("field", "value", "needle"),
    [
        ("t", np.zeros((3, 2)), "ReplayData.t"),
        ("t", np.array([0.0, 2.0, 1.0]), "non-decreasing"),
        ("frames", np.zeros((3, 4, 4)), "ReplayData.frames"),
        ("frames", np.zeros((2, 4, 4, 4)), "ReplayData.frames"),
        ("bodies", np.zeros((5, 8)), "ReplayData.bodies"),
        ("bodies", np.array([[9, 0, 0, 0, 0, 0, 0, 0, 0.1]]), "frame_index"),
        ("bodies", np.array([[0, 5, 0, 0, 0, 0, 0, 0, 0.1]]), "kind"),
        ("obstacles", np.zeros((3, 1, 7)), "ReplayData.obstacles"),
        ("obstacle_soi", np.zeros((3, 2, 8)), "ReplayData.obstacle_soi"),
        ("ee_desired", np.zeros((3, 2)), "ReplayData.ee_desired"),
        ("ee_actual", np.zeros(3), "ReplayData.ee_actual"),
        ("critical", np.zeros((3, 1, 6)), "ReplayData.critical"),
        ("title", 3, "ReplayData.title"),
    ],
)
def test_write_replay_validates(tmp_path: Path, field: str, value: Any, needle: str) -> None:
    data, _ = make_data(n=3)
    setattr(data, field, value)
    with pytest.raises(InputError, match=needle) as info:
        write_replay(tmp_path / "r.html", data)
    assert "\n" not in str(info.value)
    assert not (tmp_path / "r.html").exists()


def test_write_replay_accepts_no_obstacles(tmp_path: Path) -> None:
    data, _ = make_data(n=4)
    data.obstacles = np.zeros((4, 0, 8))
    data.obstacle_soi = np.empty(0)
    data.critical = []
    assert write_replay(tmp_path / "r.html", data).stat().st_size > 100_000


def test_bundle_and_license_are_packaged() -> None:
    vendor = Path(replay_mod.__file__).parent / "vendor"
    assert (vendor / "replay.bundle.js").stat().st_size > 100_000
    assert "MIT License" in (vendor / "three.LICENSE").read_text(encoding="utf-8")


# ---------------------------------------------------------------- video


def _gif_frames(path: Path) -> tuple[int, float]:
    """(frames, total duration in s) of a GIF."""
    with Image.open(path) as im:
        total = 0.0
        for k in range(im.n_frames):
            im.seek(k)
            total += im.info.get("duration", 0) / 1000.0
        return im.n_frames, total


def test_write_video_plays_at_real_time(tmp_path: Path) -> None:
    data, _ = make_data(n=8)  # 8 samples over 4 s
    out = write_video(tmp_path / "run.gif", data, fps=10, progress=False)
    n, total = _gif_frames(out)
    assert n == 41  # 4 s at 10 frames/s, the 8 samples held between their times
    assert total == pytest.approx(4.0 + 0.1, rel=0.02)  # the last frame shows for 1/fps
    with Image.open(out) as im:
        assert im.size[0] > 100


def test_write_video_speed_and_one_frame_per_sample(tmp_path: Path) -> None:
    data, _ = make_data(n=8)
    n, total = _gif_frames(write_video(tmp_path / "a.gif", data, fps=10, speed=2.0,
                                       progress=False))
    assert n == 21 and total == pytest.approx(2.0 + 0.1, rel=0.02)
    n, total = _gif_frames(write_video(tmp_path / "b.gif", data, fps=10, speed=None,
                                       progress=False))
    assert n == 8 and total == pytest.approx(0.8, rel=0.02)


def test_write_video_caps_frames_but_keeps_the_duration(tmp_path: Path) -> None:
    data, _ = make_data(n=30)
    n, total = _gif_frames(write_video(tmp_path / "run.gif", data, fps=10, max_frames=5,
                                       progress=False))
    assert n == 5
    assert total == pytest.approx(4.0 + 1.0, rel=0.02)  # 1 frame/s: each shown longer


def test_write_video_title_inside_the_frame(tmp_path: Path) -> None:
    data, _ = make_data(n=3)
    data = replace(data, title="A very long title " * 8)
    out = write_video(tmp_path / "run.gif", data, fps=1, speed=None, progress=False)
    with Image.open(out) as im:
        px = np.asarray(im.convert("L"), float)
    # dark title text in the top rows, but nothing cut at the left and right edges there
    top = px[: px.shape[0] // 12]
    assert (top < 128).any()
    assert (top[:, :3] > 200).all() and (top[:, -3:] > 200).all()


def test_video_bodies_are_surfaces() -> None:
    """A capsule is drawn as closed surface polygons (side and hemispherical ends), a
    flat cylinder with two end disks, a sphere as a closed ball: every vertex lies on the
    primitive's surface."""
    a, b, r = np.zeros(3), np.array([0.0, 0.0, 0.3]), 0.05
    for kind in (0, 1, 2):
        polys = video_mod._primitive_quads(kind, a, b, r)
        assert len(polys) >= 18
        for p in polys:
            for v in p:
                if kind == 0:
                    assert np.linalg.norm(v - a) == pytest.approx(r)
                else:
                    z = np.clip(v[2], 0.0, 0.3)
                    d = np.linalg.norm(v - np.array([0.0, 0.0, z]))
                    if kind == 1:
                        assert d == pytest.approx(r)  # on the capsule's surface
                    else:
                        assert -1e-12 <= v[2] <= 0.3 + 1e-12 and d <= r + 1e-12
    disks = [p for p in video_mod._primitive_quads(2, a, b, r) if len(p) > 4]
    assert len(disks) == 2


def test_write_video_mp4_without_ffmpeg(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(video_mod.FFMpegWriter, "isAvailable", classmethod(lambda cls: False))
    data, _ = make_data(n=3)
    with pytest.raises(InputError, match="ffmpeg") as info:
        write_video(tmp_path / "run.mp4", data)
    assert "\n" not in str(info.value) and ".gif" in str(info.value)


def test_write_video_rejects_other_suffix(tmp_path: Path) -> None:
    data, _ = make_data(n=3)
    with pytest.raises(InputError, match=".avi"):
        write_video(tmp_path / "run.avi", data)


# ---------------------------------------------------------------- view command


def test_view_missing_replay(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=str(tmp_path / "replay.html")):
        view_mod.view(tmp_path, open_browser=False)


def test_view_opens_browser(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "replay.html").write_text("<html></html>")
    opened: list[str] = []
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(view_mod.webbrowser, "open", lambda url, **kw: opened.append(url) or True)
    url = view_mod.view(tmp_path)
    assert opened == [url] and url.startswith("file://") and url.endswith("replay.html")


def test_view_serves_without_display(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "replay.html").write_text("<html>hello replay</html>")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.delenv("BROWSER", raising=False)
    monkeypatch.setattr(view_mod.webbrowser, "open", lambda *a, **k: pytest.fail("no browser"))
    served: dict[str, str] = {}

    def fake_serve_forever(server: Any, poll_interval: float = 0.5) -> None:
        # Fetch the page from the real socket, then return as if interrupted.
        host, port = server.server_address[:2]
        th = threading.Thread(target=server.handle_request)
        th.start()
        with urllib.request.urlopen(f"http://{host}:{port}/replay.html", timeout=10) as r:
            served["body"] = r.read().decode()
        th.join(10)

    monkeypatch.setattr(view_mod.ThreadingHTTPServer, "serve_forever", fake_serve_forever)
    url = view_mod.view(tmp_path, open_browser=True, port=0)
    assert url.startswith("http://127.0.0.1:") and url.endswith("/replay.html")
    assert url in capsys.readouterr().out
    assert served["body"] == "<html>hello replay</html>"


# ---------------------------------------------------------------- headless Chromium

CHROMIUM_FLAGS = [
    "--headless",
    "--use-angle=swiftshader",  # software WebGL (SwiftShader), no GPU or display needed
    "--enable-unsafe-swiftshader",  # newer Chromium refuses the SwiftShader fallback without it
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
    "--no-default-browser-check",
    "--mute-audio",
    "--hide-scrollbars",
    "--window-size=640,480",
]
WIDTH, HEIGHT = 640, 480


def _find_chromium() -> str | None:
    env = os.environ.get("REDUNDANCY_CHROMIUM")
    if env:
        return env
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


class DevTools:
    """Minimal Chrome DevTools protocol client over --remote-debugging-pipe."""

    def __init__(self, exe: str) -> None:
        self.profile = tempfile.mkdtemp(prefix="replay-chromium-")
        flags = [*CHROMIUM_FLAGS, f"--user-data-dir={self.profile}", "--remote-debugging-pipe"]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            flags.append("--no-sandbox")  # Chromium's sandbox refuses to run as root
        self.log = open(Path(self.profile) / "stderr.log", "wb")  # noqa: SIM115
        # The pipe protocol reads fd 3 and writes fd 4; sh maps our stdin/stdout there.
        self.proc = subprocess.Popen(
            ["/bin/sh", "-c", 'exec "$0" "$@" 3<&0 4>&1 </dev/null >/dev/null', exe, *flags],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self.log,
        )
        self._next_id = 0
        self._replies: dict[int, dict[str, Any]] = {}
        self._events: queue.Queue[dict[str, Any]] = queue.Queue()
        self._cond = threading.Condition()
        threading.Thread(target=self._reader, daemon=True).start()
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)[
            "sessionId"
        ]

    def _reader(self) -> None:
        assert self.proc.stdout is not None
        buf = b""
        while True:
            chunk = self.proc.stdout.read1(65536)
            if not chunk:
                with self._cond:
                    self._cond.notify_all()
                return
            buf += chunk
            *msgs, buf = buf.split(b"\0")
            for raw in msgs:
                msg = json.loads(raw)
                if "id" in msg:
                    with self._cond:
                        self._replies[msg["id"]] = msg
                        self._cond.notify_all()
                else:
                    self._events.put(msg)

    def call(self, method: str, session: str | None = None, timeout: float = 60, **params: Any):
        self._next_id += 1
        msg: dict[str, Any] = {"id": self._next_id, "method": method, "params": params}
        if session:
            msg["sessionId"] = session
        assert self.proc.stdin is not None
        self.proc.stdin.write(json.dumps(msg).encode() + b"\0")
        self.proc.stdin.flush()
        deadline = time.monotonic() + timeout
        with self._cond:
            while self._next_id not in self._replies:
                left = deadline - time.monotonic()
                if left <= 0 or self.proc.poll() is not None:
                    raise RuntimeError(f"no reply to {method} (chromium log: {self.profile})")
                self._cond.wait(min(left, 0.5))
            reply = self._replies.pop(self._next_id)
        if "error" in reply:
            raise RuntimeError(f"{method}: {reply['error']}")
        return reply["result"]

    def page(self, method: str, **params: Any) -> dict[str, Any]:
        return self.call(method, session=self.session, **params)

    def eval(self, expression: str) -> Any:
        res = self.page(
            "Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True
        )
        if "exceptionDetails" in res:
            raise RuntimeError(f"page error in {expression!r}: {res['exceptionDetails']}")
        return res["result"].get("value")

    def open(self, url: str, timeout: float = 60) -> None:
        self.page(
            "Emulation.setDeviceMetricsOverride",
            width=WIDTH,
            height=HEIGHT,
            deviceScaleFactor=1,
            mobile=False,
        )
        self.page("Network.enable")
        self.page("Page.navigate", url=url)
        deadline = time.monotonic() + timeout
        while True:
            try:
                if self.eval("window.replayReady === true"):
                    break
            except RuntimeError:
                pass  # the old document's context may vanish mid-navigation
            if time.monotonic() > deadline:
                raise RuntimeError(f"replay page did not become ready: {url}")
            time.sleep(0.1)

    def requested_urls(self) -> list[str]:
        """URLs the page has requested so far (from Network.requestWillBeSent events)."""
        urls = []
        while not self._events.empty():
            ev = self._events.get()
            if ev.get("method") == "Network.requestWillBeSent":
                urls.append(ev["params"]["request"]["url"])
        return urls

    def screenshot(self) -> np.ndarray:
        # Two animation frames so the compositor has presented the last render.
        self.eval("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
        png = base64.b64decode(self.page("Page.captureScreenshot", format="png")["data"])
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)

    def close(self) -> None:
        try:
            self.call("Browser.close", timeout=10)
        except RuntimeError:
            pass
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(10)
        self.log.close()
        shutil.rmtree(self.profile, ignore_errors=True)


@pytest.fixture(scope="module")
def browser() -> Any:
    exe = _find_chromium()
    if exe is None:
        msg = "chromium not found (apt-get install -y chromium chromium-driver)"
        if os.environ.get("CI"):
            pytest.fail(msg + "; the browser tests must run in CI")
        pytest.skip(msg)
    dev = DevTools(exe)
    yield dev
    dev.close()


@pytest.fixture(scope="module")
def run(browser: DevTools, tmp_path_factory: pytest.TempPathFactory):
    data, frames = make_data()
    path = write_replay(tmp_path_factory.mktemp("replay") / "replay.html", data)
    browser.open(path.as_uri())
    return data, frames


def _set_time(browser: DevTools, seconds: float) -> dict[str, Any]:
    return browser.eval(f"window.replaySetTime({float(seconds)!r})")


def _changed_fraction(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.mean(np.abs(a - b).sum(axis=2) > 30))


def test_page_renders_offline(browser: DevTools, run: Any) -> None:
    assert browser.eval("!!document.querySelector('#viewport canvas')")  # WebGL context made
    assert browser.eval("document.getElementById('error') === null")
    assert browser.eval("!!document.getElementById('play')")
    # Self-contained: the page loads nothing but itself.
    urls = browser.requested_urls()
    assert urls and all(u.startswith(("file:", "data:", "about:", "blob:")) for u in urls), urls


def test_page_data_matches_fk(browser: DevTools, run: Any) -> None:
    data, _ = run
    for k in (0, 17, len(data.t) - 1):
        state = _set_time(browser, float(data.t[k]))
        assert state["index"] == k and abs(state["time"] - data.t[k]) < 1e-12
        page_frames = np.array(browser.eval(f"REPLAY_DATA.frames[{state['index']}]"))
        np.testing.assert_allclose(page_frames, fk(joint_path(data.t[k : k + 1])[0]), atol=1e-9)
    np.testing.assert_allclose(np.array(browser.eval("REPLAY_DATA.bodies")), BODIES, atol=0)
    inactive = int(np.flatnonzero(np.isnan(data.critical[:, 0, 0]))[0])
    assert browser.eval(f"REPLAY_DATA.critical[{inactive}][0]") == [None] * 7


def _arm_points(frames: np.ndarray) -> list[np.ndarray]:
    """World points on the arm's bodies: mid-link points and the sphere centres."""
    pts = []
    for b in BODIES:
        m = frames[int(b[0])]
        p0, p1 = m[:3, :3] @ b[2:5] + m[:3, 3], m[:3, :3] @ b[5:8] + m[:3, 3]
        pts.append(p0 if b[1] == 0 else 0.5 * (p0 + p1))
    return pts


def test_page_draws_arm(browser: DevTools, run: Any) -> None:
    data, frames = run
    k = 10
    _set_time(browser, float(data.t[k]))
    img = browser.screenshot()
    assert img.shape[:2] == (HEIGHT, WIDTH)
    background = img[HEIGHT // 3, WIDTH - 5]  # right edge, above the floor grid
    assert np.abs(img[:40, -60:] - background).sum(axis=2).max() < 10  # really empty there
    for p in _arm_points(frames[k]):
        x, y = browser.eval(f"window.replayProject({p[0]:.17g}, {p[1]:.17g}, {p[2]:.17g})")
        x, y = int(round(x)), int(round(y))
        assert 3 <= x < WIDTH - 3 and 3 <= y < HEIGHT - 60, (p, x, y)
        patch = img[y - 2 : y + 3, x - 2 : x + 3]
        drawn = np.abs(patch - background).sum(axis=2) > 30
        assert drawn.mean() > 0.6, f"arm not drawn at {p} -> pixel ({x}, {y})"


def test_page_time_changes_picture(browser: DevTools, run: Any) -> None:
    data, _ = run
    _set_time(browser, float(data.t[0]))
    first = browser.screenshot()
    _set_time(browser, float(data.t[0]))
    assert _changed_fraction(first, browser.screenshot()) < 0.001  # rendering is stable
    state = _set_time(browser, float(data.t[25]))
    assert state["index"] == 25
    assert _changed_fraction(first, browser.screenshot()) > 0.005

    # The slider drives the same state as replaySetTime.
    _set_time(browser, float(data.t[0]))
    state = browser.eval(
        "(() => { const s = document.getElementById('time-slider'); s.value = '30';"
        " s.dispatchEvent(new Event('input')); return window.replayState(); })()"
    )
    assert state["index"] == 30 and abs(state["time"] - data.t[30]) < 1e-12
    assert browser.eval("document.getElementById('time-text').textContent").startswith("3.000 s")
    assert _changed_fraction(first, browser.screenshot()) > 0.005


def test_page_play(browser: DevTools, run: Any) -> None:
    data, _ = run
    _set_time(browser, float(data.t[0]))
    first = browser.screenshot()
    browser.eval("document.getElementById('play').click()")
    assert browser.eval("window.replayState().playing") is True
    deadline = time.monotonic() + 20
    while browser.eval("window.replayState().time") < 0.5:
        assert time.monotonic() < deadline, "playback did not advance"
        time.sleep(0.1)
    browser.eval("document.getElementById('play').click()")
    state = browser.eval("window.replayState()")
    assert state["playing"] is False and state["index"] > 0
    assert _changed_fraction(first, browser.screenshot()) > 0.005


def test_cli_replay_frames_match_the_log(browser: DevTools, tmp_path: Path) -> None:
    """A real `redundancy run`: the page's frames at a chosen time equal robot.frames(q(t))
    with q read back from log.csv (not from the code path that built the page)."""
    import redundancy as rd
    from redundancy.cli import main
    from redundancy.outputs.log import read_log
    from redundancy.reproduce import scenario_dir

    out = tmp_path / "run"
    assert (
        main(["run", str(scenario_dir() / "fig3_17_w1e-2.toml"), "--out", str(out), "--quiet"]) == 0
    )
    log = read_log(out / "log.csv")
    browser.open((out / "replay.html").as_uri())
    robot = rd.robots.rediestro()
    for k in (0, 150, len(log["t"]) - 1):
        state = _set_time(browser, float(log["t"][k]))
        idx = browser.eval(f"REPLAY_DATA.sample_index[{state['index']}]")
        q = np.array([log[f"q{i}"][idx] for i in range(1, 8)])
        page = np.array(browser.eval(f"REPLAY_DATA.frames[{state['index']}]"))
        np.testing.assert_allclose(page, robot.frames(q), atol=1e-8)  # log keeps 10 digits
    n_obst = browser.eval("REPLAY_DATA.obstacles[0].length")
    assert n_obst == 1


def _legend_keys(browser: DevTools) -> list[str]:
    return browser.eval(
        "[...document.querySelectorAll('#legend [data-key]')].map(e => e.dataset.key)")


def test_page_legend_lists_only_what_the_run_has(browser: DevTools, tmp_path: Path) -> None:
    data, _ = make_data(n=12)
    browser.open(write_replay(tmp_path / "full.html", data).as_uri())
    assert _legend_keys(browser) == ["desired", "actual", "obstacle", "critical"]
    bare = replace(data, obstacles=np.zeros((12, 0, 8)), obstacle_soi=np.zeros((12, 0, 8)),
                   critical=np.zeros((12, 0, 7)))
    browser.open(write_replay(tmp_path / "bare.html", bare).as_uri())
    assert _legend_keys(browser) == ["desired", "actual"]
    assert browser.eval("document.getElementById('status').textContent") == ""


def test_page_marks_penetration_and_shows_a_scale(browser: DevTools, tmp_path: Path) -> None:
    data, _ = make_data(n=12)
    pen = np.zeros(12)
    pen[5] = 0.0123
    browser.open(write_replay(tmp_path / "pen.html", replace(data, penetration=pen)).as_uri())
    assert "penetration" in _legend_keys(browser)
    _set_time(browser, float(data.t[5]))
    assert browser.eval("document.getElementById('status').textContent") == "penetration 1.2 cm"
    _set_time(browser, float(data.t[2]))
    assert "no penetration" in browser.eval("document.getElementById('status').textContent")
    scale = browser.eval("window.REPLAY_SCALE")
    mant = scale / 10 ** np.floor(np.log10(scale))
    assert min(abs(mant - m) for m in (1, 2, 5)) < 1e-9  # a round length
    text = browser.eval("document.getElementById('scale-text').textContent")
    assert text.startswith("scale bar ")


def test_page_says_when_a_hard_limit_was_relaxed(browser: DevTools, tmp_path: Path) -> None:
    data, _ = make_data(n=12)
    rel = np.zeros(12)
    rel[4] = 0.0371
    browser.open(write_replay(tmp_path / "rel.html", replace(data, relaxed=rel)).as_uri())
    assert "relaxed" in _legend_keys(browser)
    _set_time(browser, float(data.t[4]))
    text = browser.eval("document.getElementById('status').textContent")
    assert text == "hard limit relaxed by 0.037 m/s (or rad/s)"
    _set_time(browser, float(data.t[2]))
    assert "relaxed" not in browser.eval("document.getElementById('status').textContent")
    with pytest.raises(InputError, match="relaxed"):
        write_replay(tmp_path / "bad.html", replace(data, relaxed=-rel))
