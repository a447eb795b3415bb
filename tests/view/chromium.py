"""A small DevTools-protocol client for headless Chromium (Debian's ``chromium``), for the viewer's tests.

:class:`Browser` starts Chromium headless with the network disabled (no background networking, and every
request that is not ``file:``, ``data:`` or ``blob:`` is failed by the protocol's request interception and
recorded in :attr:`Browser.blocked`), opens one page, evaluates and polls JavaScript (:meth:`Browser.wait_for`),
sends mouse events and takes screenshots. WebGL runs on SwiftShader (software), as on machines without a GPU.
"""

from __future__ import annotations

import base64
import itertools
import json
import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
    "--disable-default-apps", "--disable-extensions", "--mute-audio", "--remote-debugging-port=0",
    "--remote-allow-origins=*",
)  # fmt: skip
#: Deadline [s] for the browser to start, answer one DevTools command, or make a polled condition hold:
#: generous, for a 2-core machine busy with other work. Software WebGL then draws a frame every 1-2 s; at load
#: 5 (two busy loops beside other tests) the slowest wait of test_browser.py, the scene redrawn after the first
#: click, took 65 s, and the whole test up to 385 s at load 8.
DEADLINE = 900.0


def chromium_path() -> str | None:
    """The Chromium executable, or None if it is not installed."""
    return next((found for name in ("chromium", "chromium-browser") if (found := shutil.which(name))), None)


class Browser:
    """Headless Chromium with one page (use as a context manager)."""

    def __init__(self, width: int = 1280, height: int = 800) -> None:
        import websocket  # websocket-client

        executable = chromium_path()
        if executable is None:
            raise RuntimeError("chromium is not installed")
        self.profile = tempfile.mkdtemp(prefix="mvreach-chromium-")
        self.process = subprocess.Popen(
            [executable, *FLAGS, f"--user-data-dir={self.profile}", f"--window-size={width},{height}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True,
        )  # fmt: skip
        address = self._devtools_address(time.monotonic() + DEADLINE)
        port = re.search(r":(\d+)/", address).group(1)  # type: ignore[union-attr]
        pages = self._json(f"http://127.0.0.1:{port}/json/list")
        page = next(entry for entry in pages if entry["type"] == "page")
        self.socket = websocket.create_connection(page["webSocketDebuggerUrl"], timeout=DEADLINE, suppress_origin=True)
        self._ids = itertools.count(1)
        self.blocked: list[str] = []
        self.requested: list[str] = []
        self.call("Page.enable")
        self.call("Runtime.enable")
        self.call("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1, mobile=False)
        self.call("Fetch.enable", patterns=[{"urlPattern": "*"}])

    def _devtools_address(self, deadline: float) -> str:
        assert self.process.stderr is not None
        while time.monotonic() < deadline:
            line = self.process.stderr.readline()
            if "DevTools listening on" in line:
                return line.split("DevTools listening on", 1)[1].strip()
            if not line and self.process.poll() is not None:
                break
        raise RuntimeError("chromium did not start its DevTools endpoint")

    @staticmethod
    def _json(url: str) -> Any:
        import urllib.request

        with urllib.request.urlopen(url, timeout=DEADLINE) as response:  # the browser's own endpoint on 127.0.0.1
            return json.loads(response.read())

    def _handle(self, message: dict[str, Any]) -> None:
        """Answer request interception: let local content through, fail (and record) everything else."""
        if message.get("method") != "Fetch.requestPaused":
            return
        request_id, url = message["params"]["requestId"], message["params"]["request"]["url"]
        self.requested.append(url)
        if url.startswith(("file:", "data:", "blob:")):
            self._send("Fetch.continueRequest", requestId=request_id)
        else:
            self.blocked.append(url)
            self._send("Fetch.failRequest", requestId=request_id, errorReason="InternetDisconnected")

    def _send(self, method: str, **params: Any) -> int:
        number = next(self._ids)
        self.socket.send(json.dumps({"id": number, "method": method, "params": params}))
        return number

    def call(self, method: str, **params: Any) -> Any:
        """Send one DevTools command and return its result (events that arrive meanwhile are handled)."""
        number = self._send(method, **params)
        while True:
            message = json.loads(self.socket.recv())
            if message.get("id") == number:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})
            self._handle(message)

    def open(self, path: Path) -> None:
        self.call("Page.navigate", url=path.resolve().as_uri())

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression (awaited if it is a promise)."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        return result.get("result", {}).get("value")

    def wait_for(self, expression: str, timeout: float = DEADLINE, report: str = "null") -> Any:
        """Poll a JavaScript expression until it is truthy; its value.

        ``timeout`` [s] is a deadline, not a wait: the poll returns as soon as the expression holds. On
        timeout the error shows the last value of the JavaScript expression ``report``.
        """
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            time.sleep(0.1)
        raise TimeoutError(f"{expression} did not hold within {timeout:.0f} s; {report} = {self.evaluate(report)}")

    def click(self, x: float, y: float) -> None:
        """A left click at page coordinates (x, y) [CSS px]."""
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            extra = {"button": "left", "clickCount": 1} if kind != "mouseMoved" else {}
            self.call("Input.dispatchMouseEvent", type=kind, x=x, y=y, **extra)

    def screenshot(self, path: Path | None = None) -> np.ndarray:
        """The page as an RGB array (H, W, 3) of uint8 (also written to ``path`` as PNG if given)."""
        import io

        from PIL import Image

        data = base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
        if path is not None:
            path.write_bytes(data)
        return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))

    def close(self) -> None:
        try:
            self.socket.close()
        finally:
            os.killpg(self.process.pid, signal.SIGTERM)  # the browser and its helpers, started by us
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
            shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
