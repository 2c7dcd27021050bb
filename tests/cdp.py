"""A minimal headless-Chromium driver over the Chrome DevTools Protocol (CDP), for the report's browser test.

Why CDP over a websocket (``websocket-client``, in the ``[test]`` extra) rather than selenium + chromedriver: one
small pure-Python dependency, no second binary whose version must match the browser's, and no driver manager that
tries to reach the network; the protocol gives everything the test needs (navigate, evaluate JavaScript with
promises, record requests and console errors, full-page screenshots).

Chromium is started with the flags it needs on a machine without network (``FLAGS``) and a fresh profile
directory; its DevTools port is chosen by the browser (``--remote-debugging-port=0``) and read back from the
profile's ``DevToolsActivePort`` file, so parallel test workers never collide.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import time
import urllib.request
from pathlib import Path
from typing import Any

FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-dev-shm-usage",
    "--hide-scrollbars",
)


def find_chromium() -> str | None:
    """The Chromium executable: ``$AUVTRACK_CHROMIUM``, else ``chromium`` (Debian's package) on the PATH; or None."""
    explicit = os.environ.get("AUVTRACK_CHROMIUM")
    if explicit:
        return shutil.which(explicit)
    return shutil.which("chromium") or shutil.which("chromium-browser")


class Chromium:
    """One headless Chromium process and a CDP session on its first page.

    Parameters
    ----------
    executable : str
        Path of the browser.
    profile : Path
        A fresh, empty directory for ``--user-data-dir``.
    timeout : float
        Seconds to wait for the browser to start and for each command [s].
    """

    def __init__(self, executable: str, profile: Path, timeout: float = 60.0) -> None:
        import websocket  # websocket-client

        self.timeout = timeout
        profile.mkdir(parents=True, exist_ok=True)
        self.log = (profile / "chromium.log").open("wb")
        self.proc = subprocess.Popen(
            [executable, *FLAGS, f"--user-data-dir={profile}", "--remote-debugging-port=0", "about:blank"],
            stdin=subprocess.DEVNULL,
            stdout=self.log,
            stderr=subprocess.STDOUT,
        )
        port_file = profile / "DevToolsActivePort"
        deadline = time.monotonic() + timeout
        while not (port_file.is_file() and port_file.read_text().count("\n") >= 1):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise RuntimeError(f"chromium did not start (exit {self.proc.returncode}); see {profile}/chromium.log")
            time.sleep(0.1)
        port = int(port_file.read_text().splitlines()[0])
        pages = []
        while not pages:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=timeout) as r:
                pages = [t for t in json.load(r) if t.get("type") == "page"]
            if not pages:
                time.sleep(0.1)
        self.ws = websocket.create_connection(pages[0]["webSocketDebuggerUrl"], timeout=timeout, suppress_origin=True)
        self._id = 0
        self.events: list[dict[str, Any]] = []

    def send(self, method: str, **params: Any) -> dict[str, Any]:
        """Call a CDP ``method`` and return its result; events that arrive meanwhile are kept in ``events``.

        Parameters
        ----------
        method : str
            CDP method, e.g. ``"Page.navigate"``.
        **params
            Its parameters.

        Returns
        -------
        dict
            The ``result`` object (``RuntimeError`` if the browser answers with an error).
        """
        self._id += 1
        self.ws.send(json.dumps({"id": self._id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == self._id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def wait_event(self, method: str) -> dict[str, Any]:
        """Wait until the event ``method`` arrives (or has arrived) and return its parameters."""
        for e in self.events:
            if e.get("method") == method:
                return e.get("params", {})
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            msg = json.loads(self.ws.recv())
            if "method" in msg:
                self.events.append(msg)
                if msg["method"] == method:
                    return msg.get("params", {})
        raise TimeoutError(method)

    def open(self, url: str, width: int, height: int) -> None:
        """Show ``url`` in a ``width`` x ``height`` CSS-pixel viewport and wait for its load event."""
        self.events.clear()
        self.send("Page.enable")
        self.send("Network.enable")
        self.send("Log.enable")
        self.send("Runtime.enable")
        self.resize(width, height)
        self.send("Page.navigate", url=url)
        self.wait_event("Page.loadEventFired")

    def resize(self, width: int, height: int) -> None:
        """Set the viewport to ``width`` x ``height`` CSS pixels (device scale 1, desktop)."""
        self.send("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1, mobile=False)

    def evaluate(self, expression: str) -> Any:
        """The JSON value of a JavaScript ``expression`` in the page (a promise is awaited)."""
        result = self.send("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"JavaScript error: {result['exceptionDetails']}")
        return result["result"].get("value")

    def screenshot(self, path: Path, max_height: int = 6000) -> Path:
        """A PNG of the whole page (up to ``max_height`` CSS pixels tall) written to ``path``."""
        size = self.send("Page.getLayoutMetrics")["cssContentSize"]
        clip = {"x": 0, "y": 0, "width": size["width"], "height": min(size["height"], max_height), "scale": 1}
        data = self.send("Page.captureScreenshot", format="png", clip=clip, captureBeyondViewport=True)["data"]
        path.write_bytes(base64.b64decode(data))
        return path

    def close(self) -> None:
        """Close the session and end the browser process (only the one this object started)."""
        try:
            if getattr(self, "ws", None) is not None:
                try:
                    self.send("Browser.close")
                except Exception:  # the browser may close the socket before answering
                    pass
                self.ws.close()
        finally:
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
            self.log.close()


def print_to_pdf(browser: Chromium, path: Path, paper: tuple[float, float] = (8.27, 11.69), margin: float = 0.5):
    """The page as the browser prints it (its ``@media print`` rules, A4 by default) written to ``path`` as PDF.

    Parameters
    ----------
    browser : Chromium
        The session showing the page.
    path : Path
        Where to write the PDF.
    paper : (float, float)
        Paper width and height [inch].
    margin : float
        Every margin [inch].

    Returns
    -------
    Path
        ``path``.
    """
    data = browser.send("Page.printToPDF", paperWidth=paper[0], paperHeight=paper[1], marginTop=margin,
                        marginBottom=margin, marginLeft=margin, marginRight=margin, printBackground=False,
                        preferCSSPageSize=False)["data"]  # fmt: skip
    path.write_bytes(base64.b64decode(data))
    return path
