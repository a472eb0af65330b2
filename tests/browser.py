"""A headless Chromium driven over the Chrome DevTools protocol, for the
browser tests of the report pages (tests/test_report_browser.py) and the
README's picture of a page.

The protocol is spoken by the site checker's client (docs/check_site.py,
``DevTools``: a pipe, the standard library only), so the project has one
DevTools client; here it gets tabs (``Page``), one Chromium serving every
page of a test session.
"""
from __future__ import annotations

import base64
import importlib.util
import queue
import time
from pathlib import Path

_spec = importlib.util.spec_from_file_location(
    "check_site", Path(__file__).resolve().parent.parent / "docs" / "check_site.py")
check_site = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(check_site)

CHROMIUM_FLAGS = (*check_site.BROWSER_FLAGS, "--hide-scrollbars", "--window-size=1200,900")


def chromium_path() -> str | None:
    return check_site.find_chromium()


class Page:
    """One browser tab: ``open`` a file, ``evaluate`` JavaScript, ``screenshot``.

    ``errors`` collects every console error, uncaught exception and error
    log entry since the page was opened; ``requests`` every URL it asked
    for (a self-contained page asks only for itself)."""

    def __init__(self, browser: "Chromium", session: str):
        self.browser, self.session = browser, session
        self.errors: list[str] = []
        self.requests: list[str] = []
        self.loaded = False

    def send(self, method: str, params: dict | None = None, timeout: float = 30.0) -> dict:
        return self.browser.call(method, params, session=self.session, timeout=timeout)

    def _event(self, method: str, params: dict) -> None:
        if method == "Runtime.exceptionThrown":
            d = params["exceptionDetails"]
            self.errors.append("exception: " + d.get("exception", {}).get("description", d.get("text", "")))
        elif method == "Runtime.consoleAPICalled" and params["type"] in ("error", "assert"):
            self.errors.append("console." + params["type"] + ": "
                               + " ".join(str(a.get("value", a.get("description", ""))) for a in params["args"]))
        elif method == "Log.entryAdded" and params["entry"]["level"] == "error":
            self.errors.append("log: " + params["entry"]["text"])
        elif method == "Network.requestWillBeSent":
            self.requests.append(params["request"]["url"])
        elif method == "Page.loadEventFired":
            self.loaded = True

    def open(self, path, timeout: float = 30.0) -> "Page":
        self.errors.clear()
        self.requests.clear()
        self.loaded = False
        self.send("Page.navigate", {"url": Path(path).resolve().as_uri()})
        end = time.monotonic() + timeout
        while not self.loaded:
            if time.monotonic() > end:
                raise TimeoutError(f"{path} did not finish loading in {timeout} s")
            self.browser.pump(end - time.monotonic())
        return self

    def evaluate(self, expression: str, timeout: float = 30.0):
        """The value of ``expression`` (promises awaited), or the exception it raised as RuntimeError."""
        r = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                           "awaitPromise": True}, timeout=timeout)
        if "exceptionDetails" in r:
            raise RuntimeError(r["exceptionDetails"].get("exception", {}).get("description", str(r)))
        return r["result"].get("value")

    def screenshot(self, path, width: int = 1200, max_height: int = 6000) -> Path:
        """The whole page (up to ``max_height`` px) as a PNG at ``path``."""
        height = int(min(max_height, self.evaluate("document.documentElement.scrollHeight")))
        data = self.send("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True,
                                                    "clip": {"x": 0, "y": 0, "width": width, "height": height,
                                                             "scale": 1}})["data"]
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(base64.b64decode(data))
        return path


    def unreachable(self, selector: str = "[data-info]") -> list[str]:
        """Every element of ``selector`` that a pointer at its centre does
        not reach (something drawn later covers it), as 'first line of its
        data-info: covered by TAG.class'; each is scrolled into view first."""
        return self.evaluate(f"""(() => {{ const out = [];
            for (const el of document.querySelectorAll({selector!r})) {{
                el.scrollIntoView({{block: 'center', inline: 'center'}});
                const b = el.getBoundingClientRect(), x = b.x + b.width / 2, y = b.y + b.height / 2;
                const hit = document.elementFromPoint(x, y);
                if (!hit || hit.closest('[data-info]') !== el)
                    out.push((el.getAttribute('data-info') || el.tagName).split('\\n')[0] + ': covered by '
                             + (hit ? hit.tagName + '.' + (hit.getAttribute('class') || '') : 'nothing'));
            }}
            window.scrollTo(0, 0); return out; }})()""")

    def overflowing(self) -> list[str]:
        """Every card (section) wider than its box, or with an element that
        reaches past its right edge: 'section id: TAG n px past'."""
        return self.evaluate("""(() => { const out = [];
            for (const s of document.querySelectorAll('section')) {
                const r = s.getBoundingClientRect();
                if (s.scrollWidth > s.clientWidth + 1) out.push(s.id + ': scrolls sideways');
                for (const el of s.querySelectorAll('*')) {
                    const b = el.getBoundingClientRect();
                    if (b.width > 0 && b.right > r.right + 0.5) {
                        out.push(s.id + ': ' + el.tagName + ' ' + Math.round(b.right - r.right) + ' px past'); break; }
                }
            } return out; })()""")

    def overlapping(self, selector: str) -> list[str]:
        """Pairs of ``selector`` elements whose boxes overlap, by their text."""
        return self.evaluate(f"""(() => {{ const els = Array.from(document.querySelectorAll({selector!r}));
            const boxes = els.map(e => e.getBoundingClientRect()), out = [];
            for (let i = 0; i < els.length; i++) for (let j = i + 1; j < els.length; j++) {{
                const a = boxes[i], b = boxes[j];
                if (Math.min(a.right, b.right) - Math.max(a.left, b.left) > 0.5 &&
                    Math.min(a.bottom, b.bottom) - Math.max(a.top, b.top) > 0.5)
                    out.push(els[i].textContent + ' / ' + els[j].textContent + ' at ' + Math.round(a.x) + ',' + Math.round(a.y));
            }} return out; }})()""")


class Chromium(check_site.DevTools):
    """A headless Chromium with a fresh profile; ``new_page()`` opens a tab."""

    def __init__(self, binary: str | None = None):
        binary = binary or chromium_path()
        if binary is None:
            raise FileNotFoundError("chromium not found (make test installs Debian's package)")
        super().__init__(binary, flags=CHROMIUM_FLAGS)
        self.pages: dict[str, Page] = {}

    def pump(self, timeout: float) -> None:
        """Hand the next event (if one comes within ``timeout``) to its tab."""
        try:
            msg = self.events.get(timeout=max(0.01, timeout))
        except queue.Empty:
            return
        if msg.get("sessionId") in self.pages:
            self.pages[msg["sessionId"]]._event(msg["method"], msg.get("params", {}))

    def call(self, method: str, params: dict | None = None, session: str | None = None,
             timeout: float = 30.0) -> dict:
        return super().call(method, session=session, timeout=timeout, **(params or {}))

    def new_page(self) -> Page:
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        page = Page(self, session)
        self.pages[session] = page
        for domain in ("Page", "Runtime", "Log", "Network"):
            page.send(f"{domain}.enable")
        page.send("Emulation.setDeviceMetricsOverride", {"width": 1200, "height": 900, "deviceScaleFactor": 1,
                                                         "mobile": False})
        return page

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


if __name__ == "__main__":   # python tests/browser.py PAGE.html OUT.png [MAX_HEIGHT]: the README's picture
    import sys

    page_path, png, *rest = sys.argv[1:]
    with Chromium() as chromium:
        tab = chromium.new_page()
        tab.open(page_path)
        if tab.errors:
            raise SystemExit(f"{page_path}: {tab.errors}")
        tab.screenshot(png, max_height=int(rest[0]) if rest else 6000)
