"""The browser test of the web viewer (issue 13), run by `scripts/web.sh test`.

Serves the site on 127.0.0.1, drives Debian's headless Chromium (SwiftShader's WebGPU) through
chromedriver's WebDriver protocol (plain HTTP, no client library), and checks:

1. the page's first frame comes (its title begins with "svdag ready") and how long it took;
2. the stats it shows (#svdag-stats) equal `svdag stats --json` of the same model and depth;
3. a structure switch (Space, as on the desktop) shows the SVO: the title says so, and the SVO's
   image equals the DAG's (the same voxels);
4. a file dropped on the canvas (the bundled bunny, as a synthetic drop of a `File` built from its
   bytes, on the page opened at `?depth=11`) is built in the page's build worker: the stats shown
   become `svdag stats bunny.obj -d 11 --normals --json`, and the page went on drawing frames
   meanwhile, its progress signal (#svdag-progress, what the bar shows) moving;
5. the canvas's viewport equals the native viewer's (`svdag view --screenshot` under Xvfb, same
   window size) within a stated tolerance: at least 99.5 % of the viewport's pixels within 2
   levels a channel, and a mean absolute difference under 0.5 (SwiftShader's WebGPU and lavapipe
   may round floats differently; so far they agree exactly). The viewport is compared, not the
   panels, whose counters show each machine's timings and adapter;
6. Esc during a build (a second drop) cancels it: the worker is ended, the progress goes and the
   model shown stays.

Exits non-zero on any failure; prints the figures BENCHMARKS.md records.
"""

import argparse
import base64
import io
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

import numpy as np
from PIL import Image

WIDTH, HEIGHT = 1280, 800
DEPTH = 8  # the page's default depth (crates/viewer/src/lib.rs, VIEWER_DEPTH on wasm32)
DROP_DEPTH = 11  # the depth the dropped file is built at (`?depth=11`): builds long enough to span several of SwiftShader's frames
# Columns of the window the viewport spans, with a margin: the left panel is 250 points wide and
# the right one 330 (crates/viewer/src/viewer/mod.rs).
VIEW_X = (290, WIDTH - 350)
VIEW_Y = (20, HEIGHT - 20)
CHROMIUM_FLAGS = [
    "--headless=new",
    "--no-sandbox",
    "--enable-unsafe-webgpu",
    "--enable-features=Vulkan",
    "--use-vulkan=swiftshader",
    "--use-angle=swiftshader",
    f"--window-size={WIDTH},{HEIGHT}",
    "--force-device-scale-factor=1",
    "--hide-scrollbars",
]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class WebDriver:
    """The few WebDriver commands the test needs, over HTTP."""

    def __init__(self, port: int):
        self.base = f"http://127.0.0.1:{port}"
        caps = {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": "/usr/bin/chromium", "args": CHROMIUM_FLAGS},
            "goog:loggingPrefs": {"browser": "ALL"},
            # Navigation returns once the document is parsed; the test waits on the title itself.
            "pageLoadStrategy": "eager",
        }
        self.session = self.call("POST", "/session", {"capabilities": {"alwaysMatch": caps}})["sessionId"]

    def call(self, method: str, path: str, body=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.base + path, data=data, method=method, headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=300) as r:
                return json.loads(r.read())["value"]
        except urllib.error.HTTPError as e:
            raise RuntimeError(f"WebDriver {method} {path}: {e.code}: {e.read().decode(errors='replace')[:1500]}") from None

    def s(self, method: str, path: str, body=None):
        return self.call(method, f"/session/{self.session}{path}", body)

    def script(self, source: str, *args):
        return self.s("POST", "/execute/sync", {"script": source, "args": list(args)})

    def element(self, css: str) -> str:
        found = self.s("POST", "/element", {"using": "css selector", "value": css})
        return next(iter(found.values()))

    def console(self) -> str:
        """The page's console messages so far (chromedriver's log endpoint)."""
        try:
            return "\n".join(e["message"] for e in self.s("POST", "/se/log", {"type": "browser"}))
        except Exception as e:  # an older chromedriver
            return f"(no console log: {e})"

    def wait_title(self, prefix: str, timeout: float) -> str:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            title = self.s("GET", "/title")
            if title.startswith(prefix):
                return title
            if title.startswith("svdag: "):
                status = self.script("return document.getElementById('svdag-status').textContent")
                raise SystemExit(f"the page gave up: {title}: {status}")
            time.sleep(0.1)
        status = self.script("return document.getElementById('svdag-status').textContent")
        png = base64.b64decode(self.s("GET", "/screenshot"))
        path = os.path.join(tempfile.gettempdir(), "svdag-web-timeout.png")
        with open(path, "wb") as f:
            f.write(png)
        raise SystemExit(
            f"no title beginning {prefix!r} within {timeout} s (title {title!r}, status {status!r}; "
            f"page in {path}); console:\n{self.console()}"
        )

    def canvas_png(self) -> np.ndarray:
        # chromedriver gives the renderer 10 s to answer a screenshot, which a loaded machine (the
        # page tracing frame after frame on SwiftShader) can miss: that error alone is retried,
        # four times, after a pause; any other, or a fifth timeout, fails the test.
        attempts = 5
        for attempt in range(attempts):
            try:
                png = base64.b64decode(self.s("GET", f"/element/{self.element('#svdag-canvas')}/screenshot"))
                break
            except RuntimeError as e:
                if "Timed out receiving message from renderer" not in str(e) or attempt == attempts - 1:
                    raise
                print(f"screenshot: the renderer did not answer in time ({attempt + 1}); again", file=sys.stderr)
                time.sleep(5)
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)

    def quit(self):
        try:
            self.call("DELETE", f"/session/{self.session}")
        except Exception:
            pass


def drop(wd: "WebDriver", name: str):
    """Drops the site's file `name` on the canvas, as a user's drop (a synthetic DragEvent with a
    `File` made from its bytes, which eframe takes as a drop)."""
    wd.s(
        "POST",
        "/execute/async",
        {
            "script": """
            const [name, done] = [arguments[0], arguments[arguments.length - 1]];
            fetch(name).then(r => r.blob()).then(blob => {
              const dt = new DataTransfer();
              dt.items.add(new File([blob], name));
              const canvas = document.getElementById('svdag-canvas');
              for (const type of ['dragenter', 'dragover', 'drop'])
                canvas.dispatchEvent(new DragEvent(type, {dataTransfer: dt, bubbles: true, cancelable: true}));
              done(blob.size);
            });
            """,
            "args": [name],
        },
    )


def comparable(stats: dict) -> dict:
    """The figures that must agree: everything but timings and the input's label."""
    return {k: v for k, v in stats.items() if k not in ("timings_ms", "input")}


def viewport(image: np.ndarray) -> np.ndarray:
    return image[VIEW_Y[0] : VIEW_Y[1], VIEW_X[0] : VIEW_X[1]]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--site", required=True)
    ap.add_argument("--svdag", required=True, help="the native svdag binary")
    ap.add_argument("--keep", help="a folder to leave the screenshots in")
    ap.add_argument("--drop", required=True, help="a mesh to drop on the page (the bundled bunny)")
    args = ap.parse_args()
    failures = []
    out = args.keep or tempfile.mkdtemp(prefix="svdag-web-")
    os.makedirs(out, exist_ok=True)

    drop_name = os.path.basename(args.drop)
    cancel_name = "cancelled-" + drop_name  # the same mesh under another name, for the cancel
    for name in (drop_name, cancel_name):
        with open(args.drop, "rb") as src, open(os.path.join(args.site, name), "wb") as dst:
            dst.write(src.read())
    http_port, driver_port = free_port(), free_port()
    server = subprocess.Popen(
        [sys.executable, "-m", "http.server", "--bind", "127.0.0.1", "--directory", args.site, str(http_port)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    driver = subprocess.Popen(["chromedriver", f"--port={driver_port}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wd = None
    try:
        for _ in range(100):
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{driver_port}/status", timeout=1)
                urllib.request.urlopen(f"http://127.0.0.1:{http_port}/", timeout=1)
                break
            except OSError:
                time.sleep(0.1)
        wd = WebDriver(driver_port)
        # The page's viewport (the canvas) as large as the native window: the browser's window is
        # larger by its own frame.
        inner = wd.script("return [window.outerWidth - window.innerWidth, window.outerHeight - window.innerHeight]")
        wd.s("POST", "/window/rect", {"width": WIDTH + inner[0], "height": HEIGHT + inner[1]})
        start = time.monotonic()
        wd.s("POST", "/url", {"url": f"http://127.0.0.1:{http_port}/#bench"})
        title = wd.wait_title("svdag ready", 120)
        first_frame = time.monotonic() - start
        adapter = wd.script(
            "return navigator.gpu.requestAdapter().then(a => a ? (a.info ? a.info.vendor + ' ' + a.info.architecture + ' ' + a.info.description : 'adapter') : 'none')"
        )
        print(f"web: first frame after {first_frame:.2f} s ({title}; WebGPU adapter: {adapter})")
        if title != "svdag ready: dag":
            failures.append(f"the first structure shown is not the DAG: {title!r}")

        # 2. The stats shown against the CLI's for the bundled model at the page's depth (the
        # viewer makes normals for in-memory builds: --normals).
        shown = json.loads(wd.script("return document.getElementById('svdag-stats').textContent"))
        native = json.loads(
            subprocess.run([args.svdag, "stats", "-d", str(DEPTH), "--normals", "--json"], check=True, capture_output=True, text=True).stdout
        )
        if comparable(shown) != comparable(native):
            diff = {k: (shown.get(k), native.get(k)) for k in comparable(native) if shown.get(k) != native.get(k)}
            failures.append(f"the page's stats differ from `svdag stats`: {json.dumps(diff)[:2000]}")
        else:
            print(f"web: stats equal the CLI's ({shown['voxels']} voxels, DAG {shown['dag']['bytes']} bytes, SVO {shown['svo']['bytes']})")
        print(f"web: the page's build took {shown['timings_ms']}")

        time.sleep(0.5)
        dag_image = wd.canvas_png()
        Image.fromarray(dag_image.astype(np.uint8)).save(os.path.join(out, "web-dag.png"))

        # 3. Space switches DAG → SVO, as on the desktop.
        wd.s("POST", f"/element/{wd.element('#svdag-canvas')}/click", {})
        wd.s("POST", "/actions", {"actions": [{"type": "key", "id": "kb", "actions": [{"type": "keyDown", "value": " "}, {"type": "keyUp", "value": " "}]}]})
        title = wd.wait_title("svdag ready: svo", 30)
        time.sleep(0.5)
        svo_image = wd.canvas_png()
        Image.fromarray(svo_image.astype(np.uint8)).save(os.path.join(out, "web-svo.png"))
        same = (np.abs(viewport(svo_image) - viewport(dag_image)).max(axis=-1) <= 1).mean()
        print(f"web: switched to the SVO ({title}); its viewport equals the DAG's on {100 * same:.2f} % of pixels")
        if same < 0.999:
            failures.append(f"the SVO's image differs from the DAG's: {100 * same:.2f} % of pixels equal")

        # Frame time: with `#bench` in its address the page, once ready, traces a frame every
        # animation frame for a while and writes the median interval between its frames.
        frame_ms = None
        for _ in range(1200):  # 65 frames of ~0.7 s on SwiftShader
            text = wd.script("const e = document.getElementById('svdag-frame-ms'); return e ? e.textContent : ''")
            if text:
                frame_ms = json.loads(text)
                break
            time.sleep(0.1)
        if frame_ms is None:
            failures.append("the page did not report its frame time (#svdag-frame-ms)")
        else:
            print(
                f"web: frame time {frame_ms['median_ms']:.1f} ms (median of {frame_ms['frames']} frames traced back to back, "
                f"{frame_ms['width']}x{frame_ms['height']} viewport pixels, SwiftShader)"
            )

        # 5. The native viewer's window of the same size, under Xvfb on lavapipe.
        native_png = os.path.join(out, "native.png")
        subprocess.run(
            ["xvfb-run", "-a", "-s", f"-screen 0 {WIDTH}x{HEIGHT}x24", args.svdag, "view", "--depth", str(DEPTH), "--screenshot", native_png, "--frames", "10"],
            check=True,
            capture_output=True,
        )
        native_image = np.asarray(Image.open(native_png).convert("RGB")).astype(int)
        if native_image.shape != dag_image.shape:
            failures.append(f"the native window is {native_image.shape}, the page's canvas {dag_image.shape}")
        else:
            d = np.abs(viewport(native_image) - viewport(dag_image))
            close = (d.max(axis=-1) <= 2).mean()
            mean = d.mean()
            Image.fromarray((np.minimum(d * 4, 255)).astype(np.uint8)).save(os.path.join(out, "diff.png"))
            print(f"web: viewport against the native viewer: {100 * close:.2f} % of pixels within 2 levels, mean difference {mean:.3f}")
            if close < 0.995 or mean >= 0.5:
                failures.append(f"the page's viewport differs from the native one: {100 * close:.2f} % close, mean {mean:.2f} (images in {out})")
        # 4. A file dropped on the canvas is built in the page (the same path as the file picker),
        # in the build worker, at a depth where the build outlasts a few of SwiftShader's frames
        # (`?depth=`): the page records what its progress signal shows and how long its thread
        # was busy at a time (a 10 ms timer's longest gap) while the worker builds.
        wd.s("POST", "/url", {"url": f"http://127.0.0.1:{http_port}/?depth={DROP_DEPTH}"})
        wd.wait_title("svdag ready", 120)
        opened = [json.loads(t) for t in wd.script("return document.getElementById('svdag-progress-log').textContent").split("\n") if t]
        print(f"web: the page opened at depth {DROP_DEPTH}; its progress bar showed {len(opened)} states: {', '.join(str(p['stage']) + ' ' + str(p['fraction']) for p in opened[:12])}")
        # The textured Spot's colours take most of the build in the page (one thread: computed
        # before the SVO); their stage shows while it is under way.
        if not any(p["stage"] == "attributes" and p["fraction"] is not None and 0 < p["fraction"] < 1 for p in opened):
            failures.append(f"the default model's build showed no attributes' stage under way: {opened}")
        wd.script(
            """
            window.__svdag = {progress: [], longest: 0, building: false, received: null, handover: null};
            const seen = () => {
              const e = document.getElementById('svdag-progress');
              const text = e ? e.textContent : '';
              const s = window.__svdag;
              const receiving = text.includes('"receive"');
              // The worker's part: from the first progress text to its result.
              s.building = text !== '' && !receiving;
              if (receiving && s.received === null) s.received = performance.now();
              if (text === '' && s.received !== null && s.handover === null) s.handover = performance.now() - s.received;
              if (text && !receiving && s.progress[s.progress.length - 1] !== text) s.progress.push(text);
            };
            new MutationObserver(seen).observe(document.body, {subtree: true, childList: true, characterData: true});
            // A timer every 10 ms: its gaps are the times the page's thread was busy (animation
            // frames would also count SwiftShader's, which the compositor waits for).
            let last = performance.now();
            const tick = () => {
              const now = performance.now();
              if (window.__svdag.building) window.__svdag.longest = Math.max(window.__svdag.longest, now - last);
              last = now;
              setTimeout(tick, 10);
            };
            setTimeout(tick, 10);
            """
        )
        drop(wd, drop_name)
        dropped = None
        for _ in range(600):
            text = wd.script("return document.getElementById('svdag-stats').textContent")
            stats = json.loads(text) if text else {}
            if stats.get("input") == drop_name and stats.get("depth") == DROP_DEPTH:
                dropped = stats
                break
            time.sleep(0.1)
        if dropped is None:
            failures.append(f"the dropped {drop_name} was not built and shown within 60 s")
        else:
            want = json.loads(
                subprocess.run([args.svdag, "stats", args.drop, "-d", str(DROP_DEPTH), "--normals", "--json"], check=True, capture_output=True, text=True).stdout
            )
            if comparable(dropped) != comparable(want):
                failures.append(f"the dropped {drop_name}'s stats differ from `svdag stats`")
            else:
                print(f"web: the dropped {drop_name} was built in the page: stats equal the CLI's ({dropped['voxels']} voxels)")
            seen = wd.script("return window.__svdag")
            progress = [json.loads(t) for t in seen["progress"]]
            print(
                f"web: while it built ({dropped['timings_ms']['voxelize']:.0f} ms voxelizing) the page drew "
                f"{len(progress)} progress states ({', '.join(str(p['stage']) + ' ' + str(p['fraction']) for p in progress[:12])}); "
                f"longest the page's thread was busy {seen['longest']:.0f} ms; then the page took "
                f"{seen['handover'] or 0:.0f} ms to check, count and upload the result"
            )
            # The bar moved (a stage or a fraction changed between two frames of one build), and
            # the build did not hold the page's thread: its timers went on. How many
            # frames a build spans here depends on SwiftShader, which shares the two cores with
            # the worker, so both builds count.
            moving = [p for p in opened + progress if p["fraction"] is not None and 0 < p["fraction"] < 1]
            if len(opened) < 2 or not moving or not progress:
                failures.append(f"the page's progress bar did not move while it built: {opened} / {progress}")
            if seen["longest"] >= 0.5 * dropped["timings_ms"]["voxelize"]:
                failures.append(f"the page's thread paused {seen['longest']:.0f} ms while the dropped file built")

        # 6. Esc cancels a build in the page (its worker is ended): the progress goes, the model
        # shown stays, and the cancelled file never appears.
        progress_text = "return (document.getElementById('svdag-progress') || {}).textContent || ''"
        wd.s("POST", f"/element/{wd.element('#svdag-canvas')}/click", {})  # keyboard focus
        drop(wd, cancel_name)
        for _ in range(300):
            if wd.script(progress_text):
                break
            time.sleep(0.02)
        wd.s("POST", "/actions", {"actions": [{"type": "key", "id": "kb", "actions": [{"type": "keyDown", "value": "\ue00c"}, {"type": "keyUp", "value": "\ue00c"}]}]})
        pressed = time.monotonic()
        while wd.script(progress_text) and time.monotonic() - pressed < 10:
            time.sleep(0.02)
        stopped = time.monotonic() - pressed
        time.sleep(3)
        shown = json.loads(wd.script("return document.getElementById('svdag-stats').textContent") or "{}")
        print(f"web: Esc during the build of {cancel_name}: the progress went {stopped:.2f} s later; the page shows {shown.get('input')}")
        if stopped >= 10 or shown.get("input") != drop_name:
            failures.append(f"Esc did not cancel the build of {cancel_name} (progress gone after {stopped:.1f} s, shown: {shown.get('input')})")
    finally:
        if wd:
            wd.quit()
        driver.terminate()
        server.terminate()
    for f in failures:
        print(f"web: FAILED: {f}")
    print(f"web: {'ok' if not failures else 'FAILED'} (screenshots in {out})")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
