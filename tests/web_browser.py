"""Helpers for the browser tests: ``hcvis serve`` in a subprocess, Debian's chromium
driven by playwright, and reading what the page shows from its pixels.

Chromium is the system's (``/usr/bin/chromium``, installed by scripts/install.sh);
playwright's own browser download is never used. Everything stays on 127.0.0.1.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import subprocess
import sys
import threading
import time
from typing import Iterator

import numpy as np

CHROMIUM = "/usr/bin/chromium"
#: Chromium's options on a machine with no display and a closed network.
CHROMIUM_ARGS = [
    "--no-sandbox", "--headless", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
    "--disable-default-apps", "--mute-audio",
]
#: The selected handle's colour (gold, shaded) and the page's page-load patience.
PAGE_TIMEOUT_MS = 90_000


def browser_missing() -> str | None:
    """Why the browser tests cannot run here, or None."""
    try:
        import playwright  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install 'hcvis[test]')"
    if shutil.which(CHROMIUM) is None and not os.path.exists(CHROMIUM):
        return f"{CHROMIUM} is missing (apt-get install chromium; scripts/install.sh test)"
    return None


class Served:
    """A running ``hcvis serve``: its process, the printed address, its output."""

    def __init__(self, process: subprocess.Popen, url: str, lines: list[str]) -> None:
        self.process = process
        self.url = url
        self.lines = lines

    @property
    def port(self) -> int:
        return int(re.search(r":(\d+)/", self.url).group(1))  # type: ignore[union-attr]


def server_environment() -> dict[str, str]:
    """The server renders off screen (EGL), whatever display the tests have."""
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    env["VTK_DEFAULT_OPENGL_WINDOW"] = "vtkEGLRenderWindow"
    return env


@contextlib.contextmanager
def serve(*args: str, timeout: float = 240.0) -> Iterator[Served]:
    """Start ``python -m hcvis serve ARGS --port 0``; yield once it prints its address.

    The process is stopped (SIGTERM, then SIGKILL) at the end, by its own id.
    """
    command = [sys.executable, "-m", "hcvis", "serve", *args, "--port", "0"]
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env=server_environment(),
    )
    lines: list[str] = []
    found = threading.Event()
    url: list[str] = []

    def read() -> None:
        assert process.stdout is not None
        for line in process.stdout:
            lines.append(line.rstrip("\n"))
            match = re.search(r"open (http://\S+)", line)
            if match and not url:
                url.append(match.group(1))
                found.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + timeout
        while not found.wait(0.2):
            if process.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(
                    f"hcvis serve printed no address (exit {process.poll()}):\n" + "\n".join(lines)
                )
        yield Served(process, url[0], lines)
    finally:
        process.terminate()
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=20)
        reader.join(timeout=5)
        if process.stdout is not None:
            process.stdout.close()


@contextlib.contextmanager
def chromium(viewport: tuple[int, int] = (1200, 900)) -> Iterator["object"]:
    """A new page of a headless Debian chromium (playwright's sync API)."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            context = browser.new_context(
                viewport={"width": viewport[0], "height": viewport[1]}, accept_downloads=True
            )
            yield context.new_page()
        finally:
            browser.close()


#: Counts the frames the page receives (each one a new ``src`` of the view's image)
#: and the pointer moves it sees, with their times (performance.now(), ms).
FRAME_COUNTER = """() => {
    window.hcvisFrames = []; window.hcvisMoves = [];
    new MutationObserver((changes) => changes.forEach((change) => {
        if (change.target.tagName === 'IMG') window.hcvisFrames.push(performance.now());
    })).observe(document.body, {attributes: true, subtree: true, attributeFilter: ['src']});
    document.addEventListener('pointermove',
        () => window.hcvisMoves.push(performance.now()), true);
}"""


def open_page(page, url: str) -> None:
    """Load the page and wait for its first frame from the server."""
    page.goto(url)
    page.wait_for_function(
        "() => { const img = document.querySelector('img');"
        " return img && img.src.startsWith('blob:') && img.naturalWidth > 100; }",
        timeout=PAGE_TIMEOUT_MS,
    )
    page.evaluate(FRAME_COUNTER)


def frames(page) -> int:
    return int(page.evaluate("window.hcvisFrames.length"))


def wait_for_frames(page, after: int, *, settle_s: float = 1.5, timeout_s: float = 60.0) -> None:
    """Wait until a frame newer than ``after`` came and then none for ``settle_s``."""
    deadline = time.monotonic() + timeout_s
    while frames(page) <= after:
        if time.monotonic() > deadline:
            raise AssertionError("the page received no new frame")
        time.sleep(0.05)
    last, since = frames(page), time.monotonic()
    while time.monotonic() - since < settle_s:
        time.sleep(0.1)
        now = frames(page)
        if now != last:
            last, since = now, time.monotonic()
        if time.monotonic() > deadline:
            break


def view_box(page) -> tuple[float, float, float, float]:
    """(x, y, width, height) of the view's image on the page, in CSS pixels."""
    box = page.locator("img").first.bounding_box()
    assert box is not None
    return box["x"], box["y"], box["width"], box["height"]


def screenshot(page, path: str) -> np.ndarray:
    """Save the page as a PNG at ``path``; its pixels, (H, W, 3) uint8."""
    from PIL import Image

    page.screenshot(path=path)
    return np.asarray(Image.open(path).convert("RGB"))


def gold_mask(pixels: np.ndarray) -> np.ndarray:
    """Pixels of the selected handle: gold (255, 215, 0) shaded, green/red 0.78-0.88,
    no blue (the colour bar's yellow, (253, 231, 37), has green/red 0.91 and blue)."""
    rgb = pixels.astype(np.int32)
    red, green, blue = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (red > 140) & (green > 0.78 * red) & (green < 0.88 * red) & (blue < 20)


def selected_handle(pixels: np.ndarray, box: tuple[float, float, float, float]) -> tuple[float, float]:
    """Centre (page pixels) of the gold handle inside the view ``box``."""
    x0, y0, width, height = (int(round(v)) for v in box)
    mask = np.zeros(pixels.shape[:2], dtype=bool)
    mask[y0:y0 + height, x0:x0 + width] = gold_mask(pixels[y0:y0 + height, x0:x0 + width])
    ys, xs = np.nonzero(mask)
    assert xs.size > 40, f"no selected (gold) handle on the page ({xs.size} pixels)"
    return float(np.median(xs)), float(np.median(ys))


def viridis_pixels(pixels: np.ndarray, *, tolerance: int = 18) -> np.ndarray:
    """(H, W) bool: pixels within ``tolerance`` of a colour of viridis (the field's map)."""
    import matplotlib

    table = (matplotlib.colormaps["viridis"](np.linspace(0, 1, 64))[:, :3] * 255).astype(np.int32)
    flat = pixels.reshape(-1, 3).astype(np.int32)
    near = np.zeros(flat.shape[0], dtype=bool)
    for colour in table:
        near |= np.abs(flat - colour).max(axis=1) <= tolerance
    return near.reshape(pixels.shape[:2])


def drag(page, start: tuple[float, float], end: tuple[float, float], *, steps: int = 40,
         interval_s: float = 0.03) -> None:
    """A real drag with the left button: press at ``start``, move in ``steps`` steps
    (one every ``interval_s``, as a hand moves: the remote view drops a move that comes
    more than 200 ms after the previous one), release at ``end``."""
    page.mouse.move(*start)
    page.mouse.down()
    for step in range(1, steps + 1):
        t = step / steps
        page.mouse.move(start[0] + t * (end[0] - start[0]), start[1] + t * (end[1] - start[1]))
        time.sleep(interval_s)
    page.mouse.up()


def download(page, selector: str, folder: str) -> str:
    """Click ``selector``, wait for the download it starts; the saved file's path."""
    with page.expect_download(timeout=PAGE_TIMEOUT_MS) as info:
        page.click(selector)
    item = info.value
    path = os.path.join(folder, item.suggested_filename)
    item.save_as(path)
    return path
