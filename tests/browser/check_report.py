#!/usr/bin/env python3
"""Renders an HTML page in headless Chromium and checks it.

Talks the Chrome DevTools Protocol over --remote-debugging-pipe (file
descriptors 3 and 4, NUL-separated JSON), so it needs nothing but the Python
standard library, Chromium and Pillow (Debian's python3-pil) for the pixels.

Checks: the page loads; no JavaScript exception, console.error/assert or
browser log error (a blocked or failed load of anything shows up there);
every <svg> is laid out with a non-zero size; the full-page screenshot is
not blank (many colours, no colour covering almost everything) and shows the
report's event colours. --expect-console-errors inverts the console check,
for a negative control that proves errors are caught.

Usage: check_report.py CHROMIUM PAGE.html SHOT.png [--expect-console-errors]
       [--min-svgs N]
"""

import base64
import json
import os
import select
import subprocess
import sys
import tempfile
import time

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--remote-debugging-pipe",
]
WIDTH = 1200
TIMEOUT_S = 60


class Browser:
    def __init__(self, chromium):
        self.profile = tempfile.mkdtemp(prefix="siana-chromium-")
        to_child_r, self.to_child = os.pipe()
        self.from_child, from_child_w = os.pipe()

        def fds():
            # Copies first: a pipe end may already be fd 3 or 4, and dup2
            # onto itself would keep its close-on-exec flag.
            a, b = os.dup(to_child_r), os.dup(from_child_w)
            os.dup2(a, 3, inheritable=True)
            os.dup2(b, 4, inheritable=True)

        self.proc = subprocess.Popen(
            [chromium, *FLAGS, f"--user-data-dir={self.profile}", "about:blank"],
            # The DevTools pipe must be fds 3 and 4 in Chromium: dup2 them
            # there and keep every fd (close_fds would close 3 and 4 again).
            preexec_fn=fds,
            close_fds=False,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(to_child_r)
        os.close(from_child_w)
        self.buf = b""
        self.next_id = 0
        self.events = []

    def _read_message(self, deadline):
        while b"\0" not in self.buf:
            left = deadline - time.time()
            ready, _, _ = select.select([self.from_child], [], [], max(left, 0))
            if not ready:
                raise TimeoutError("no answer from Chromium")
            chunk = os.read(self.from_child, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the DevTools pipe")
            self.buf += chunk
        msg, self.buf = self.buf.split(b"\0", 1)
        return json.loads(msg)

    def call(self, method, params=None, session=None):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self.to_child, json.dumps(msg).encode() + b"\0")
        deadline = time.time() + TIMEOUT_S
        while True:
            m = self._read_message(deadline)
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            if "method" in m:
                self.events.append(m)

    def wait_event(self, name, seconds):
        deadline = time.time() + seconds
        while not any(e["method"] == name for e in self.events):
            self.events.append(self._read_message(deadline))

    def drain(self, seconds):
        """Collects events for a while (late console messages)."""
        deadline = time.time() + seconds
        os.set_blocking(self.from_child, False)
        try:
            while time.time() < deadline:
                try:
                    chunk = os.read(self.from_child, 1 << 20)
                except BlockingIOError:
                    time.sleep(0.05)
                    continue
                if not chunk:
                    break
                self.buf += chunk
                while b"\0" in self.buf:
                    msg, self.buf = self.buf.split(b"\0", 1)
                    self.events.append(json.loads(msg))
        finally:
            os.set_blocking(self.from_child, True)

    def close(self):
        try:
            self.call("Browser.close")
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def console_errors(events):
    errors = []
    for e in events:
        m, p = e.get("method"), e.get("params", {})
        if m == "Runtime.exceptionThrown":
            d = p.get("exceptionDetails", {})
            errors.append("exception: " + d.get("exception", {}).get("description", d.get("text", "")))
        elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            args = " ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", []))
            errors.append(f"console.{p['type']}: {args}")
        elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            en = p["entry"]
            errors.append(f"log ({en.get('source')}): {en.get('text')} {en.get('url', '')}")
    return errors


def check_pixels(path, need_event_colours):
    from PIL import Image  # Debian: python3-pil

    img = Image.open(path).convert("RGB")
    w, h = img.size
    colours = img.getcolors(maxcolors=w * h)
    colours.sort(reverse=True)
    top_share = colours[0][0] / (w * h)
    problems = []
    if len(colours) < 50:
        problems.append(f"only {len(colours)} distinct colours")
    if top_share > 0.97:
        problems.append(f"one colour covers {100 * top_share:.1f} % of the page")
    counts = {}
    if need_event_colours:
        # Right landing red and left landing green of html/plots.rs (lines
        # are drawn at 70 % opacity on white, so allow a blend).
        targets = {"landing red": (214, 39, 40), "left-landing green": (44, 160, 44)}
        for name, (r, g, b) in targets.items():
            n = 0
            for c, (pr, pg, pb) in colours:
                # Blends of the colour with white at 50–100 % alpha.
                for alpha in (1.0, 0.85, 0.7, 0.55):
                    er = 255 + alpha * (r - 255)
                    eg = 255 + alpha * (g - 255)
                    eb = 255 + alpha * (b - 255)
                    if abs(pr - er) + abs(pg - eg) + abs(pb - eb) < 24:
                        n += c
                        break
            counts[name] = n
            if n < 200:
                problems.append(f"{name} event lines not visible ({n} pixels)")
    return (w, h, len(colours), top_share, counts), problems


def main():
    args = sys.argv[1:]
    expect_errors = "--expect-console-errors" in args
    min_svgs = 1
    if "--min-svgs" in args:
        i = args.index("--min-svgs")
        min_svgs = int(args[i + 1])
        del args[i : i + 2]
    args = [a for a in args if not a.startswith("--expect")]
    chromium, page, shot = args
    url = "file://" + os.path.abspath(page)
    b = Browser(chromium)
    failures = []
    try:
        target = b.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        s = b.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Runtime", "Log", "Page"):
            b.call(f"{domain}.enable", session=s)
        b.call("Emulation.setDeviceMetricsOverride",
               {"width": WIDTH, "height": 900, "deviceScaleFactor": 1, "mobile": False}, session=s)
        b.call("Page.navigate", {"url": url}, session=s)
        b.wait_event("Page.loadEventFired", TIMEOUT_S)
        b.drain(1.0)
        js = ("JSON.stringify(Array.from(document.querySelectorAll('svg'))"
              ".map(e => { const r = e.getBoundingClientRect(); return [r.width, r.height]; }))")
        r = b.call("Runtime.evaluate", {"expression": js, "returnByValue": True}, session=s)
        sizes = json.loads(r["result"]["value"])
        empty = [i for i, (w, h) in enumerate(sizes) if w < 50 or h < 50]
        if len(sizes) < min_svgs:
            failures.append(f"{len(sizes)} <svg> elements, expected at least {min_svgs}")
        if empty:
            failures.append(f"<svg> elements {empty} are laid out smaller than 50 px")
        metrics = b.call("Page.getLayoutMetrics", session=s)
        height = int(min(metrics["cssContentSize"]["height"], 20000))
        b.call("Emulation.setDeviceMetricsOverride",
               {"width": WIDTH, "height": height, "deviceScaleFactor": 1, "mobile": False}, session=s)
        b.drain(0.5)
        png = b.call("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True},
                     session=s)["data"]
        with open(shot, "wb") as f:
            f.write(base64.b64decode(png))
        errors = console_errors(b.events)
    finally:
        b.close()

    if expect_errors:
        if len(errors) < 2:
            failures.append(f"negative control: expected the page's 2 errors to be caught, got {errors}")
        else:
            print(f"negative control: the checker caught {len(errors)} console errors, as it should")
    else:
        failures += [f"console: {e}" for e in errors]
        stats, problems = check_pixels(shot, need_event_colours=True)
        failures += problems
        w, h, n, top, counts = stats
        print(f"{page}: {len(sizes)} svg, screenshot {shot} {w}x{h}, {n} colours, "
              f"most common {100 * top:.1f} %, event pixels {counts}, console errors {len(errors)}")
    if failures:
        for f in failures:
            print(f"FAIL: {f}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
