#!/usr/bin/env python3
"""Opens a report of scripts/report.py in headless Chromium, checks it and takes a screenshot.

    python3 scripts/report_browser.py REPORT.html [--screenshot PNG] [--width PX] [--height PX]
                                      [--check] [--expect-figures NAME,...]

Talks to Chromium over the DevTools protocol on a pipe (--remote-debugging-pipe: fds 3
and 4, NUL-separated JSON), with the standard library only. While the page loads and is
used it records every console message of level error, every uncaught exception and every
network request other than the report itself. --check then asserts that:

  - nothing was logged as an error, nothing thrown, nothing fetched (the file must be
    self-contained);
  - every <figure class="fig"> holds an <svg> drawn at a visible size, and each name of
    --expect-figures (the data-figure attributes) is among them;
  - a sortable table sorts: a click on the header of a numeric column whose rows are not
    in order (one whose order as text differs from its order as numbers, when a table has
    one) orders the rows ascending by it (empty cells last) and marks it
    aria-sort=ascending, a second click descending, and the rows are the same rows
    before and after;
  - the screenshot is not blank: at least 64 distinct colours, and at least 1% of its
    pixels differ from the page's background.

The screenshot (--screenshot; default: none unless --check, then a temporary file) is
the first --height pixels of the page at --width (default 1400 x 1800), or the whole
page with --full-page. It prints one
JSON object with what it found, and exits 0 when every check passed, 1 when one failed,
77 when no Chromium is installed (ctest takes 77 as a skip), 2 on a wrong command line.
Chromium is Debian's `chromium` (scripts/setup.sh installs it); run as root it needs
--no-sandbox, which is passed then.
"""

import argparse
import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

SKIP = 77
LOAD_TIMEOUT_S = 120  # a safety net against a hung browser, not a bound on speed


class Browser:
    def __init__(self, binary, width, height):
        self.profile = tempfile.mkdtemp(prefix="uampc-report-chromium.")
        to_child_r, self._to_child_w = os.pipe()
        self._from_child_r, from_child_w = os.pipe()

        def wire():  # the child reads commands on fd 3 and writes replies on fd 4
            a, b = os.dup(to_child_r), os.dup(from_child_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        args = [binary, "--headless", "--remote-debugging-pipe", f"--user-data-dir={self.profile}",
                "--disable-gpu", "--no-first-run", "--no-default-browser-check", "--disable-extensions",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--disable-default-apps", "--hide-scrollbars", "--mute-audio",
                f"--window-size={width},{height}", "about:blank"]
        if os.geteuid() == 0:
            args.insert(1, "--no-sandbox")
        self.log = open(os.path.join(self.profile, "stderr.txt"), "w")
        self.proc = subprocess.Popen(args, close_fds=False, preexec_fn=wire, stdin=subprocess.DEVNULL,
                                     stdout=self.log, stderr=self.log)
        os.close(to_child_r)
        os.close(from_child_w)
        self.buf = b""
        self.next_id = 0
        self.events = []

    def _recv(self):
        while b"\0" not in self.buf:
            chunk = os.read(self._from_child_r, 1 << 16)
            if not chunk:
                raise RuntimeError("chromium closed the DevTools pipe; its stderr: "
                                   + open(self.log.name).read()[-2000:])
            self.buf += chunk
        msg, self.buf = self.buf.split(b"\0", 1)
        return json.loads(msg)

    def send(self, method, params=None, session=None):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._to_child_w, json.dumps(msg).encode() + b"\0")
        while True:
            m = self._recv()
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            self.events.append(m)

    def wait_event(self, method, deadline):
        seen = len(self.events)
        for e in self.events[:seen]:
            if e.get("method") == method:
                return e
        while time.monotonic() < deadline:
            m = self._recv()
            self.events.append(m)
            if m.get("method") == method:
                return m
        raise RuntimeError(f"no {method} within {LOAD_TIMEOUT_S} s")

    def close(self):
        try:
            self.send("Browser.close")
        except Exception:
            pass
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.log.close()
        shutil.rmtree(self.profile, ignore_errors=True)


PAINTED_JS = """document.fonts.ready.then(function () { return new Promise(function (done) {
  requestAnimationFrame(function () { requestAnimationFrame(function () { done(0); }); }); }); })"""

# Runs in the page: every figure and its size, and a sort of a sortable table by a numeric
# column not already in order, clicked twice.
CHECK_JS = r"""
(function () {
  var out = {figures: [], sort: null};
  document.querySelectorAll('figure.fig').forEach(function (f) {
    var svg = f.querySelector('svg'), r = svg ? svg.getBoundingClientRect() : {width: 0, height: 0};
    out.figures.push({name: f.getAttribute('data-figure'), svg: !!svg, width: r.width, height: r.height,
                      paths: svg ? svg.querySelectorAll('path').length : 0});
  });
  var tables = document.querySelectorAll('table.sortable'), table = null, body = null, pick = -1;
  function column(i) {
    return Array.prototype.map.call(body.rows, function (r) {
      var c = r.cells[i]; if (!c) return null;
      var v = c.getAttribute('data-value'); return v === null ? null : Number(v);
    });
  }
  function ids() { return Array.prototype.map.call(body.rows, function (r) { return r.textContent; }); }
  // A column out of order whose order as text is not its order as numbers (10562 < 17657
  // < 136557), so that a sort of the text fails; else the first one out of order.
  function differs(v) {
    var n = v.slice().sort(function (a, b) { return a - b; }), t = v.slice().sort();
    return JSON.stringify(n) !== JSON.stringify(t);
  }
  for (var pass = 0; pass < 2 && pick < 0; pass++) {
    for (var t = 0; t < tables.length && pick < 0; t++) {
      table = tables[t]; body = table.tBodies[0];
      var ths = table.tHead.rows[0].cells;
      for (var i = 0; i < ths.length && pick < 0; i++) {
        var v = column(i).filter(function (x) { return x !== null; });
        for (var k = 1; k < v.length; k++) if (v[k] < v[k - 1]) {
          if (pass === 1 || differs(v)) pick = i;
          break;
        }
      }
    }
  }
  if (pick < 0) { out.sort = {error: 'no sortable table with a numeric column out of order'}; return out; }
  var before = ids().slice().sort();
  var s = {table: table.id, column: ths[pick].textContent, before: column(pick)};
  ths[pick].click();
  s.ascending = column(pick); s.aria1 = ths[pick].getAttribute('aria-sort');
  ths[pick].click();
  s.descending = column(pick); s.aria2 = ths[pick].getAttribute('aria-sort');
  s.same_rows = JSON.stringify(ids().slice().sort()) === JSON.stringify(before);
  out.sort = s;
  return out;
})()
"""


def ordered(values, ascending):
    """Numbers in order, the empty (None) ones after them all."""
    nums = [v for v in values if v is not None]
    tail = values[len(nums):]
    if any(v is not None for v in tail):
        return False
    return all((a <= b) if ascending else (a >= b) for a, b in zip(nums, nums[1:]))


def screenshot_stats(path):
    from PIL import Image
    img = Image.open(path).convert("RGB")
    w, h = img.size
    colours = img.getcolors(maxcolors=w * h)
    background = max(colours)[1]
    other = sum(n for n, c in colours if c != background)
    return {"size": [w, h], "colours": len(colours), "non_background": other / float(w * h)}


def find_chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def main(argv):
    p = argparse.ArgumentParser(prog="report_browser.py", description=__doc__.split("\n")[0])
    p.add_argument("report", metavar="REPORT.html")
    p.add_argument("--screenshot", metavar="PNG")
    p.add_argument("--width", type=int, default=1400)
    p.add_argument("--height", type=int, default=1800)
    p.add_argument("--full-page", action="store_true", help="the whole page, not its first --height pixels")
    p.add_argument("--check", action="store_true")
    p.add_argument("--expect-figures", default="", metavar="NAME,...")
    a = p.parse_args(argv)
    if not os.path.isfile(a.report):
        p.error(f"{a.report}: no such file")
    binary = os.environ.get("CHROMIUM") or find_chromium()
    if not binary:
        print("SKIP: no chromium on PATH (Debian's package chromium; scripts/setup.sh installs it)")
        return SKIP
    url = "file://" + os.path.abspath(a.report)
    shot = a.screenshot
    tmpdir = None
    if a.check and not shot:
        tmpdir = tempfile.mkdtemp(prefix="uampc-report-shot.")
        shot = os.path.join(tmpdir, "report.png")
    b = Browser(binary, a.width, a.height)
    found = {}
    try:
        target = b.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        s = b.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Runtime", "Log", "Network", "Page"):
            b.send(f"{domain}.enable", session=s)
        b.send("Emulation.setDeviceMetricsOverride",
               {"width": a.width, "height": a.height, "deviceScaleFactor": 1, "mobile": False}, session=s)
        b.send("Page.navigate", {"url": url}, session=s)
        b.wait_event("Page.loadEventFired", time.monotonic() + LOAD_TIMEOUT_S)
        # The picture first, once the fonts are in and two frames have been painted (a page of
        # large SVGs is not yet drawn at its load event), then the checks, which sort a table.
        b.send("Runtime.evaluate", {"expression": PAINTED_JS, "awaitPromise": True}, session=s)
        if shot:
            height = a.height
            if a.full_page:
                height = b.send("Runtime.evaluate", {"expression": "document.documentElement.scrollHeight",
                                                     "returnByValue": True}, session=s)["result"]["value"]
            png = b.send("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": a.full_page,
                                                    "clip": {"x": 0, "y": 0, "width": a.width,
                                                             "height": height, "scale": 1}}, session=s)["data"]
            with open(shot, "wb") as f:
                f.write(base64.b64decode(png))
        result = b.send("Runtime.evaluate", {"expression": CHECK_JS if a.check else "0",
                                             "returnByValue": True}, session=s)
        if "exceptionDetails" in result:
            raise RuntimeError(f"the check script threw: {result['exceptionDetails']}")
        found = result["result"].get("value") or {}
        b.send("Runtime.evaluate", {"expression": "0"}, session=s)  # collects the events queued so far
    finally:
        b.close()

    errors, requests = [], []
    for e in b.events:
        m, params = e.get("method"), e.get("params", {})
        if m == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            errors.append("console." + params["type"] + ": "
                          + " ".join(str(x.get("value", x.get("description", ""))) for x in params.get("args", [])))
        elif m == "Runtime.exceptionThrown":
            d = params.get("exceptionDetails", {})
            errors.append("exception: " + str(d.get("exception", {}).get("description", d.get("text"))))
        elif m == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
            errors.append("log: " + params["entry"].get("text", ""))
        elif m == "Network.requestWillBeSent":
            u = params.get("request", {}).get("url", "")
            if u != url and not u.startswith("data:") and u != "about:blank":
                requests.append(u)
    report = {"report": a.report, "errors": errors, "requests": requests,
              "figures": found.get("figures", []), "sort": found.get("sort")}
    failures = []
    if a.check:
        failures += [f"console error: {x}" for x in errors]
        failures += [f"network request: {x}" for x in requests]
        figs = report["figures"]
        if not figs:
            failures.append("no figure in the page")
        for f in figs:
            if not f["svg"] or f["width"] < 100 or f["height"] < 50 or f["paths"] < 10:
                failures.append(f"figure {f['name']} not drawn: {f}")
        names = [f["name"] for f in figs]
        for want in [x for x in a.expect_figures.split(",") if x]:
            if want not in names:
                failures.append(f"figure {want} missing (found {', '.join(names)})")
        srt = report["sort"]
        if not srt or "error" in srt:
            failures.append(f"no sortable table to sort: {srt}")
        else:
            if not ordered(srt["ascending"], True) or srt["aria1"] != "ascending":
                failures.append(f"a click on '{srt['column']}' did not sort ascending: {srt['ascending']}")
            if not ordered(srt["descending"], False) or srt["aria2"] != "descending":
                failures.append(f"a second click on '{srt['column']}' did not sort descending: "
                                f"{srt['descending']}")
            if not srt["same_rows"]:
                failures.append("sorting changed the rows themselves")
            if sorted(x for x in srt["before"] if x is not None) != \
                    sorted(x for x in srt["ascending"] if x is not None):
                failures.append("sorting changed the column's values")
        if shot:
            st = screenshot_stats(shot)
            report["screenshot"] = dict(st, path=shot)
            if st["colours"] < 64 or st["non_background"] < 0.01:
                failures.append(f"the screenshot looks blank: {st}")
    report["failures"] = failures
    print(json.dumps(report, indent=1, default=str)[:20000])
    if tmpdir:
        shutil.rmtree(tmpdir, ignore_errors=True)
    for f in failures:
        print(f"FAIL: {f}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
