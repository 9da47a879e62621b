"""One drag update of the window with a 100,000-point mesh: hcvis against rebuilding.

Run:  python benchmarks/bench_drag.py            (a few minutes on 2 busy cores)
      python benchmarks/bench_drag.py --quick    (fewer frames)
      QT_QPA_PLATFORM=xcb VTK_DEFAULT_OPENGL_WINDOW=vtkXOpenGLRenderWindow \
        xvfb-run -a -s "-screen 0 1280x1024x24" python benchmarks/bench_drag.py --window
                                                  (also the real window, under Xvfb)

Setup: the built-in "figure" cage (34 vertices), its harmonic field at level 7 (the
window's default), and a triangulated mesh of >= 100,000 points filling the figure.
Drawn off-screen (EGL, Mesa llvmpipe: a software renderer) at 1024 x 768 by the same
:class:`hcvis.scene.Scene` and :class:`hcvis.widgets.Tools` the window uses.

Measured, as medians over many frames of one continuous drag of the figure's hand:

* ``before drawing``: ``model.move_vertex`` inside a drag: the Deformer moves the mesh
  and the scene writes the new points into its existing dataset (and the cage actors),
  the handle widgets follow. No render. Target (issue 5): <= 5 ms.
* ``whole frame``: a real mouse-move event on the interactor while a sphere handle is
  grabbed: the widget moves, calls back into the model (as above), and renders.
  Target: <= 50 ms on this software renderer.

Baseline, in the same run: what a straightforward implementation does per mouse move,
``points = W @ moved`` with the dense (M, N) weight matrix, then a new PolyData and a
new mesh actor (``plotter.add_mesh``) replacing the old one, then a render.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import numpy as np  # noqa: E402

MIN_POINTS = 100_000
SIZE = (1024, 768)


def figure_mesh(cage, min_points: int = MIN_POINTS):
    """A triangulated grid clipped to ``cage``, with at least ``min_points`` points inside."""
    import pyvista as pv

    from hcvis._engine.polygon import contains

    lower, upper = cage.bounds
    resolution = 300
    while True:
        plane = pv.Plane(
            center=(*(0.5 * (lower + upper)), 0.0),
            i_size=float(upper[0] - lower[0]), j_size=float(upper[1] - lower[1]),
            i_resolution=resolution, j_resolution=resolution,
        ).triangulate()
        inside = contains(cage, np.asarray(plane.points)[:, :2])
        if inside.sum() >= min_points:
            mesh = plane.extract_points(inside, adjacent_cells=False).extract_surface(
                algorithm=None
            )
            mesh.clear_data()
            return mesh
        resolution = int(resolution * 1.15)


def polyline_mesh(cage, n_points: int = MIN_POINTS):
    """A closed polyline of ``n_points`` points: a wavy loop inside ``cage``."""
    import pyvista as pv

    from hcvis._engine.polygon import contains

    lower, upper = cage.bounds
    centre = 0.5 * (lower + upper)
    t = np.linspace(0, 2 * np.pi, n_points, endpoint=False)
    for scale in np.linspace(0.45, 0.05, 9):
        radius = scale * (upper - lower) * (1 + 0.1 * np.sin(40 * t))[:, None]
        xy = centre + radius * np.c_[np.cos(t), np.sin(t)]
        if contains(cage, xy).all():
            break
    poly = pv.PolyData(np.c_[xy, np.zeros(n_points)])
    poly.lines = np.r_[n_points + 1, np.arange(n_points), 0]
    return poly


def _median_ms(samples: list[float]) -> float:
    return 1e3 * statistics.median(samples)


def _path(start, k: int, frames: int, radius: float):
    """The k-th position of a drag: a slow circle around ``start``."""
    angle = np.pi * k / frames  # half a turn: the drag ends away from where it began
    return start + radius * np.array([np.sin(angle), 1 - np.cos(angle)])


def bench_hcvis(model, handle: int, frames: int) -> dict[str, float]:
    import pyvista as pv

    from hcvis.scene import Scene
    from hcvis.widgets import Tools, world_to_display

    pl = pv.Plotter(off_screen=True, window_size=SIZE)
    scene = Scene(pl, model)
    tools = Tools(pl, model)
    tools.set_mode("handles")
    pl.show(auto_close=False, interactive=False)  # (before show, render() does nothing)
    pl.render()
    start = model.cage.vertices[handle].copy()
    radius = 0.05 * float(np.ptp(model.cage.vertices, axis=0).max())

    # before drawing: the model call the handle makes on every mouse move
    before = []
    model.begin_drag()
    for k in range(frames):
        target = _path(start, k + 1, frames, radius)
        t0 = time.perf_counter()
        model.move_vertex(handle, target)
        before.append(time.perf_counter() - t0)
    model.end_drag()
    model.reset_moved()
    pl.render()

    # the whole frame: a mouse move on the interactor with the handle grabbed
    iren = pl.iren.interactor
    renderer = pl.renderer
    press = world_to_display(renderer, start)
    iren.SetEventInformation(int(round(press[0])), int(round(press[1])))
    iren.InvokeEvent("LeftButtonPressEvent")
    renders = [0]
    tag = pl.render_window.AddObserver("EndEvent", lambda *_: renders.__setitem__(0, renders[0] + 1))
    whole = []
    for k in range(frames):
        xy = world_to_display(renderer, _path(start, k + 1, frames, radius))
        iren.SetEventInformation(int(round(xy[0])), int(round(xy[1])))
        renders[0] = 0
        t0 = time.perf_counter()
        iren.InvokeEvent("MouseMoveEvent")
        if renders[0] == 0:
            # The widget asks its interactor to render, as in the window; should an
            # off-screen interactor skip that, render here, once.
            pl.render()
        whole.append(time.perf_counter() - t0)
        if renders[0] != 1:
            raise RuntimeError(f"a mouse move drew {renders[0]} frames, not one")
    pl.render_window.RemoveObserver(tag)
    iren.InvokeEvent("LeftButtonReleaseEvent")
    # what drawing alone costs: the same picture redrawn with nothing changed, with and
    # without the handle widgets (interleaved, so the machine's load hits both alike)
    static, static_no_handles = [], []
    for _ in range(max(5, frames // 4)):
        for enabled, store in ((True, static), (False, static_no_handles)):
            tools.handles.set_enabled(enabled)
            pl.render()
            t0 = time.perf_counter()
            pl.render()
            store.append(time.perf_counter() - t0)
    tools.handles.set_enabled(True)
    moved = model.moved_vertices is not None and not np.allclose(model.moved_vertices[handle], start)
    if not moved or tools.errors:
        raise RuntimeError(f"the simulated drag did not move the handle ({tools.errors})")
    expected = model.deformer.deform(model.moved_vertices)
    drawn = np.asarray(scene.painter.datasets["mesh"].points)[:, :2]
    error = float(np.abs(drawn - expected[:, :2]).max())
    tools.close()
    scene.detach()
    pl.close()
    model.reset_moved()
    return {"before": _median_ms(before), "whole": _median_ms(whole), "error": error,
            "static": _median_ms(static), "static_no_handles": _median_ms(static_no_handles)}


def bench_baseline(model, handle: int, frames: int) -> dict[str, float]:
    """Dense weights, a new mesh and a new actor per mouse move."""
    import pyvista as pv

    from hcvis.scene import Scene

    pl = pv.Plotter(off_screen=True, window_size=SIZE)
    mesh = model.mesh
    scene = Scene(pl, model)  # the same field, cage and isolines underneath
    scene.painter.actors["mesh"].visibility = False
    look = scene.painter.actors["mesh"].GetProperty()
    weights = model.field.weights(np.asarray(mesh.points)[:, :2])
    weights = np.nan_to_num(weights)  # (points outside would stay put; none here)
    faces = mesh.faces if mesh.faces.size else None
    lines = mesh.lines if faces is None else None
    pl.show(auto_close=False, interactive=False)
    pl.render()
    start = model.cage.vertices[handle].copy()
    radius = 0.05 * float(np.ptp(model.cage.vertices, axis=0).max())
    moved = model.cage.vertices.copy()
    before, whole = [], []
    for k in range(frames):
        moved[handle] = _path(start, k + 1, frames, radius)
        t0 = time.perf_counter()
        xy = weights @ moved
        poly = pv.PolyData(np.column_stack([xy, np.full(len(xy), 1e-3)]), faces=faces,
                           lines=lines)
        actor = pl.add_mesh(poly, name="baseline-mesh", reset_camera=False, render=False)
        actor.SetProperty(look)  # drawn exactly as the scene draws the mesh
        t1 = time.perf_counter()
        pl.render()
        t2 = time.perf_counter()
        before.append(t1 - t0)
        whole.append(t2 - t0)
    scene.detach()
    pl.close()
    return {"before": _median_ms(before), "whole": _median_ms(whole)}


def bench_window(model, handle: int, frames: int) -> dict[str, float]:
    """The same drag in the real window (Qt, pyvistaqt) under the current display."""
    os.environ.setdefault("QT_API", "pyqt6")
    from qtpy import QtCore, QtWidgets
    from qtpy.QtTest import QTest

    from hcvis.window.main import MainWindow
    from hcvis.widgets import world_to_display

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication([])
    window = MainWindow(model)
    window.resize(SIZE[0], SIZE[1] + 90)  # + menus, toolbar and status bar
    window.show()
    QTest.qWaitForWindowExposed(window)
    window.reset_view()
    plotter = window.plotter
    start = model.cage.vertices[handle].copy()
    radius = 0.05 * float(np.ptp(model.cage.vertices, axis=0).max())

    def qt_pos(world):
        x, y = world_to_display(plotter.renderer, world)
        return QtCore.QPoint(int(round(x)), int(round(plotter.height() - 1 - y)))

    left = QtCore.Qt.MouseButton.LeftButton
    QTest.mousePress(plotter, left, pos=qt_pos(start))
    whole = []
    for k in range(frames):
        pos = qt_pos(_path(start, k + 1, frames, radius))
        t0 = time.perf_counter()
        QTest.mouseMove(plotter, pos)
        app.processEvents()  # the repaint of the view
        whole.append(time.perf_counter() - t0)
    QTest.mouseRelease(plotter, left, pos=pos)
    if model.moved_vertices is None or window.tools.errors:
        raise RuntimeError(f"the window's drag did not move the handle ({window.tools.errors})")
    window.confirm_close = False
    window.close()
    model.reset_moved()
    return {"whole": _median_ms(whole), "size": (plotter.width(), plotter.height())}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames")
    parser.add_argument("--frames", type=int, default=None)
    parser.add_argument("--level", type=int, default=7)
    parser.add_argument(
        "--window", action="store_true",
        help="also drag in the real Qt window (needs a display: run under xvfb-run)",
    )
    args = parser.parse_args(argv)
    frames = args.frames or (40 if args.quick else 150)

    import warnings

    from hcvis import examples
    from hcvis.model import Model

    example = examples.load("figure")
    cage = example.cage
    print(f"cage: figure, {cage.n_vertices} vertices; level {args.level}; {frames} frames a "
          f"case; window {SIZE[0]}x{SIZE[1]} off-screen (software renderer); medians")
    print()
    print(f"{'per mouse move (median ms)':<52}{'before drawing':>15}{'whole frame':>13}"
          f"{'redraw only':>13}")
    results = {}
    for kind, mesh in (("triangles", figure_mesh(cage)), ("polyline", polyline_mesh(cage))):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # (no point is outside; keep the output clean)
            model = Model(cage, mesh, level=args.level)
            model.compute()
        # drag the vertex with the most influence on the mesh
        sample = np.asarray(mesh.points)[::50, :2]
        handle = int(np.argmax(np.nansum(model.field.weights(sample), axis=0)))
        what = (f"{mesh.n_points:,} points, {mesh.n_cells:,} triangles" if kind == "triangles"
                else f"{mesh.n_points:,}-point closed polyline")
        ours = bench_hcvis(model, handle, frames)
        base = bench_baseline(model, handle, frames)
        results[kind] = ours
        print(f"mesh: {what}, dragging vertex {handle}")
        print(f"{'  hcvis: Deformer + datasets updated in place':<52}"
              f"{ours['before']:>15.2f}{ours['whole']:>13.1f}{ours['static']:>13.1f}")
        print(f"{'  (redraw only, handle widgets hidden)':<52}{'':>15}{'':>13}"
              f"{ours['static_no_handles']:>13.1f}")
        print(f"{'  baseline: dense W @ C, new mesh actor':<52}"
              f"{base['before']:>15.2f}{base['whole']:>13.1f}")
        print(f"{'  drawn mesh vs Deformer.deform, max difference':<52}{ours['error']:>15.1e}")
        if args.window:
            shown = bench_window(model, handle, frames)
            label = f"  the Qt window ({shown['size'][0]}x{shown['size'][1]} view)"
            print(f"{label:<52}{'':>15}{shown['whole']:>13.1f}")
    print()
    for kind, ours in results.items():
        print(f"targets, {kind}: before drawing <= 5 ms "
              f"{'met' if ours['before'] <= 5 else 'MISSED'}; whole frame <= 50 ms "
              f"{'met' if ours['whole'] <= 50 else 'MISSED'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
