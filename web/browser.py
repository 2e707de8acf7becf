#!/usr/bin/env python3
"""Drives headless Chromium over the DevTools protocol (on a pipe, so nothing but the
standard library is needed) for web/test.sh.

  browser.py autotest URL OUT_DIR   load the page, wait for the app's autotest report in
                                     #autotest, save it and a screenshot, check the effects
  browser.py nogl URL OUT_DIR       load the page with WebGL and WebGPU off and check that
                                     it says so in words
  browser.py loading URL OUT_DIR    load the page over a throttled connection (2 MB/s) and
                                     check that the download's progress is shown
  browser.py recording URL OUT_DIR  load the page with ?recording=FILE and check that it
                                     plays that recording to the end

Exit status 0 when every check holds; each failed check is printed."""

import base64
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
import zlib

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    # WebGL2 on the CPU: ANGLE over SwiftShader (headless Chromium has no WebGPU adapter).
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    # A headless page must not be throttled like a background tab.
    "--disable-background-timer-throttling", "--disable-renderer-backgrounding",
    "--disable-backgrounding-occluded-windows",
    "--window-size=1280,800", "--remote-debugging-pipe",
]
NO_GRAPHICS_FLAGS = ["--disable-webgl", "--disable-3d-apis", "--disable-features=WebGPU"]
WIDTH, HEIGHT = 1280, 800


class Browser:
    """One Chromium process and one page, spoken to as JSON messages ended by NUL."""

    def __init__(self, extra_flags):
        to_chrome_r, self.to_chrome = os.pipe()
        self.from_chrome, from_chrome_w = os.pipe()

        def fds():  # Chromium reads commands on fd 3 and writes replies on fd 4
            reads, writes = os.dup(to_chrome_r), os.dup(from_chrome_w)
            os.dup2(reads, 3)
            os.dup2(writes, 4)
            for fd in (3, 4):
                os.set_inheritable(fd, True)

        self.profile = tempfile.mkdtemp(prefix="endonav-chromium-")
        chromium = os.environ.get("CHROMIUM", "chromium")
        self.proc = subprocess.Popen(
            [chromium, *CHROMIUM_FLAGS, *extra_flags, f"--user-data-dir={self.profile}",
             "about:blank"],
            preexec_fn=fds, close_fds=False,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self.next_id = 0
        self.replies = {}
        self.console = []
        self.lock = threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = self.call("Target.attachToTarget",
                                 {"targetId": target, "flatten": True})["sessionId"]
        for method in ("Runtime.enable", "Page.enable"):
            self.call(method, session=True)
        self.call("Emulation.setDeviceMetricsOverride",
                  {"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1,
                   "mobile": False}, session=True)

    def _read(self):
        buf = b""
        while True:
            chunk = os.read(self.from_chrome, 1 << 20)
            if not chunk:
                return
            buf += chunk
            while b"\0" in buf:
                raw, buf = buf.split(b"\0", 1)
                msg = json.loads(raw)
                if "id" in msg:
                    with self.lock:
                        self.replies[msg["id"]] = msg
                        self.lock.notify_all()
                elif msg.get("method") == "Runtime.consoleAPICalled":
                    args = msg["params"].get("args", [])
                    text = " ".join(str(a.get("value", a.get("description", ""))) for a in args)
                    self.console.append(text)
                elif msg.get("method") == "Runtime.exceptionThrown":
                    details = msg["params"]["exceptionDetails"]
                    text = details.get("exception", {}).get("description") or details.get("text")
                    self.console.append(f"exception: {text}")

    def call(self, method, params=None, session=False, timeout=60):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = self.session
        os.write(self.to_chrome, json.dumps(msg).encode() + b"\0")
        deadline = time.time() + timeout
        with self.lock:
            while self.next_id not in self.replies:
                left = deadline - time.time()
                if left <= 0 or self.proc.poll() is not None:
                    raise RuntimeError(f"Chromium did not answer {method}")
                self.lock.wait(left)
            reply = self.replies.pop(self.next_id)
        if "error" in reply:
            raise RuntimeError(f"{method}: {reply['error']}")
        return reply.get("result", {})

    def page_state(self):
        expr = """JSON.stringify({
            done: document.getElementById('autotest')?.dataset.done || '',
            shot: document.getElementById('autotest')?.dataset.shot || '',
            report: document.getElementById('autotest')?.textContent || '',
            status: document.getElementById('status')?.textContent || '',
            state: document.getElementById('status')?.dataset.state || '',
            mesh: document.getElementById('mesh')?.textContent || '',
            app_status: document.getElementById('app-status')?.textContent || ''})"""
        result = self.call("Runtime.evaluate", {"expression": expr, "returnByValue": True},
                           session=True)
        return json.loads(result["result"]["value"])

    def screenshot(self, path):
        data = self.call("Page.captureScreenshot", {"format": "png"}, session=True)["data"]
        with open(path, "wb") as f:
            f.write(base64.b64decode(data))

    def close(self):
        try:
            self.call("Browser.close", timeout=10)
        except RuntimeError:
            pass
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        subprocess.run(["rm", "-rf", self.profile], check=False)


def png_pixels(path):
    """(width, height, rows of RGB tuples) of an 8-bit RGB or RGBA PNG (Chromium's)."""
    with open(path, "rb") as f:
        data = f.read()
    pos, idat, width = 8, b"", 0
    while pos < len(data):
        length = int.from_bytes(data[pos:pos + 4], "big")
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height = int.from_bytes(body[0:4], "big"), int.from_bytes(body[4:8], "big")
            depth, colour, interlace = body[8], body[9], body[12]
            if depth != 8 or colour not in (2, 6) or interlace:
                raise ValueError("unexpected PNG format")
            channels = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, prev = [], bytearray(stride)
    for y in range(height):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b, c = prev[i], prev[i - channels] if i >= channels else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[x * channels:x * channels + 3]) for x in range(width)])
        prev = line
    return width, height, rows


def not_blank(path):
    """(ok, description): a screenshot with many colours and no single colour filling it."""
    _, _, rows = png_pixels(path)
    counts = {}
    for row in rows[::2]:
        for px in row[::2]:
            counts[px] = counts.get(px, 0) + 1
    total = sum(counts.values())
    modal = max(counts.values()) / total
    ok = len(counts) >= 200 and modal <= 0.9
    return ok, f"{len(counts)} colours, the commonest covers {100 * modal:.0f} %"


def entry(log, instruction):
    for e in log:
        if e["instruction"] == instruction:
            return e
    raise KeyError(instruction)


def check_report(report):
    """Checks each effect the browser autotest (web/autotest.txt) asks the app for; returns
    (failures, figures)."""
    log = report["log"]
    fails, figures = [], {}
    before, held = entry(log, "frames 5"), entry(log, "hold W 30")
    dy = held["tip_mm"][1] - before["tip_mm"][1]
    figures["tendon key W: tip y change (mm)"] = round(dy, 1)
    if not (dy < -5 and held["tendons_mm"][1] > 5):
        fails.append(f"W did not bend the tip toward -y (dy {dy:.1f} mm, tendons {held['tendons_mm']})")
    bench = entry(log, "bench 300")
    rate = bench.get("bench_steps_per_s", 0)
    figures["control steps per second (300 back to back, free scene)"] = round(rate, 1)
    if rate < 30:
        fails.append(f"the free scene steps at {rate:.1f} steps/s, under real time (30)")
    rt = entry(log, "frames 90")
    prev = log[log.index(rt) - 1]
    realized = (rt["sim_steps"] - prev["sim_steps"]) / max(rt["wall_s"], 1e-9)
    figures["control steps per second in the real-time loop"] = round(realized, 1)
    figures["frame rate, real-time teleoperation (FPS)"] = fps(rt)
    # Rates are reported, not judged: they measure the machine (a loaded 2-core host gave
    # 15 steps/s where a quiet one gave 30), and benchmarks, not tests, check speed.
    clicked = entry(log, "click-point 10.71,-33.84,-133.21")
    target = clicked["target_mm"]
    miss = sum((a - b) ** 2 for a, b in zip(target, [10.71, -33.84, -133.21])) ** 0.5
    figures["clicked wall point to target (mm)"] = round(miss, 2)
    if clicked["scene"] != "stomach" or miss > 3:
        fails.append(f"the wall click set the target {target}, {miss:.1f} mm from the point")
    reached = entry(log, "wait-policy 200")
    figures["policy: final distance to the clicked target (mm)"] = reached["distance_mm"]
    figures["policy: control steps"] = reached["sim_steps"] - clicked["sim_steps"]
    # The click must drive the policy toward the target; its accuracy is eval's to measure
    # (the shipped π3 predates the wedge element and awaits retraining).
    if reached["policy_running"] or reached["distance_mm"] >= clicked["distance_mm"]:
        fails.append(
            f"the policy ended {reached['distance_mm']} mm from the target, "
            f"from {clicked['distance_mm']} mm at the click"
        )
    for mode in ("tets", "cut", "surface"):
        if entry(log, f"view {mode}")["view"] != mode:
            fails.append(f"'view {mode}' did not switch the view")
    train = entry(log, "train 200")
    t = train.get("training") or {}
    figures["training: environment steps in 200 frames"] = t.get("global_step", 0)
    figures["training: environment steps per second"] = training_rate(train, None)
    figures["frame rate while training (FPS)"] = fps(train)
    hidden = entry(log, "frames 60")
    figures["training, environment hidden: environment steps per second"] = training_rate(
        hidden, log[log.index(hidden) - 1])
    figures["frame rate, training environment hidden (FPS)"] = fps(hidden)
    if not t.get("global_step"):
        fails.append("training did not advance")
    return fails, figures


def trained_steps(e):
    return (e.get("training") or {}).get("global_step", 0) if e else 0


def training_rate(e, before):
    """Environment steps per second over a log entry's frames, from the entry `before` it
    (None: from the start of training)."""
    return round((trained_steps(e) - trained_steps(before)) / max(e.get("wall_s", 0), 1e-9), 1)


def fps(e):
    median = (e.get("frame_time") or {}).get("median_ms")
    return round(1000 / median, 1) if median else 0.0


def wait_for(browser, done, timeout_s, out=None, shots=None):
    """Polls the page until `done`; takes each screenshot the app asks for on the way (the
    app holds still until the request is removed)."""
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        state = browser.page_state()
        if state["shot"] and out is not None:
            name = "".join(c for c in state["shot"] if c.isalnum() or c in "-_") or "shot"
            path = os.path.join(out, f"{name}.png")
            browser.screenshot(path)
            shots.append(path)
            browser.call("Runtime.evaluate", {"expression":
                         "document.getElementById('autotest').removeAttribute('data-shot')"},
                         session=True)
            continue
        if done(state):
            return state
        time.sleep(0.25)
    return browser.page_state()


def autotest(url, out):
    started = time.time()
    browser = Browser([])
    try:
        browser.call("Page.navigate", {"url": url}, session=True)
        shots = []
        state = wait_for(browser, lambda s: s["done"] or s["state"] == "error", 600, out, shots)
        with open(os.path.join(out, "console.txt"), "w") as f:
            f.write("\n".join(browser.console) + "\n")
    finally:
        browser.close()
    if not state["done"]:
        print(f"the app did not finish its autotest: status '{state['status']}'")
        print("console:\n  " + "\n  ".join(browser.console[-20:]))
        return 1
    report = json.loads(state["report"])
    with open(os.path.join(out, "autotest.json"), "w") as f:
        json.dump(report, f, indent=1)
    fails, figures = check_report(report)
    expected = [e["instruction"].split()[1] for e in report["log"]
                if e["instruction"].startswith("screenshot ")]
    taken = [os.path.splitext(os.path.basename(p))[0] for p in shots]
    if taken != expected:
        fails.append(f"screenshots taken {taken}, the script asked for {expected}")
    looks = {}
    for path in shots:
        ok, looks[path] = not_blank(path)
        if not ok:
            fails.append(f"{path} looks blank ({looks[path]})")
    print(f"page: {state['mesh']}")
    print(f"autotest in the browser: {time.time() - started:.0f} s, "
          f"{len(browser.console)} console lines")
    for name, value in figures.items():
        print(f"  {name}: {value}")
    for path, look in looks.items():
        print(f"  screenshot {path}: {look}")
    for f in fails:
        print(f"FAIL: {f}")
    return 1 if fails else 0


def recording(url, out):
    """The page opens the recording its URL names and plays it to the end."""
    browser = Browser([])
    try:
        browser.call("Page.navigate", {"url": url}, session=True)
        # It ends "recording played: …"; "the recording …" says why it could not.
        ended = ("recording played", "the recording")
        state = wait_for(browser, lambda s: s["state"] == "error"
                         or s["app_status"].startswith(ended), 300)
        browser.screenshot(os.path.join(out, "recording.png"))
    finally:
        browser.close()
    status = state["app_status"]
    print(f"the page, given a recording in its URL, says: {status}")
    if not status.startswith("recording played"):
        print("FAIL: the page did not play the recording its URL names")
        return 1
    return 0


def nogl(url, out):
    browser = Browser(NO_GRAPHICS_FLAGS)
    try:
        browser.call("Page.navigate", {"url": url}, session=True)
        state = wait_for(browser, lambda s: "could start" in s["status"], 120)
        browser.screenshot(os.path.join(out, "no-webgl.png"))
    finally:
        browser.close()
    message = state["status"]
    print(f"without WebGL and WebGPU the page says: {message}")
    if state["state"] != "error" or "WebGL2" not in message:
        print("FAIL: the page did not explain that it needs WebGPU or WebGL2")
        return 1
    return 0


def loading(url, out):
    browser = Browser([])
    try:
        browser.call("Network.enable", session=True)
        browser.call("Network.emulateNetworkConditions",
                     {"offline": False, "latency": 0, "downloadThroughput": 2e6,
                      "uploadThroughput": 1e6}, session=True)
        browser.call("Page.navigate", {"url": url}, session=True)
        seen = []
        deadline = time.time() + 60
        while time.time() < deadline and len(seen) < 3:
            status = browser.page_state()["status"]
            if status.startswith("downloading endonav:") and status not in seen:
                seen.append(status)
                if len(seen) == 1:
                    browser.screenshot(os.path.join(out, "loading.png"))
            time.sleep(0.5)
    finally:
        browser.close()
    print("while loading at 2 MB/s the page says: " + " | ".join(seen))
    if len(seen) < 2:
        print("FAIL: the page did not show the download's progress")
        return 1
    return 0


if __name__ == "__main__":
    commands = {"autotest": autotest, "nogl": nogl, "loading": loading, "recording": recording}
    if len(sys.argv) != 4 or sys.argv[1] not in commands:
        sys.exit(__doc__)
    os.makedirs(sys.argv[3], exist_ok=True)
    sys.exit(commands[sys.argv[1]](sys.argv[2], sys.argv[3]))
