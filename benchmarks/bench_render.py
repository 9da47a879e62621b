"""Switching the selected vertex and re-rendering, off screen, at level 8.

Run:  python benchmarks/bench_render.py            (about a minute on 2 cores)
      python benchmarks/bench_render.py --frames 15 --size 800x600

Target (issue 4): switching the selected vertex and re-rendering takes at most 50 ms a
frame (median) off screen on this machine's software renderer (Mesa llvmpipe via EGL).

Measured in one run, on the "figure" example (34-vertex cage, its 1,085-point mesh) at
level 8 (a 261 x 281 grid), 10 isolines, window 1024 x 768:

* ``baseline``: the straightforward way -- the grid drawn as a surface of cells
  (``pl.add_mesh(grid, scalars=...)``, NaN outside transparent), ``grid.contour`` for
  the isolines, both refreshed on every switch, pyvista's default MSAA (8 samples);
* ``scene (default MSAA)``: :class:`hcvis.scene.Scene` on a plotter with pyvista's
  default anti-aliasing left on (``multi_samples=None``);
* ``scene``: :class:`hcvis.scene.Scene` as ``hcvis render`` and the window use it
  (texture on the triangulated cage, flying-edges isolines, no MSAA);
* ``scene, drag``: one mouse-move of a drag (move a handle: the mesh, the field's
  surface and the isolines follow) and re-render; also with the mesh replaced by a
  100,000-point polyline, timing the update (model + scene, before drawing) apart.

Each frame is timed from the model change to the end of ``render_window.Render()``;
the figures are medians over ``--frames`` frames after two warm-up frames.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import numpy as np  # noqa: E402

TARGET_MS = 50.0


def _median_ms(step, frames: int) -> tuple[float, float, float]:
    """(median, min, max) milliseconds of ``step(k)`` over ``frames`` calls."""
    for k in range(2):
        step(k)
    times = []
    for k in range(frames):
        start = time.perf_counter()
        step(k + 2)
        times.append(1000.0 * (time.perf_counter() - start))
    return statistics.median(times), min(times), max(times)


def bench_baseline(field, mesh, size, frames):
    import pyvista as pv

    grid = field.grid.copy(deep=False)
    coordinates = np.asarray(field.grid.point_data["coordinates"])
    grid.point_data.clear()
    grid.point_data["value"] = coordinates[:, 0].copy()
    pl = pv.Plotter(off_screen=True, window_size=size)
    pl.add_mesh(grid, scalars="value", clim=(0, 1), cmap="viridis", nan_opacity=0.0,
                show_scalar_bar=True, lighting=False)
    values = list(np.arange(1, 11) / 11)
    lines = grid.contour(isosurfaces=values, scalars="value")
    pl.add_mesh(lines, color="white", line_width=1.6)
    pl.add_mesh(mesh, color="white", opacity=0.25, show_edges=True)
    pl.view_xy()
    pl.show(auto_close=False)

    def step(k):
        index = k % field.n_vertices
        grid.point_data["value"][:] = coordinates[:, index]
        grid.GetPointData().GetArray("value").Modified()
        lines.copy_from(grid.contour(isosurfaces=values, scalars="value"))
        pl.render()

    result = _median_ms(step, frames)
    pl.close()
    return result


def big_polyline(n_points: int = 100_000):
    """A closed circle of ``n_points`` points inside the figure's body."""
    import pyvista as pv

    angle = np.linspace(0.0, 2 * np.pi, n_points, endpoint=False)
    ring = np.c_[0.3 * np.cos(angle), 1.0 + 0.3 * np.sin(angle), np.zeros(n_points)]
    return pv.PolyData(ring, lines=np.r_[n_points + 1, np.arange(n_points), 0])


def bench_drag_update(model, size, frames):
    """(update-only, whole frame) medians for a drag with the current mesh."""
    import pyvista as pv

    from hcvis.scene import Scene

    pl = pv.Plotter(off_screen=True, window_size=size)
    scene = Scene(pl, model)
    pl.show(auto_close=False)
    rest = model.cage.vertices
    hand = min(26, model.cage.n_vertices - 1)
    model.select_vertex(hand)
    model.begin_drag()

    def move(k):
        angle = 2 * np.pi * k / 24
        model.move_vertex(hand, rest[hand] + 0.3 * np.array([np.cos(angle), np.sin(angle)]))

    update = _median_ms(move, frames)
    frame = _median_ms(lambda k: (move(k), pl.render()), frames)
    model.end_drag()
    model.reset_moved()
    scene.detach()
    pl.close()
    return update, frame


def bench_scene(model, size, frames, *, multi_samples, drag=False):
    import pyvista as pv

    from hcvis.scene import Scene

    pl = pv.Plotter(off_screen=True, window_size=size)
    scene = Scene(pl, model, multi_samples=multi_samples)
    pl.show(auto_close=False)
    n = model.cage.n_vertices
    rest = model.cage.vertices
    hand = min(26, n - 1)

    if drag:
        model.select_vertex(hand)
        model.begin_drag()

        def step(k):
            angle = 2 * np.pi * k / 24
            model.move_vertex(hand, rest[hand] + 0.3 * np.array([np.cos(angle), np.sin(angle)]))
            pl.render()
    else:
        def step(k):
            model.select_vertex(k % n)
            pl.render()

    result = _median_ms(step, frames)
    if drag:
        model.end_drag()
        model.reset_moved()
    scene.detach()
    pl.close()
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--level", type=int, default=8)
    parser.add_argument("--size", default="1024x768")
    args = parser.parse_args(argv)
    size = tuple(int(s) for s in args.size.split("x"))

    import pyvista as pv

    from hcvis import examples
    from hcvis.model import Model

    example = examples.load("figure")
    model = Model(example.cage, example.mesh, level=args.level)
    model.compute()
    field = model.field
    dims = field.grid.dimensions
    print(f"figure example: {field.n_vertices}-vertex cage, mesh of {example.mesh.n_points} "
          f"points, level {field.level} ({dims[0]} x {dims[1]} grid), window {size[0]}x{size[1]}, "
          f"{args.frames} frames, VTK {pv.vtk_version_info}, "
          f"{os.environ['VTK_DEFAULT_OPENGL_WINDOW']}")
    rows = [
        (f"baseline: surface of cells + contour, MSAA {pv.global_theme.multi_samples}",
         bench_baseline(field, example.mesh, size, args.frames)),
        (f"scene, MSAA {pv.global_theme.multi_samples}: switch vertex + render",
         bench_scene(model, size, args.frames, multi_samples=None)),
        ("scene: switch vertex + render",
         bench_scene(model, size, args.frames, multi_samples=0)),
        ("scene: drag step (mesh + field follow) + render",
         bench_scene(model, size, args.frames, multi_samples=0, drag=True)),
    ]
    print(f"\n{'case':<50} {'median ms':>10} {'min':>7} {'max':>7}")
    for name, (median, low, high) in rows[:4]:
        print(f"{name:<50} {median:>10.1f} {low:>7.1f} {high:>7.1f}")
    model.set_mesh(big_polyline())
    update, frame = bench_drag_update(model, size, args.frames)
    rows.append(("100,000-point polyline: drag update, no drawing", update))
    rows.append(("100,000-point polyline: drag step + render", frame))
    print(f"\n{'case':<50} {'median ms':>10} {'min':>7} {'max':>7}")
    for name, (median, low, high) in rows[4:]:
        print(f"{name:<50} {median:>10.1f} {low:>7.1f} {high:>7.1f}")
    switch = rows[2][1][0]
    baseline = rows[0][1][0]
    verdict = "meets" if switch <= TARGET_MS else "MISSES"
    print(f"\nvertex switch: {switch:.1f} ms median ({baseline / switch:.1f}x faster than the "
          f"baseline's {baseline:.1f} ms): {verdict} the {TARGET_MS:.0f} ms target")
    return 0


if __name__ == "__main__":
    sys.exit(main())
