"""The HTML report in a real browser: headless Chromium on the bundled example's report.

Driven over the Chrome DevTools Protocol with a minimal websocket client written here (standard
library only, no new dependency). Checks: no console errors or exceptions and no request for
anything outside the file, the verdict filter and the search hide and show the right rows (the
summary's, the check index's and the trace's with its heading rows), every
internal link resolves, no horizontal overflow at 400 px and plot text of at least 10 px there.
Screenshots at 1400 and 400 px are written to reports/screenshots/ for people to look at.

Without a browser (``chromium``, ``chromium-browser``, ``google-chrome`` or $VDSPEC_CHROMIUM)
the tests skip with that reason, except when the environment variable VDSPEC_REQUIRE_BROWSER (the
project's .ci/run) or CI (GitHub, GitLab) is set: CI installs the browser
(scripts/install_browser.sh), so there a missing browser is a failure.

By hand: ``.venv/bin/python tests/test_report_browser.py REPORT.html [OUT_DIR]`` writes the two
screenshots of any report and prints what the tests measure.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.parse
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "requirements" / "compact_car.yaml"
SHOTS = ROOT / "reports" / "screenshots"
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
STARTUP = 60.0  # s to wait for the browser or a page before giving up (a hang guard, not an assertion)


def find_browser() -> str | None:
    own = os.environ.get("VDSPEC_CHROMIUM")
    if own:
        return own if Path(own).exists() else None
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return None


# --------------------------------------------------------------------------- a minimal websocket


class _WebSocket:
    """RFC 6455 client frames (masked text), enough for the DevTools protocol on localhost."""

    def __init__(self, url: str):
        u = urllib.parse.urlsplit(url)
        self.sock = socket.create_connection((u.hostname or "127.0.0.1", u.port or 80), timeout=STARTUP)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET {u.path} HTTP/1.1\r\nHost: {u.hostname}:{u.port}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n"
                           ).encode())
        self.buf = bytearray()
        while b"\r\n\r\n" not in self.buf:
            self._fill()
        end = self.buf.index(b"\r\n\r\n") + 4
        status = bytes(self.buf[:end]).split(b"\r\n", 1)[0]
        del self.buf[:end]
        if b" 101 " not in status:
            raise ConnectionError(f"websocket handshake refused: {status!r}")

    def _fill(self) -> None:
        chunk = self.sock.recv(1 << 20)
        if not chunk:
            raise ConnectionError("the browser closed the DevTools connection")
        self.buf += chunk

    def _take(self, n: int) -> bytes:
        while len(self.buf) < n:
            self._fill()
        out = bytes(self.buf[:n])
        del self.buf[:n]
        return out

    def _frame(self, op: int, data: bytes) -> None:
        n = len(data)
        head = bytearray([0x80 | op])
        if n < 126:
            head.append(0x80 | n)
        elif n < 1 << 16:
            head.append(0x80 | 126)
            head += struct.pack(">H", n)
        else:
            head.append(0x80 | 127)
            head += struct.pack(">Q", n)
        mask = os.urandom(4)
        body = bytes(b ^ mask[i & 3] for i, b in enumerate(data))
        self.sock.sendall(bytes(head) + mask + body)

    def send(self, text: str) -> None:
        self._frame(0x1, text.encode())

    def recv(self) -> str:
        parts: list[bytes] = []
        while True:
            b0, b1 = self._take(2)
            op, n = b0 & 0x0F, b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._take(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._take(8))[0]
            mask = self._take(4) if b1 & 0x80 else None
            data = self._take(n)
            if mask is not None:
                data = bytes(b ^ mask[i & 3] for i, b in enumerate(data))
            if op == 0x8:
                raise ConnectionError("the browser closed the DevTools connection")
            if op == 0x9:
                self._frame(0xA, data)
                continue
            if op == 0xA:
                continue
            parts.append(data)
            if b0 & 0x80:
                return b"".join(parts).decode()

    def close(self) -> None:
        try:
            self._frame(0x8, b"")
        except OSError:
            pass
        self.sock.close()


# --------------------------------------------------------------------------- the browser


class Browser:
    """Headless Chromium with one page, driven over the DevTools protocol."""

    def __init__(self, exe: str):
        self.profile = tempfile.mkdtemp(prefix="vdspec-chromium-")
        self.log = open(Path(self.profile) / "stderr.log", "w")  # noqa: SIM115 - closed in close()
        self.proc = subprocess.Popen(
            [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run", "--no-default-browser-check",
             "--disable-extensions", "--disable-background-networking", "--disable-sync", "--hide-scrollbars",
             "--mute-audio", "--remote-debugging-port=0", f"--user-data-dir={self.profile}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=self.log)
        port_file = Path(self.profile) / "DevToolsActivePort"
        deadline = time.monotonic() + STARTUP
        while not (port_file.exists() and len(port_file.read_text().split()) >= 2):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise RuntimeError(f"{exe} did not start (see {self.log.name})")
            time.sleep(0.1)
        port, path = port_file.read_text().split()[:2]
        self.ws = _WebSocket(f"ws://127.0.0.1:{port}{path}")
        self.next_id = 0
        self.events: list[dict[str, Any]] = []
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.page(f"{domain}.enable")

    def call(self, method: str, session: str | None = None, **params: Any) -> dict[str, Any]:
        self.next_id += 1
        msg: dict[str, Any] = {"id": self.next_id, "method": method, "params": params}
        if session:
            msg["sessionId"] = session
        self.ws.send(json.dumps(msg))
        while True:
            reply = json.loads(self.ws.recv())
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            if "method" in reply:
                self.events.append(reply)

    def page(self, method: str, **params: Any) -> dict[str, Any]:
        return self.call(method, self.session, **params)

    def wait(self, event: str) -> dict[str, Any]:
        """The first (not yet consumed) event of that name."""
        while True:
            for i, e in enumerate(self.events):
                if e["method"] == event:
                    return self.events.pop(i)
            self.events.append(json.loads(self.ws.recv()))

    def js(self, expression: str) -> Any:
        r = self.page("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"script failed: {r['exceptionDetails']}")
        return r["result"].get("value")

    def open(self, url: str, width: int, height: int = 900) -> None:
        self.page("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1,
                  mobile=width < 700)
        self.events = [e for e in self.events if e["method"] != "Page.loadEventFired"]
        self.page("Page.navigate", url=url)
        self.wait("Page.loadEventFired")

    def screenshot(self, path: Path, max_height: int = 16000) -> Path:
        width = self.js("document.documentElement.clientWidth")
        height = min(int(self.js("document.documentElement.scrollHeight")), max_height)
        shot = self.page("Page.captureScreenshot", format="png", captureBeyondViewport=True,
                         clip={"x": 0, "y": 0, "width": width, "height": height, "scale": 1})
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(base64.b64decode(shot["data"]))
        return path

    def problems(self) -> list[str]:
        """Console errors, uncaught exceptions and requests for anything but the page itself."""
        out = []
        for e in self.events:
            p = e.get("params", {})
            if e["method"] == "Runtime.exceptionThrown":
                out.append(f"exception: {p['exceptionDetails'].get('text')} "
                           f"{p['exceptionDetails'].get('exception', {}).get('description', '')}")
            elif e["method"] == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert", "warning"):
                out.append(f"console.{p['type']}: " + " ".join(str(a.get("value", a.get("description")))
                                                               for a in p.get("args", [])))
            elif e["method"] == "Log.entryAdded" and p["entry"]["level"] in ("error", "warning"):
                out.append(f"log {p['entry']['level']}: {p['entry']['text']}")
            elif e["method"] == "Network.requestWillBeSent":
                url = p["request"]["url"]
                if not url.startswith(("file:", "data:", "about:")):
                    out.append(f"external request: {url}")
        return out

    def close(self) -> None:
        try:
            if getattr(self, "ws", None) is not None:
                self.ws.close()
        finally:
            if self.proc.poll() is None:
                self.proc.terminate()
                try:
                    self.proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait()
            self.log.close()
            shutil.rmtree(self.profile, ignore_errors=True)


# --------------------------------------------------------------------------- what is measured

#: elements that stick out to the right of the page, outside any box that scrolls them
OVERFLOW_JS = """(() => {
  const w = document.documentElement.clientWidth, out = [];
  const scrolls = el => { for (let p = el.parentElement; p; p = p.parentElement) {  // inside a box that fits
      if (p instanceof SVGElement) continue;
      const o = getComputedStyle(p).overflowX;
      if (o === 'auto' || o === 'scroll' || o === 'hidden') return p.getBoundingClientRect().right <= w + 0.5; }
    return false; };
  for (const el of document.body.querySelectorAll('*')) {
    const r = el.getBoundingClientRect();
    if (r.width && r.right > w + 0.5 && !scrolls(el))
      out.push(el.tagName.toLowerCase() + (el.id ? '#' + el.id : '')
        + (el.className && el.className.baseVal === undefined ? '.' + String(el.className).split(' ').join('.') : '')
        + ' right=' + Math.round(r.right));
  }
  const texts = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  for (let n; (n = texts.nextNode());) {  // long words: text is not an element
    const range = document.createRange(); range.selectNodeContents(n);
    const r = range.getBoundingClientRect();
    if (r.width && r.right > w + 0.5 && !scrolls(n))
      out.push('text in ' + n.parentElement.tagName.toLowerCase() + ': ' + n.textContent.slice(0, 60));
  }
  return {client: w, scroll: document.documentElement.scrollWidth, sticking_out: out.slice(0, 20)};
})()"""

#: the smallest rendered font size (px) of any text in the plots
PLOT_TEXT_JS = """(() => {
  let min = Infinity, where = '';
  for (const svg of document.querySelectorAll('svg.plot')) {
    const box = svg.getBoundingClientRect(), vb = svg.viewBox.baseVal;
    if (!box.width || !vb || !vb.width) continue;
    const k = box.width / vb.width;
    for (const t of svg.querySelectorAll('text')) {
      const px = parseFloat(getComputedStyle(t).fontSize) * k;
      if (px < min) { min = px; where = svg.id + ': ' + t.textContent; }
    }
  }
  return {min: min, where: where};
})()"""

#: every href="#..." that names no element
LINKS_JS = """(() => {
  const bad = [], seen = new Set(); let n = 0;
  for (const a of document.querySelectorAll('a[href^="#"]')) {
    const id = decodeURIComponent(a.getAttribute('href').slice(1)); n++;
    if (id && !document.getElementById(id) && !seen.has(id)) { seen.add(id); bad.push(id); }
  }
  return {links: n, broken: bad};
})()"""

#: the rows the filter and the search act on, with what they are and whether they are shown
#: (a trace row's key is its test's node, or, for a gap row, the requirement or event id it names)
ROWS_JS = """Array.from(document.querySelectorAll('[data-v]')).map(el => ({
  kind: el.getAttribute('data-kind'), v: el.getAttribute('data-v').split(' '),
  key: el.getAttribute('data-key') || el.querySelector('code.node').textContent,
  shown: el.getClientRects().length > 0}))"""

#: the trace's heading rows (real events, requirements) with their ids and whether they are shown
HEADS_JS = """Array.from(document.querySelectorAll('table.trace tr.tev, table.trace tr.trq')).map(el => ({
  kind: el.classList.contains('tev') ? 'event' : 'req', id: (el.querySelector('.rid') || {}).textContent || null,
  shown: el.getClientRects().length > 0}))"""


def measure(b: Browser, html: Path, out_dir: Path) -> dict[str, Any]:
    """Screenshots at 1400 and 400 px and the layout numbers at 400 px."""
    url = html.resolve().as_uri()
    res: dict[str, Any] = {}
    b.open(url, 1400)
    res["shot_1400"] = b.screenshot(out_dir / f"{html.stem}-1400.png")
    res["height_1400"] = b.js("document.documentElement.scrollHeight")
    res["first_plot_1400"] = b.js("(() => { const s = document.querySelector('svg.plot');"
                                  " return s ? Math.round(s.getBoundingClientRect().top + scrollY) : null; })()")
    b.open(url, 400)
    res["shot_400"] = b.screenshot(out_dir / f"{html.stem}-400.png")
    res["overflow_400"] = b.js(OVERFLOW_JS)
    res["plot_text_400"] = b.js(PLOT_TEXT_JS)
    res["links"] = b.js(LINKS_JS)
    res["problems"] = b.problems()
    return res


# --------------------------------------------------------------------------- the tests


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    exe = find_browser()
    if exe is None:
        reason = ("no Chromium found (chromium, chromium-browser, google-chrome or $VDSPEC_CHROMIUM); "
                  "install it with scripts/install_browser.sh")
        if os.environ.get("VDSPEC_REQUIRE_BROWSER") or os.environ.get("CI"):
            pytest.fail(f"VDSPEC_REQUIRE_BROWSER or CI is set but {reason}", pytrace=False)
        pytest.skip(reason)
    b = Browser(exe)
    try:
        yield b
    finally:
        b.close()


@pytest.fixture(scope="module")
def example(tmp_path_factory) -> tuple[dict, Path]:
    """The bundled example's results and report (requirements/compact_car.yaml)."""
    from vdspec.report import write_html
    from vdspec.results import validate
    from vdspec.spec import load_spec

    doc = validate(load_spec(SPEC))
    path = tmp_path_factory.mktemp("report") / "compact_car.html"
    write_html(doc, path)
    return doc, path


@pytest.fixture(scope="module")
def measured(browser: Browser, example: tuple[dict, Path]) -> dict[str, Any]:
    return measure(browser, example[1], SHOTS)


def test_no_console_errors_and_nothing_loaded_from_elsewhere(measured):
    assert measured["problems"] == []


def test_screenshots_are_written_for_people_to_look_at(measured):
    for key in ("shot_1400", "shot_400"):
        png = Path(measured[key])
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert png.parent == SHOTS


def test_every_internal_link_resolves(measured):
    assert measured["links"]["links"] > 100
    assert measured["links"]["broken"] == []


def test_no_horizontal_overflow_at_400_px(measured):
    o = measured["overflow_400"]
    assert o["sticking_out"] == [] and o["scroll"] <= o["client"], o


def test_plot_text_is_at_least_10_px_at_400_px(measured):
    t = measured["plot_text_400"]
    assert t["min"] >= 10 - 1e-6, t


def _expected(doc: dict) -> dict[str, dict[str, set[str]]]:
    """Per kind of row (req, check) and key: the filter tokens the results say it must carry."""
    checks = {c["node"]: c for m in doc["maneuvers"] for c in m["checks"]}
    out: dict[str, dict[str, set[str]]] = {"req": {}, "check": {}, "trace": {}}
    for node, c in checks.items():
        tok = {c["verdict"].lower().replace("/", "")}
        codes = {w.get("code") for w in c.get("warnings") or ()}
        if codes:
            tok.add("warn")
        if "partial-coverage" in codes:
            tok.add("partial")
        out["check"][node] = tok
    for r in doc["requirements"]:
        status = r["status"].lower().replace(" ", "-").replace("/", "")
        vs = {checks[n]["verdict"] for n in r.get("checks") or () if n in checks}
        tok = {status}
        if "PASS" in vs and vs - {"PASS", "N/A"}:
            tok.add("partial")
        if r.get("warnings") or any(checks[n].get("warnings") for n in r.get("checks") or () if n in checks):
            tok.add("warn")
        out["req"][r["id"]] = tok
    # the trace: a test row is its check's, a requirement without tests (a gap row) the requirement's
    out["trace"] = dict(out["check"])
    out["trace"].update({r["id"]: out["req"][r["id"]] for r in doc["requirements"]
                         if not [n for n in r.get("checks") or () if n in checks]})
    return out


def _rows(b: Browser) -> list[dict[str, Any]]:
    return b.js(ROWS_JS)


def _assert_trace_headings(b: Browser, doc: dict, shown: set[tuple[str, str]]) -> None:
    """The trace's heading rows show exactly while a test (or gap) row under them shows."""
    keys = {key for kind, key in shown if kind == "trace"}
    reqs = {r["id"] for r in doc["requirements"] if r["id"] in keys or keys & set(r.get("checks") or ())}
    events = {e["id"] for e in doc["real_events"]
              if any(e["id"] in r.get("derived_from", ()) for r in doc["requirements"] if r["id"] in reqs)}
    heads = b.js(HEADS_JS)
    assert {h["id"] for h in heads if h["kind"] == "req" and h["shown"]} == reqs
    assert {h["id"] for h in heads if h["kind"] == "event" and h["shown"]} == events


def test_the_verdict_filter_hides_and_shows_the_right_rows(browser, example, measured):
    doc, path = example
    want = _expected(doc)
    browser.open(path.resolve().as_uri(), 1400)
    rows = _rows(browser)
    assert {r["key"] for r in rows if r["kind"] == "req"} == set(want["req"])
    assert all(r["shown"] for r in rows), "everything is shown before filtering"
    for r in rows:  # the page says what the results say
        assert set(r["v"]) == want[r["kind"]][r["key"]], r
    assert browser.js("document.getElementById('filters').hidden") is False
    for token in ("fail", "pass", "waived", "partial", "warn", "error"):
        browser.js(f"document.querySelector('#filters [data-filter=\"{token}\"]').click()")
        rows = _rows(browser)
        shown = {(r["kind"], r["key"]) for r in rows if r["shown"]}
        expected = {(kind, key) for kind, keys in want.items() for key, tok in keys.items() if token in tok}
        assert shown == expected, token
        _assert_trace_headings(browser, doc, shown)
        status = browser.js("document.getElementById('filter-status').textContent")
        n_req = sum(1 for kind, _ in expected if kind == "req")
        assert f"{n_req} of {len(want['req'])} requirements" in status
        browser.js(f"document.querySelector('#filters [data-filter=\"{token}\"]').click()")  # off again
        assert all(r["shown"] for r in _rows(browser)), token
    # two verdicts at once: either
    for token in ("fail", "waived"):
        browser.js(f"document.querySelector('#filters [data-filter=\"{token}\"]').click()")
    shown = {r["key"] for r in _rows(browser) if r["shown"] and r["kind"] == "req"}
    assert shown == {k for k, tok in want["req"].items() if tok & {"fail", "waived"}}
    browser.js("document.getElementById('filter-reset').click()")
    assert all(r["shown"] for r in _rows(browser))


def test_the_search_matches_ids_and_titles(browser, example, measured):
    doc, path = example
    browser.open(path.resolve().as_uri(), 1400)
    req = doc["requirements"][2]
    checks = {c["node"]: c for m in doc["maneuvers"] for c in m["checks"]}

    def search(text: str) -> set[tuple[str, str]]:
        browser.js(f"(() => {{ const q = document.getElementById('filter-q'); q.value = {json.dumps(text)};"
                   " q.dispatchEvent(new Event('input')); })()")
        return {(r["kind"], r["key"]) for r in _rows(browser) if r["shown"]}

    # a requirement id: its row and its checks
    hits = search(req["id"].lower())
    assert ("req", req["id"]) in hits
    assert {k for kind, k in hits if kind == "req"} == {r["id"] for r in doc["requirements"]
                                                         if req["id"].lower() in (r["id"] + " " + r["title"]).lower()
                                                         or any(req["id"].lower() in n.lower()
                                                                for n in r.get("checks") or ())}
    # ... and in the trace the tests of that requirement and those of others that verify it too
    assert {k for kind, k in hits if kind == "trace"} == {n for n, c in checks.items()
                                                          if n in req["checks"] or req["id"] in c["verifies"]}
    _assert_trace_headings(browser, doc, hits)
    # a word of a title
    word = req["title"].split()[0]
    hits = search(word)
    assert ("req", req["id"]) in hits
    assert set(req["checks"]) <= {k for kind, k in hits if kind == "trace"}  # the requirement's title
    # a real event's id: the trace rows of the requirements derived from it
    event = doc["real_events"][1]["id"]
    derived = [r for r in doc["requirements"] if event in r["derived_from"]]
    hits = search(event)
    assert {k for kind, k in hits if kind == "trace"} == {n for r in derived for n in r["checks"]} | {
        r["id"] for r in derived if not r["checks"]}
    _assert_trace_headings(browser, doc, hits)
    # a maneuver id: the checks of that maneuver and the requirements they verify
    mid = doc["maneuvers"][0]["id"]
    hits = search(mid)
    assert {k for kind, k in hits if kind == "check"} == {n for n in checks if mid.lower() in n.lower()}
    assert {k for kind, k in hits if kind == "trace"} == {n for n in checks if mid.lower() in n.lower()}
    assert search("no such thing, surely") == set()
    assert "0 of" in browser.js("document.getElementById('filter-status').textContent")
    assert len(search("")) == len(_rows(browser))


def test_the_page_is_readable_without_scripts(browser, example):
    _, path = example
    browser.page("Emulation.setScriptExecutionDisabled", value=True)
    try:
        browser.open(path.resolve().as_uri(), 1400)
        assert browser.js("document.getElementById('filters').hidden") is True  # the controls need the script
        # nothing is hidden without the script (evaluated by the protocol, not by the page)
        assert all(r["shown"] for r in _rows(browser))
        assert all(h["shown"] for h in browser.js(HEADS_JS))
    finally:
        browser.page("Emulation.setScriptExecutionDisabled", value=False)


def main(argv: list[str]) -> int:
    """Screenshots and measurements of one report, by hand."""
    if not argv:
        print(__doc__)
        return 2
    exe = find_browser()
    if exe is None:
        print("no Chromium found", file=sys.stderr)
        return 1
    b = Browser(exe)
    try:
        res = measure(b, Path(argv[0]), Path(argv[1]) if len(argv) > 1 else SHOTS)
    finally:
        b.close()
    print(json.dumps(res, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
