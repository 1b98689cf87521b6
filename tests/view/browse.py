#!/usr/bin/env python3
"""Load pages of plc-view in one headless Chromium and read what they show.

    browse.py OUT_DIR NAME=URL[,SHOT.png[,SCRIPT.js]] ...

One browser for all the pages (its start-up is most of a page's cost on a
small host), driven over Chrome's DevTools protocol on a pipe
(--remote-debugging-pipe: JSON messages ended by NUL on fds 3 and 4; no
WebSocket library needed). For each page, in turn: navigate, wait until
the page's `status` is no longer `loading` (60 s at most), then write
OUT_DIR/NAME.ids with the text of every id of docs/VIEW.md's DOM table
(`id=text`, one a line, whitespace collapsed) and `load_ms=`, the time from
the navigation to that status, and take the screenshot when one is asked
for (SHOT.png may be empty). SCRIPT.js, when given, is then evaluated in
the page: one expression whose value (or promise of one) is an object of
strings, written to NAME.ids as `key=value` lines after the ids: a check
that works the page (its player) as a user would. WebGL runs on
SwiftShader (no GPU).

Exit 0 when every page was read (whatever it shows), 1 when the browser
failed or a page never left `loading`; 2 for bad usage.
"""
import base64
import fcntl
import json
import os
import select
import signal
import subprocess
import sys
import time

IDS = ("notice", "torque", "sto-a", "sto-b", "state", "cause", "tcp-speed",
       "min-distance", "approach", "time", "counter", "status")
READY_TIMEOUT_S = 60
# The page's ids as one JSON object, whitespace collapsed as a reader sees it.
READ_IDS = "JSON.stringify(Object.fromEntries(%s.map((id) => [id, " \
           "(document.getElementById(id)?.textContent ?? '').replace(/\\s+/g, ' ').trim()])))" % json.dumps(IDS)


class Browser:
    def __init__(self, profile):
        to_browser_r, self.to_browser = os.pipe()
        self.from_browser, from_browser_w = os.pipe()
        # Chromium reads commands on fd 3 and writes on fd 4. The pipes' own
        # numbers may be 3 or 4: each is copied above 10 first (close on
        # exec), then onto its place (inherited); nothing else is inherited
        # (Python's pipes are close-on-exec).
        def child_fds():
            high_r = fcntl.fcntl(to_browser_r, fcntl.F_DUPFD_CLOEXEC, 10)
            high_w = fcntl.fcntl(from_browser_w, fcntl.F_DUPFD_CLOEXEC, 10)
            os.dup2(high_r, 3)
            os.dup2(high_w, 4)
        self.process = subprocess.Popen(
            ["chromium", "--headless", "--no-sandbox", f"--user-data-dir={profile}",
             "--remote-debugging-pipe", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
             "--window-size=1280,900", "--hide-scrollbars", "--no-first-run", "about:blank"],
            close_fds=False, preexec_fn=child_fds,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self.next_id = 0
        self.buffer = b""
        self.session = None
        self.events = []

    def send(self, method, params=None, session=True):
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params or {}}
        if session and self.session:
            message["sessionId"] = self.session
        os.write(self.to_browser, json.dumps(message).encode() + b"\0")
        while True:
            reply = self.receive()
            if "method" in reply:
                self.events.append(reply["method"])
            elif reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})

    def receive(self, timeout_s=READY_TIMEOUT_S):
        while b"\0" not in self.buffer:
            if not select.select([self.from_browser], [], [], timeout_s)[0]:
                raise RuntimeError(f"the browser said nothing for {timeout_s} s")
            chunk = os.read(self.from_browser, 1 << 16)
            if not chunk:
                raise RuntimeError("the browser closed its pipe")
            self.buffer += chunk
        message, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(message)

    def attach(self):
        targets = self.send("Target.getTargets", session=False)["targetInfos"]
        page = next(t for t in targets if t["type"] == "page")
        self.session = self.send("Target.attachToTarget", {"targetId": page["targetId"], "flatten": True},
                                 session=False)["sessionId"]

    def wait_event(self, method, timeout_s):
        deadline = time.monotonic() + timeout_s
        while method not in self.events:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return False
            try:
                message = self.receive(remaining)
            except RuntimeError:
                return False
            if "method" in message:
                self.events.append(message["method"])
        return True

    def evaluate(self, expression):
        result = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True})
        return result.get("result", {}).get("value")

    def close(self):
        # Asked to close, not waited for: a browser that does not go within
        # 10 s is killed.
        try:
            os.write(self.to_browser, json.dumps({"id": 0, "method": "Browser.close"}).encode() + b"\0")
        except OSError:
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def load(browser, url):
    """Navigate, wait for the load event (so that what is read is the new
    document, not the one before it), then for the page to leave `loading`;
    (ids, ms) or None."""
    start = time.monotonic()
    browser.events.clear()
    browser.send("Page.navigate", {"url": url})
    if not browser.wait_event("Page.loadEventFired", READY_TIMEOUT_S):
        return None
    while time.monotonic() - start < READY_TIMEOUT_S:
        # A document without the status element (not the page) is done at once.
        status = browser.evaluate("document.getElementById('status')?.textContent ?? '(no status)'")
        if status and status != "loading":
            # The page reached its status in this turn: its DOM is complete.
            ids = json.loads(browser.evaluate(READ_IDS))
            return ids, round(1000 * (time.monotonic() - start))
        time.sleep(0.05)
    return None


def main():
    if len(sys.argv) < 3:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    out = sys.argv[1]
    pages = []
    for arg in sys.argv[2:]:
        name, _, rest = arg.partition("=")
        url, _, rest = rest.partition(",")
        shot, _, script = rest.partition(",")
        if not name or not url:
            print(f"browse.py: bad page {arg!r}: expected NAME=URL[,SHOT.png]", file=sys.stderr)
            return 2
        pages.append((name, url, shot, script))
    # Stopped from outside (timeout(1)): the browser is closed all the same.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))
    browser = Browser(os.path.join(out, "profile"))
    status = 0
    try:
        browser.attach()
        browser.send("Page.enable")
        browser.send("Runtime.enable")
        # The viewport itself 1280 x 900 (--window-size counts the window).
        browser.send("Emulation.setDeviceMetricsOverride",
                     {"width": 1280, "height": 900, "deviceScaleFactor": 1, "mobile": False})
        for name, url, shot, script in pages:
            loaded = load(browser, url)
            if loaded is None:
                print(f"browse.py: {url}: status still 'loading' after {READY_TIMEOUT_S} s", file=sys.stderr)
                status = 1
                continue
            ids, load_ms = loaded
            if shot:
                png = browser.send("Page.captureScreenshot", {"format": "png"})["data"]
                with open(shot, "wb") as f:
                    f.write(base64.b64decode(png))
            extra = {}
            if script:
                with open(script, encoding="utf-8") as f:
                    result = browser.send("Runtime.evaluate", {"expression": f.read(), "returnByValue": True,
                                                               "awaitPromise": True})
                if "exceptionDetails" in result:
                    raise RuntimeError(f"{script}: {result['exceptionDetails'].get('exception', {}).get('description')}")
                extra = result.get("result", {}).get("value") or {}
            with open(os.path.join(out, f"{name}.ids"), "w", encoding="utf-8") as f:
                for ident in IDS:
                    f.write(f"{ident}={ids.get(ident, '')}\n")
                f.write(f"load_ms={load_ms}\n")
                for key, value in extra.items():
                    f.write(f"{key}={value}\n")
    except (RuntimeError, OSError, StopIteration, KeyError, ValueError) as err:
        print(f"browse.py: {err}", file=sys.stderr)
        status = 1
    finally:
        browser.close()
    return status


if __name__ == "__main__":
    sys.exit(main())
