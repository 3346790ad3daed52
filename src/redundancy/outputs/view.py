"""Open a run's ``replay.html``: in a browser, or by serving it on 127.0.0.1."""

from __future__ import annotations

import functools
import os
import sys
import webbrowser
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

from redundancy.exceptions import InputError

REPLAY_NAME = "replay.html"


def _display_available() -> bool:
    # On X11/Wayland systems a graphical browser needs a display; without one webbrowser
    # may pick a terminal browser or fail silently. macOS and Windows always have a desktop.
    if not sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        return True
    return bool(
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or os.environ.get("BROWSER")
    )


class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:  # noqa: A002
        pass  # one line per request would drown the address we printed


def make_server(directory: str | Path, port: int = 0) -> ThreadingHTTPServer:
    """An HTTP server for ``directory`` bound to 127.0.0.1 (``port`` 0 picks a free one)."""
    handler = functools.partial(_QuietHandler, directory=str(directory))
    try:
        return ThreadingHTTPServer(("127.0.0.1", port), handler)
    except OSError as exc:
        raise InputError(f"cannot serve on 127.0.0.1:{port}: {exc.strerror or exc}") from None


def view(run_dir: str | Path, open_browser: bool = True, port: int = 0) -> str:
    """Show ``run_dir/replay.html``.

    Opens it in the default browser when possible. Otherwise (``open_browser`` False, no
    display, or the browser cannot be started) serves ``run_dir`` on 127.0.0.1:``port``
    (0 = any free port), prints the address and blocks until Ctrl-C.

    Returns:
        The URL that was opened or served.

    Raises:
        InputError: ``run_dir/replay.html`` does not exist, or the port cannot be bound.
    """
    run_dir = Path(run_dir)
    page = run_dir / REPLAY_NAME
    if not page.is_file():
        raise InputError(f"no replay found: {page} does not exist")

    if open_browser and _display_available():
        url = page.resolve().as_uri()
        try:
            opened = webbrowser.open(url)
        except webbrowser.Error:
            opened = False
        if opened:
            print(f"opened {url}", flush=True)
            return url

    server = make_server(run_dir, port)
    host, bound = server.server_address[:2]
    url = f"http://{host}:{bound}/{REPLAY_NAME}"
    print(f"serving {run_dir} at {url} (Ctrl-C to stop)", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
    return url
