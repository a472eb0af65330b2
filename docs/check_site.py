"""Check a built HTML site: no broken internal link, and every page opens in
headless Chromium without a console error.

    python docs/check_site.py docs/_build/html [--no-browser] [--chromium PATH]

Links: every ``href`` and ``src`` of every page that is not an external
address must name a file of the site, and its ``#fragment`` an ``id`` (or
``name``) in that file.  Browser: each page is loaded over the DevTools
protocol on a pipe (``--remote-debugging-pipe``, so no port and nothing but
the standard library); an uncaught exception, a ``console.error`` or a
resource that fails to load is an error, and so is anything that runs past
its card at a desktop window's width (``OVERFLOW_JS``: a line of code, a
table, a figure or an inline page wider than the article or a sidebar, or
that makes a box inside one scroll sideways).  Exit status 0 if all is well, 1
with one line per problem otherwise, 2 if the site or the browser is missing.
"""
from __future__ import annotations

import argparse
import json
import os
import queue
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

BROWSER_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
WINDOW = (1280, 900)    # a desktop window: the theme shows the article and both sidebars
# The cards of a page: the article, the sidebars, sphinx-design's cards, the
# inline report and animation players.
CARDS = ".bd-article, .bd-sidebar-primary, .bd-sidebar-secondary, .sd-card, .lm-player"
# One line per element that runs past its card (the outermost only), and per
# box inside a card whose content is wider than the box (so it scrolls or is
# cut).  Hidden elements and the theme's own off-screen helpers do not count.
OVERFLOW_JS = r"""
(() => {
  const problems = [];
  const describe = (el, withText = true) => {
    let s = el.tagName.toLowerCase();
    if (el.id) s += "#" + el.id;
    if (el.classList.length) s += "." + [...el.classList].slice(0, 2).join(".");
    const text = (el.textContent || "").trim().replace(/\s+/g, " ").slice(0, 40);
    return text && withText ? s + ' "' + text + '"' : s;
  };
  const visible = (el) => {
    const st = getComputedStyle(el);
    if (st.display === "none" || st.visibility === "hidden" || st.position === "fixed") return false;
    const r = el.getBoundingClientRect();
    return r.width > 0 && r.height > 0;
  };
  for (const card of document.querySelectorAll(CARDS)) {
    if (!visible(card)) continue;
    const box = card.getBoundingClientRect();
    const reported = new Set();
    for (const el of card.querySelectorAll("*")) {
      if (!visible(el)) continue;
      let ancestor = el.parentElement, skip = false;
      while (ancestor && ancestor !== card) {
        if (reported.has(ancestor)) { skip = true; break; }
        ancestor = ancestor.parentElement;
      }
      if (skip) continue;
      const st = getComputedStyle(el);
      if (st.overflowX !== "visible" && el.scrollWidth > el.clientWidth + 1 && el.tagName !== "TEXTAREA") {
        problems.push(describe(card, false) + ": " + describe(el) + " is " + el.scrollWidth + " px wide inside "
                      + el.clientWidth + " px (scrolls or is cut)");
        reported.add(el);
        continue;
      }
      const r = el.getBoundingClientRect();
      if (r.right > box.right + 1 || r.left < box.left - 1) {
        problems.push(describe(card, false) + ": " + describe(el) + " runs " + Math.round(Math.max(r.right - box.right,
                      box.left - r.left)) + " px past its card");
        reported.add(el);
      }
    }
  }
  return problems;
})()
""".replace("CARDS", json.dumps(CARDS))
EXTERNAL_SCHEMES = {"http", "https", "mailto", "data", "javascript", "ftp", "tel"}


class _Page(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.links: list[tuple[str, str]] = []     # (attribute, value)
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if value is None:
                continue
            if name in ("id",) or (name == "name" and tag == "a"):
                self.ids.add(value)
            if name in ("href", "src") and tag in ("a", "link", "img", "script", "iframe", "source", "embed"):
                self.links.append((f"<{tag} {name}>", value))


def _parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(errors="replace"))
    return page


def site_pages(site: Path) -> list[Path]:
    """The site's pages: its HTML files but the theme's own templates that
    Sphinx copies into _static (macros, not pages)."""
    return [p for p in sorted(site.rglob("*.html")) if "_static" not in p.relative_to(site).parts]


def broken_links(site: Path) -> list[str]:
    """One line per internal link of ``site`` that leads nowhere."""
    site = site.resolve()
    parsed: dict[Path, _Page] = {}

    def page(path: Path) -> _Page:
        if path not in parsed:
            parsed[path] = _parse(path)
        return parsed[path]

    problems = []
    for html in site_pages(site):
        for what, link in page(html).links:
            parts = urlsplit(link)
            if parts.scheme in EXTERNAL_SCHEMES or parts.netloc:
                continue
            target = html if not parts.path else (html.parent / unquote(parts.path)).resolve()
            if parts.path.endswith("/") or target.is_dir():
                target = target / "index.html"
            where = f"{html.relative_to(site)}: {what} {link!r}"
            if site not in target.parents and target != site:
                problems.append(f"{where} leaves the site")
            elif not target.is_file():
                problems.append(f"{where}: no file {os.path.relpath(target, site)}")
            elif parts.fragment and target.suffix == ".html" and unquote(parts.fragment) not in page(target).ids:
                problems.append(f"{where}: {target.relative_to(site)} has no id {parts.fragment!r}")
    return problems


class DevTools:
    """Headless Chromium driven over the DevTools protocol on a pipe: ``call``
    a method (of a ``session``, for a tab), read ``events`` (a queue of every
    event of every session).  The one DevTools client of the project: the
    report pages' browser tests (tests/browser.py) drive their tabs with it."""

    def __init__(self, executable: str, flags=BROWSER_FLAGS):
        self.profile = tempfile.mkdtemp(prefix="locomotor-chromium-")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def fds():  # the protocol's pipe is the browser's fds 3 (in) and 4 (out)
            high_r, high_w = os.dup(to_browser_r) + 100, os.dup(from_browser_w) + 100
            os.dup2(to_browser_r, high_r)      # out of the way of 3 and 4 first
            os.dup2(from_browser_w, high_w)
            os.dup2(high_r, 3)
            os.dup2(high_w, 4)

        self.proc = subprocess.Popen(
            [executable, *flags, "--remote-debugging-pipe", f"--user-data-dir={self.profile}",
             "about:blank"],
            # subprocess closes other descriptors after preexec_fn: 3 and 4 are kept
            pass_fds=(3, 4, to_browser_r, from_browser_w), preexec_fn=fds,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._next_id = 0
        self._replies: dict[int, dict] = {}
        self.events: queue.Queue = queue.Queue()
        self._lock = threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        buffer = b""
        with os.fdopen(self._from_browser, "rb", buffering=0) as stream:
            while chunk := stream.read(65536):
                buffer += chunk
                *messages, buffer = buffer.split(b"\0")
                for raw in messages:
                    message = json.loads(raw)
                    if "id" in message:
                        with self._lock:
                            self._replies[message["id"]] = message
                            self._lock.notify_all()
                    else:
                        self.events.put(message)

    def call(self, method: str, session: str | None = None, timeout: float = 30.0, **params) -> dict:
        self._next_id += 1
        ident = self._next_id
        message = {"id": ident, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        os.write(self._to_browser, json.dumps(message).encode() + b"\0")
        with self._lock:
            if not self._lock.wait_for(lambda: ident in self._replies, timeout):
                raise TimeoutError(f"the browser did not answer {method} in {timeout:g} s")
            reply = self._replies.pop(ident)
        if "error" in reply:
            raise RuntimeError(f"{method}: {reply['error'].get('message')}")
        return reply.get("result", {})

    def close(self):
        try:
            self.call("Browser.close", timeout=5)
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._to_browser)
        shutil.rmtree(self.profile, ignore_errors=True)


class Browser(DevTools):
    """One tab that loads page after page and says what went wrong on each."""

    def __init__(self, executable: str):
        super().__init__(executable)
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Runtime", "Log", "Page"):
            self.call(f"{domain}.enable", session=self.session)
        self.call("Emulation.setDeviceMetricsOverride", session=self.session, width=WINDOW[0], height=WINDOW[1],
                  deviceScaleFactor=1, mobile=False)

    def errors_of(self, url: str, timeout: float = 30.0, settle: float = 0.3) -> list[str]:
        """Load ``url``; the console errors, exceptions and failed loads it caused."""
        while not self.events.empty():
            self.events.get_nowait()
        self.call("Page.navigate", session=self.session, url=url)
        errors, loaded_at, deadline = [], None, time.monotonic() + timeout
        while time.monotonic() < deadline:
            if loaded_at is not None and time.monotonic() > loaded_at + settle:
                return errors + self.overflow()
            try:
                event = self.events.get(timeout=0.05)
            except queue.Empty:
                continue
            method, params = event.get("method"), event.get("params", {})
            if method == "Page.loadEventFired":
                loaded_at = time.monotonic()
            elif method == "Runtime.exceptionThrown":
                details = params.get("exceptionDetails", {})
                errors.append("exception: " + (details.get("exception", {}).get("description")
                                               or details.get("text", "")).splitlines()[0])
            elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                errors.append("console.error: " + " ".join(str(a.get("value", a.get("description", "")))
                                                         for a in params.get("args", [])))
            elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
                entry = params["entry"]
                errors.append(f"{entry.get('source')}: {entry.get('text')} {entry.get('url', '')}".strip())
        return errors + [f"did not finish loading in {timeout:g} s"]


    def overflow(self) -> list[str]:
        """What runs past its card on the page loaded (``OVERFLOW_JS``)."""
        reply = self.call("Runtime.evaluate", session=self.session, expression=OVERFLOW_JS, returnByValue=True)
        if "exceptionDetails" in reply:
            return ["the overflow check failed: " + reply["exceptionDetails"].get("text", "")]
        return [f"overflow: {line}" for line in reply["result"].get("value", [])]


def console_errors(site: Path, executable: str) -> list[str]:
    """One line per console error of any page of ``site`` in headless
    Chromium, and per element that runs past its card."""
    browser = Browser(executable)
    problems = []
    try:
        for html in site_pages(site.resolve()):
            for error in browser.errors_of(html.as_uri()):
                problems.append(f"{html.relative_to(site.resolve())}: {error}")
    finally:
        browser.close()
    return problems


def find_chromium(explicit: str | None = None) -> str | None:
    for candidate in (explicit, os.environ.get("CHROMIUM"), "/usr/bin/chromium", shutil.which("chromium"),
                      shutil.which("chromium-browser"), shutil.which("google-chrome")):
        if candidate and Path(candidate).is_file():
            return candidate
    return None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("site", type=Path)
    parser.add_argument("--no-browser", action="store_true", help="check the links only")
    parser.add_argument("--chromium", default=None, help="the browser (default: /usr/bin/chromium)")
    args = parser.parse_args(argv)
    if not (args.site / "index.html").is_file():
        print(f"check_site: no site at {args.site} (no index.html); build it with `make docs`", file=sys.stderr)
        return 2
    pages = len(site_pages(args.site))
    start = time.perf_counter()
    problems = broken_links(args.site)
    print(f"links: {pages} pages, {len(problems)} broken ({time.perf_counter() - start:.1f} s)")
    if not args.no_browser:
        executable = find_chromium(args.chromium)
        if executable is None:
            print("check_site: no Chromium found (apt-get install chromium, or --chromium PATH)", file=sys.stderr)
            return 2
        start = time.perf_counter()
        errors = console_errors(args.site, executable)
        print(f"browser: {pages} pages in {executable}, {len(errors)} console errors and overflows "
              f"({time.perf_counter() - start:.1f} s)")
        problems += errors
    for line in problems:
        print(line)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
