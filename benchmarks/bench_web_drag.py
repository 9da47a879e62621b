"""Drag latency of ``hcvis serve`` in a real browser: pointer event to the frame showing it.

Run:  python benchmarks/bench_web_drag.py                  (about a minute)
      python benchmarks/bench_web_drag.py --scene data/3d/airplane.json --vertex 4

Starts ``hcvis serve SCENE --port 0``, opens its page in Debian's headless chromium
(playwright, as tests/test_web.py does), selects ``--vertex`` and drags its handle with
real mouse moves, one every ``--interval`` ms. In the page, every pointer move is
timestamped, and every frame the server sends (a new ``src`` of the view's image) is
decoded and the gold (selected) handle found in its pixels. A frame's latency is its
arrival time minus the time of the move whose cursor position the handle sits under:
the time from a pointer event to the first frame that shows it (while dragged, the handle
is hot pink: that colour is found). Moves that no frame
shows (the server coalesces moves while it renders) are counted apart.

Baseline, in the same run and process-free: what the server does for one move, in this
process -- ``model.move_vertex`` (the mesh follows through the Deformer), render, and
read the image back (``plotter.screenshot``) -- at the page's render size. The
difference is encoding, the WebSocket, decoding and displaying the image, and the
event's own trip.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))

import numpy as np  # noqa: E402

#: In the page: times of pointer moves with their positions, and of each frame with the
#: dragged (hot pink) handle's centre found in it (page pixels; NaN when the frame shows
#: no dragged handle), searched near its last position.
LATENCY_PROBE = """() => {
    const moves = [], frames = [];
    window.hcvisLatency = {moves, frames};
    document.addEventListener('pointermove',
        (e) => moves.push([performance.now(), e.clientX, e.clientY]), true);
    const img = document.querySelector('img');
    const canvas = document.createElement('canvas');
    const context = canvas.getContext('2d', {willReadFrequently: true});
    let last = null;
    new MutationObserver(() => {
        const arrived = performance.now();
        const frame = new Image();
        frame.onload = () => {
            const box = img.getBoundingClientRect();
            const w = frame.naturalWidth, h = frame.naturalHeight;
            const sx = box.width / w, sy = box.height / h;
            let x0 = 0, y0 = 0, x1 = w, y1 = h;
            if (last) {
                x0 = Math.max(0, Math.floor((last[0] - box.left) / sx) - 120);
                x1 = Math.min(w, Math.ceil((last[0] - box.left) / sx) + 120);
                y0 = Math.max(0, Math.floor((last[1] - box.top) / sy) - 120);
                y1 = Math.min(h, Math.ceil((last[1] - box.top) / sy) + 120);
            }
            canvas.width = w; canvas.height = h;
            context.drawImage(frame, 0, 0);
            const data = context.getImageData(x0, y0, x1 - x0, y1 - y0).data;
            let n = 0, sumx = 0, sumy = 0;
            for (let y = 0; y < y1 - y0; y++) for (let x = 0; x < x1 - x0; x++) {
                const i = 4 * (y * (x1 - x0) + x);
                const r = data[i], g = data[i + 1], b = data[i + 2];
                // the dragged handle is hot pink (255, 105, 180), shaded
                if (r > 120 && g > 0.30 * r && g < 0.52 * r && b > 0.55 * r && b < 0.85 * r) {
                    n++; sumx += x; sumy += y;
                }
            }
            if (n > 20) {
                last = [box.left + (x0 + sumx / n) * sx, box.top + (y0 + sumy / n) * sy];
                frames.push([arrived, last[0], last[1], performance.now()]);
            } else {
                frames.push([arrived, NaN, NaN, performance.now()]);
            }
        };
        frame.src = img.src;
    }).observe(img, {attributes: true, attributeFilter: ['src']});
}"""


def baseline_ms(scene: str, vertex: int, size: tuple[int, int], moves: int) -> float:
    """Median ms of one move's server-side work in this process (no browser)."""
    import pyvista as pv

    from hcvis.cli.render_cmd import load_model
    from hcvis.scene import Scene

    model = load_model(scene)
    model.compute()
    model.select_vertex(vertex)
    pl = pv.Plotter(off_screen=True, window_size=list(size))
    scene_ = Scene(pl, model)
    scene_.reset_camera()
    pl.render()
    start = np.array(model.current_vertices[vertex], dtype=np.float64)
    step = 0.002 * float(np.ptp(model.cage.vertices, axis=0).max())
    times = []
    model.begin_drag()
    for i in range(moves + 2):
        t = time.perf_counter()
        model.move_vertex(vertex, start + step * (i + 1))
        pl.render()
        pl.screenshot(return_img=True)
        times.append(time.perf_counter() - t)
    model.end_drag()
    pl.close()
    return 1000 * statistics.median(times[2:])


def browser_drag(scene: str, vertex: int, steps: int, interval_ms: float, step_px: float):
    from web_browser import (chromium, frames, open_page, screenshot, selected_handle, serve,
                             view_box, wait_for_frames)

    with serve(scene) as served, chromium() as page:
        open_page(page, served.url)
        wait_for_frames(page, 0, settle_s=1.0)
        page.locator("#vertex-select").click(force=True)
        page.get_by_role("option", name=str(vertex), exact=True).click()
        before = frames(page)
        wait_for_frames(page, before)
        box = view_box(page)
        x, y = selected_handle(screenshot(page, "/tmp/bench_web_drag.png"), box)
        last = [x, y]
        size = page.evaluate("[document.querySelector('img').naturalWidth,"
                             " document.querySelector('img').naturalHeight]")
        page.evaluate(LATENCY_PROBE.replace("let last = null;", f"let last = {last};"))
        page.mouse.move(x, y)
        page.mouse.down()
        for i in range(1, steps + 1):
            page.mouse.move(x + step_px * i, y - 0.5 * step_px * i)
            time.sleep(interval_ms / 1000)
        page.mouse.up()
        time.sleep(2.0)
        data = page.evaluate("window.hcvisLatency")
    return data, tuple(size)


def latencies(data) -> tuple[list[float], int, int]:
    """(latency of each frame that moved the handle, ms; moves shown; moves in all)."""
    moves = np.array(data["moves"], dtype=np.float64).reshape(-1, 3)
    frames = np.array(data["frames"], dtype=np.float64).reshape(-1, 4)
    out, shown = [], set()
    previous = None
    for arrived, fx, fy, _decoded in frames:
        if not np.isfinite(fx):
            continue
        earlier = moves[moves[:, 0] <= arrived]
        if not len(earlier):
            continue
        distance = np.hypot(earlier[:, 1] - fx, earlier[:, 2] - fy)
        best = int(np.argmin(distance))
        if distance[best] > 2.0 or best == previous or best == 0:
            continue  # not under a cursor position (yet), the same as before, or the press
        previous = best
        shown.add(best)
        out.append(arrived - earlier[best, 0])
    return out, len(shown), len(moves)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scene", default=os.path.join(ROOT, "data", "figure.json"))
    parser.add_argument("--vertex", type=int, default=5)
    parser.add_argument("--steps", type=int, default=60)
    parser.add_argument("--interval", type=float, default=30.0, help="ms between moves")
    parser.add_argument("--step-px", type=float, default=3.0)
    args = parser.parse_args(argv)

    data, size = browser_drag(args.scene, args.vertex, args.steps, args.interval, args.step_px)
    lat, shown, n_moves = latencies(data)
    base = baseline_ms(args.scene, args.vertex, size, 15)
    load = os.getloadavg()
    print(f"scene {os.path.relpath(args.scene, ROOT)}, vertex {args.vertex}, render {size[0]}x{size[1]}, "
          f"{n_moves} pointer moves every {args.interval:g} ms; load {load[0]:.1f} {load[1]:.1f}")
    if not lat:
        print("no frame showed the handle under a cursor position")
        return 1
    frames = np.array(data["frames"], dtype=np.float64).reshape(-1, 4)
    frames = frames[frames[:, 0] <= np.array(data["moves"])[-1][0]]  # while dragging
    span_s = (frames[-1, 0] - frames[0, 0]) / 1000 if len(frames) > 1 else float("nan")
    print(f"browser: pointer event -> frame showing it: median {statistics.median(lat):.0f} ms, "
          f"p90 {np.percentile(lat, 90):.0f} ms, min {min(lat):.0f} ms "
          f"({len(lat)} frames; {shown} of {n_moves} moves shown, the rest coalesced; "
          f"{len(frames) / span_s:.1f} frames/s)")
    print(f"baseline (in process, no browser): move_vertex + render + read back: "
          f"median {base:.1f} ms")
    print(f"ratio: browser latency / server work = {statistics.median(lat) / base:.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
