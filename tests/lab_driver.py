"""Drive a page in headless Chromium over the DevTools pipe: navigate, evaluate, type keys.

Beside :mod:`chromium` (which loads one file and collects errors), this keeps a page
open for a test to act on, as JupyterLab needs: :meth:`Page.evaluate` runs JavaScript
(awaiting promises), :meth:`Page.wait_until` polls an expression, :meth:`Page.press`
sends real key events to the focused element, and :meth:`Page.errors` lists the
console errors and uncaught exceptions seen so far.
"""

from __future__ import annotations

import contextlib
import json
import tempfile
import time
from collections.abc import Iterator
from typing import Any

from chromium import _Pipe

#: DevTools key descriptions for :meth:`Page.press`.
KEYS = {"ArrowRight": (39, "ArrowRight"), "ArrowLeft": (37, "ArrowLeft"),
        "Enter": (13, "Enter")}


class Page:
    def __init__(self, pipe: _Pipe, session: str) -> None:
        self._pipe, self._session = pipe, session

    def navigate(self, url: str, timeout: float = 60.0) -> None:
        self._pipe.send("Page.navigate", {"url": url}, session=self._session)
        self._pipe.wait_for("Page.loadEventFired", timeout=timeout)

    def evaluate(self, expression: str, timeout: float = 60.0) -> Any:
        reply = self._pipe.send("Runtime.evaluate",
                                {"expression": expression, "awaitPromise": True,
                                 "returnByValue": True}, session=self._session,
                                timeout=timeout)
        if "exceptionDetails" in reply:
            raise RuntimeError(f"page script failed: {json.dumps(reply['exceptionDetails'])}")
        return reply.get("result", {}).get("value")

    def wait_until(self, expression: str, timeout: float = 120.0, what: str = "") -> Any:
        """Poll ``expression`` until it is truthy; return its value."""
        deadline = time.monotonic() + timeout
        while True:
            value = self.evaluate(expression)
            if value:
                return value
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out waiting for {what or expression}")
            self._pipe.drain(0.5)

    def press(self, key: str) -> None:
        code, name = KEYS[key]
        for kind in ("keyDown", "keyUp"):
            self._pipe.send("Input.dispatchKeyEvent",
                            {"type": kind, "key": name, "code": name,
                             "windowsVirtualKeyCode": code, "nativeVirtualKeyCode": code},
                            session=self._session)

    def screenshot(self) -> bytes:
        import base64

        shot = self._pipe.send("Page.captureScreenshot", {"format": "png"},
                               session=self._session)
        return base64.b64decode(shot["data"])

    def errors(self) -> list[str]:
        """Console errors and uncaught exceptions reported so far."""
        self._pipe.drain(0.2)
        found = []
        for event in self._pipe.events:
            method, params = event.get("method"), event.get("params", {})
            if method == "Runtime.consoleAPICalled" and params.get("type") in ("error",
                                                                              "assert"):
                found.append("console: " + " ".join(
                    str(a.get("value", a.get("description", ""))) for a in params.get("args", [])))
            elif method == "Runtime.exceptionThrown":
                details = params.get("exceptionDetails", {})
                found.append("exception: " + str(details.get("exception", {}).get(
                    "description", details.get("text", ""))))
            elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
                found.append(f"log: {params['entry'].get('text', '')} "
                             f"{params['entry'].get('url', '')}")
        return found


@contextlib.contextmanager
def open_page(executable: str, *, width: int = 1400, height: int = 1000) -> Iterator[Page]:
    """A blank page in a fresh headless Chromium, closed on exit."""
    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        pipe = _Pipe(executable, profile)
        try:
            target = pipe.send("Target.createTarget", {"url": "about:blank"})["targetId"]
            session = pipe.send("Target.attachToTarget",
                                {"targetId": target, "flatten": True})["sessionId"]
            for domain in ("Page", "Runtime", "Log"):
                pipe.send(f"{domain}.enable", session=session)
            pipe.send("Emulation.setDeviceMetricsOverride",
                      {"width": width, "height": height, "deviceScaleFactor": 1,
                       "mobile": False}, session=session)
            yield Page(pipe, session)
        finally:
            pipe.close()
