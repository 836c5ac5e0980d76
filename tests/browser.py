"""Headless Chromium for the tests that render a page or connect a browser: where it is, and
the flags every such test starts it with (each adds its own: a window size, a screenshot…).

The flags keep it off this machine's closed network (no background requests, no component
updates) and render WebGL in software (SwiftShader), as a CI machine without a GPU needs.
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
import json
import os
import shutil
import signal
import subprocess
import time
import urllib.request
from pathlib import Path
from typing import Any

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
#: ``CHROMIUM`` and the flags common to every test's start of it.
HEADLESS = [
    CHROMIUM,
    "--headless",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
]


class Page:
    """A headless Chromium showing ``url``, driven through the DevTools protocol (over a
    websocket, with tornado's client): :meth:`evaluate` runs a JavaScript expression in the
    page and returns its value, :meth:`kill` ends the browser (its whole process group).

    Args:
        url: the page to open.
        profile: an empty folder for the browser's profile.
        before: a script to run in the page before its own (the browser opens a blank page,
            then ``url`` once it is set).
        timeout: seconds to wait for the browser's DevTools port, and for each answer.
    """

    def __init__(
        self, url: str, profile: Path, timeout: float = 60.0, before: str | None = None
    ) -> None:
        self.timeout = timeout
        self.proc = subprocess.Popen(
            [
                *HEADLESS,
                "--disable-gpu",
                "--window-size=1200,800",
                "--remote-debugging-port=0",
                f"--user-data-dir={profile}",
                url if before is None else "about:blank",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        self._loop = asyncio.new_event_loop()
        self._id = 0
        try:
            port_file = profile / "DevToolsActivePort"
            deadline = time.monotonic() + timeout
            while not (port_file.is_file() and port_file.read_text().strip()):
                assert self.proc.poll() is None, "Chromium exited"
                assert time.monotonic() < deadline, "Chromium opened no DevTools port"
                time.sleep(0.05)
            port = int(port_file.read_text().split()[0])
            self._ws = self._loop.run_until_complete(self._connect(port))
            if before is not None:
                self._run(self._call("Page.enable", {}))
                self._run(self._call("Page.addScriptToEvaluateOnNewDocument", {"source": before}))
                self._run(self._call("Page.navigate", {"url": url}))
        except BaseException:
            self.kill()
            raise

    async def _connect(self, port: int) -> Any:
        from tornado.websocket import websocket_connect

        deadline = time.monotonic() + self.timeout
        while True:  # the page's target appears once the browser has opened it
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
                pages = [p for p in json.load(r) if p.get("type") == "page"]
            if pages:
                return await websocket_connect(pages[0]["webSocketDebuggerUrl"])
            assert time.monotonic() < deadline, "Chromium opened no page"
            await asyncio.sleep(0.1)

    async def _call(self, method: str, params: dict[str, Any]) -> Any:
        self._id += 1
        message = {"id": self._id, "method": method, "params": params}
        await self._ws.write_message(json.dumps(message))
        while True:
            text = await asyncio.wait_for(self._ws.read_message(), self.timeout)
            assert text is not None, "the DevTools connection closed"
            answer = json.loads(text)
            if answer.get("id") == self._id:
                return answer

    def _run(self, call: Any) -> Any:
        return self._loop.run_until_complete(call)

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript ``expression`` in the page (JSON-serialisable)."""
        params = {"expression": expression, "returnByValue": True}
        answer = self._loop.run_until_complete(self._call("Runtime.evaluate", params))
        result = answer["result"]
        assert "exceptionDetails" not in result, result
        return result["result"].get("value")

    def until(self, expression: str, timeout: float | None = None) -> Any:
        """Poll ``expression`` until it is truthy; its value (at most ``timeout`` s)."""
        deadline = time.monotonic() + (self.timeout if timeout is None else timeout)
        while True:
            value = self.evaluate(expression)
            if value:
                return value
            assert time.monotonic() < deadline, f"never true: {expression}"
            time.sleep(0.1)

    def kill(self) -> None:
        """SIGKILL the browser's process group; idempotent."""
        if self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait(timeout=10)
        self._loop.close()

    def screenshot(self, path: Path) -> None:
        """Save what the page shows as a PNG."""
        answer = self._loop.run_until_complete(self._call("Page.captureScreenshot", {}))
        path.write_bytes(base64.b64decode(answer["result"]["data"]))
