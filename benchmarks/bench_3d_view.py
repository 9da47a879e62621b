"""3D: selecting another cage vertex, and one drag step, on a character at level 7.

Run:  python benchmarks/bench_3d_view.py                       (computes the field: ~1 min)
      python benchmarks/bench_3d_view.py --field char7.vtkhdf  (a field saved before)
      python benchmarks/bench_3d_view.py --save-field char7.vtkhdf

Targets (issue 20): selecting another vertex in 3D takes at most 150 ms at level 7; one
drag step with a 15,000-vertex character takes at most 50 ms of work before drawing.

The model is the character of ``tests/character.py`` (15,002-vertex mesh, 116-vertex cage,
standing up +Y), its field at ``--level`` (7). Measured in one run, off screen (EGL):

* ``select, before``: what the 3D painter did on every selection before (issue 20): the
  vertex's region of influence over the whole grid (``slices3d.region_of_influence``),
  the three planes cut by every node's distance to the cage (``slices3d.cut_slices``)
  and every coordinate evaluated at their points (``slices3d.slice_weights``);
* ``select``: ``model.select_vertex(i)`` with a :class:`hcvis.scene.Scene` drawing the
  model (mesh, cage, slices, isolines): the scene updated, before drawing; and
  ``select + draw`` with the render after it. Every vertex is selected once (the planes
  a vertex shares with one selected before are read back, as in the window);
* ``drag step``: one ``model.move_vertex`` of a drag (the handle's call on a mouse move):
  the mesh, the cage, the slices and their isolines follow, before drawing; with the mesh
  coloured by its faces' area ratio as well; ``drag step, before``: the straightforward
  step (``Deformer.deform`` and the slices' product afresh, the isolines re-contoured).

Medians over the vertices (or steps), after one warm-up.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))

import numpy as np  # noqa: E402

SELECT_TARGET_MS = 150.0
DRAG_TARGET_MS = 50.0
SIZE = (1200, 800)


def _ms(samples: list[float]) -> str:
    return f"{1000 * statistics.median(samples):7.1f} ms (min {1000 * min(samples):.1f}, max {1000 * max(samples):.1f})"


def load_model(args):
    from character import character_cage, character_mesh

    import hcvis
    from hcvis.field import CoordinateField
    from hcvis.model import Model

    if args.field:
        field = CoordinateField.load(args.field)
    else:
        start = time.perf_counter()
        field = hcvis.harmonic_field(character_cage(), level=args.level)
        print(f"computed the level-{field.level} field in {time.perf_counter() - start:.1f} s")
        if args.save_field:
            field.save(args.save_field)
    model = Model(field.cage, level=field.level)
    model.set_field(field)
    model.set_mesh(character_mesh())
    return model


def vertices_to_select(n_vertices: int, count: int) -> list[int]:
    return [int(v) for v in np.linspace(1, n_vertices - 1, count).round()]


def bench_select_before(model, vertices) -> list[float]:
    from hcvis.painters import slices3d

    field = model.field
    times = []
    for k, index in enumerate([vertices[0], *vertices]):
        start = time.perf_counter()
        origin, _ = slices3d.region_of_influence(field, index)
        points = np.asarray(slices3d.cut_slices(field, origin).points, dtype=np.float64)
        weights = slices3d.slice_weights(field, points)
        _ = weights[:, index].copy()
        if k:
            times.append(time.perf_counter() - start)
    return times


def bench_select(model, vertices) -> tuple[list[float], list[float]]:
    import pyvista as pv

    from hcvis.scene import Scene

    pl = pv.Plotter(off_screen=True, window_size=SIZE)
    scene = Scene(pl, model)
    pl.show(auto_close=False, interactive=False)  # (before show, render() does nothing)
    pl.render()
    update, whole = [], []
    for index in vertices:
        start = time.perf_counter()
        model.select_vertex(index)
        middle = time.perf_counter()
        pl.render()
        end = time.perf_counter()
        update.append(middle - start)
        whole.append(end - start)
    if scene.painter.datasets["slices"].n_points == 0:
        raise RuntimeError("no slices were drawn")
    scene.detach()
    pl.close()
    return update, whole


def _drag_path(start, k: int, steps: int, radius: float) -> np.ndarray:
    angle = 2.0 * np.pi * k / steps
    return start + radius * np.array([np.cos(angle) - 1.0, np.sin(angle), 0.5 * np.sin(angle)])


def bench_drag(model, handle: int, steps: int, colouring: str) -> list[float]:
    import pyvista as pv

    from hcvis.scene import Scene

    model.reset_moved()
    model.set_view(selected_vertex=handle, mesh_colouring=colouring)
    pl = pv.Plotter(off_screen=True, window_size=SIZE)
    scene = Scene(pl, model)
    pl.show(auto_close=False, interactive=False)
    pl.render()
    start = model.cage.vertices[handle].copy()
    radius = 0.05 * float(np.ptp(model.cage.vertices, axis=0).max())
    times = []
    model.begin_drag()
    for k in range(steps + 1):
        t0 = time.perf_counter()
        model.move_vertex(handle, _drag_path(start, k + 1, steps, radius))
        if k:
            times.append(time.perf_counter() - t0)
    model.end_drag()
    drawn = np.asarray(scene.painter.datasets["mesh"].points)
    error = float(np.abs(drawn - model.deformer.deform(model.moved_vertices)).max())
    if error > 1e-9:
        raise RuntimeError(f"the drawn mesh is {error:.2e} off the deformed one")
    scene.detach()
    pl.close()
    model.reset_moved()
    model.set_view(mesh_colouring="none")
    return times


def bench_drag_before(model, handle: int, steps: int) -> list[float]:
    """The straightforward step: every product afresh, the isolines re-contoured."""
    import pyvista as pv

    from hcvis.painters import slices3d

    field = model.field
    origin, top = slices3d.region_of_influence(field, handle)
    slices = slices3d.cut_slices(field, origin)
    weights = slices3d.slice_weights(field, np.asarray(slices.points, dtype=np.float64))
    slices.point_data["value"] = weights[:, handle]
    mesh = pv.wrap(model.mesh).copy()
    deformer = model.deformer
    vertices = model.cage.vertices.copy()
    start = vertices[handle].copy()
    radius = 0.05 * float(np.ptp(vertices, axis=0).max())
    values = list(top * np.arange(1, 11) / 11)
    times = []
    for k in range(steps + 1):
        t0 = time.perf_counter()
        vertices[handle] = _drag_path(start, k + 1, steps, radius)
        mesh.points = deformer.deform(vertices)
        slices.points = weights @ vertices
        slices.contour(isosurfaces=values, scalars="value")
        if k:
            times.append(time.perf_counter() - t0)
    return times


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--level", type=int, default=7)
    parser.add_argument("--field", help="a saved field of the character's cage (skips the compute)")
    parser.add_argument("--save-field", help="save the computed field here for the next run")
    parser.add_argument("--vertices", type=int, default=12, help="how many vertices to select")
    parser.add_argument("--steps", type=int, default=30, help="drag steps")
    args = parser.parse_args(argv)
    model = load_model(args)
    field = model.field
    vertices = vertices_to_select(field.n_vertices, args.vertices)
    print(f"character: {model.mesh.n_points} mesh vertices, {field.n_vertices} cage vertices, "
          f"level {field.level} ({' x '.join(str(int(d)) for d in field.grid.dimensions)} grid), "
          f"window {SIZE[0]} x {SIZE[1]}")
    print(os.popen("uptime").read().strip())
    before = bench_select_before(model, vertices)
    update, whole = bench_select(model, vertices)
    print(f"select, before (whole-grid region, cut, evaluated weights): {_ms(before)}")
    print(f"select (scene updated, before drawing):                     {_ms(update)}")
    print(f"select + draw:                                              {_ms(whole)}")
    print(f"  target {SELECT_TARGET_MS:.0f} ms: {'met' if statistics.median(update) * 1000 <= SELECT_TARGET_MS else 'NOT met'}; "
          f"{statistics.median(before) / statistics.median(update):.1f} x faster than before")
    handle = vertices[len(vertices) // 2]
    drag_before = bench_drag_before(model, handle, args.steps)
    drag = bench_drag(model, handle, args.steps, "none")
    drag_coloured = bench_drag(model, handle, args.steps, "area_ratio")
    print(f"drag step, before (every product afresh):                   {_ms(drag_before)}")
    print(f"drag step (before drawing):                                 {_ms(drag)}")
    print(f"drag step, mesh coloured by area ratio:                     {_ms(drag_coloured)}")
    print(f"  target {DRAG_TARGET_MS:.0f} ms: {'met' if statistics.median(drag) * 1000 <= DRAG_TARGET_MS else 'NOT met'}")
    print(os.popen("uptime").read().strip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
