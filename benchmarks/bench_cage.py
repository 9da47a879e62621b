"""Automatic cages (hcvis.make_cage): speed targets and the choice of 3D simplifier.

Run:  python benchmarks/bench_cage.py            (a few minutes on 2 cores)
      python benchmarks/bench_cage.py --quick    (one repeat, no simplifier table)

Targets (issue 12.4):

* a 100,000-triangle mesh gets a 200-vertex cage in at most 5 s: the character of
  ``scripts/make_character.py`` contoured finely and decimated to 100,000 triangles
  (50,002 vertices);
* a 2D mesh of 10,000 points in at most 0.5 s: 10,000 points scattered over the
  figure's triangles (``data/figure_mesh.vtp``), and the same count along its outline
  (a polyline).

Times are wall-clock medians (and the median CPU time of the process, which leaves out
waiting for a core on a loaded machine) of several calls, with the load average
printed beside them. The baseline, in the same run, is each 3D simplifier the module
can use, on the same offset surface and the same checks (``simplifiers=(name,)``):
whether one attempt at 200 vertices gives a valid enclosing cage, its smallest
angle, its tightness, and its time. That table is what chose ACVD first and VTK's quadric
decimation second (hcvis.autocage.SIMPLIFIERS).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "scripts"))


def load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def timed(fn, repeats: int):
    walls, cpus, result = [], [], None
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        result = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return float(np.median(walls)), float(np.median(cpus)), result


def figure_points(n: int, seed: int = 0) -> np.ndarray:
    """(n, 2) points scattered uniformly over the figure's triangles."""
    import pyvista as pv

    mesh = pv.read(os.path.join(ROOT, "data", "figure_mesh.vtp"))
    tri = np.asarray(mesh.faces).reshape(-1, 4)[:, 1:]
    p = np.asarray(mesh.points)[:, :2]
    a, b, c = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    area = 0.5 * np.abs(np.cross(b - a, c - a))
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(tri), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    return a[pick] + u[:, None] * (b - a)[pick] + v[:, None] * (c - a)[pick]


def figure_outline(n: int) -> np.ndarray:
    """(n, 2) points along the figure's outline, evenly spaced (a closed polyline)."""
    from hcvis.io import read_points

    outline = read_points(os.path.join(ROOT, "data", "figure_outline.csv"))
    closed = np.vstack([outline, outline[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    s = np.r_[0, np.cumsum(seg)]
    t = np.linspace(0, s[-1], n, endpoint=False)
    return np.column_stack([np.interp(t, s, closed[:, 0]), np.interp(t, s, closed[:, 1])])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    import hcvis
    from hcvis.autocage import cage_quality, make_cage
    from hcvis.io import polygon_mesh
    from make_character import character_mesh

    repeats = 1 if args.quick else 5
    print(f"hcvis {hcvis.__version__}; {os.cpu_count()} cores; {load()}")

    # ---- 2D ------------------------------------------------------------------------
    scattered = figure_points(10_000)
    outline = polygon_mesh(figure_outline(10_000))
    make_cage(scattered, n_vertices=40)  # warm up imports
    for name, mesh in (("10,000 scattered points", scattered), ("10,000-point polyline", outline)):
        wall, cpu, cage = timed(lambda: make_cage(mesh, n_vertices=40), repeats)
        q = cage_quality(cage, mesh)
        print(f"2D {name:24s} -> {cage.n_vertices:3d} vertices: median {wall:.3f} s wall, "
              f"{cpu:.3f} s CPU (target 0.5 s; {load()})")
        print(f"   {q.summary()}")

    # ---- 3D ------------------------------------------------------------------------
    start = time.perf_counter()
    mesh = character_mesh(triangles=100_000)
    print(f"3D mesh: the character, {mesh.n_cells} triangles, {mesh.n_points} vertices "
          f"(made in {time.perf_counter() - start:.1f} s, not timed below)")
    wall, cpu, cage = timed(lambda: make_cage(mesh, n_vertices=200), max(1, repeats - 2))
    q = cage_quality(cage, mesh)
    print(f"3D 100,000 triangles -> {cage.n_vertices} vertices: median {wall:.2f} s wall, "
          f"{cpu:.2f} s CPU (target 5 s; {load()})")
    print(f"   {q.summary()}")
    if args.quick:
        return 0

    # ---- the simplifiers, same surface, same checks ---------------------------------
    print(f"3D simplifiers on the same mesh, 200 vertices asked ({load()}):")
    print(f"   {'simplifier':10s} {'result':>30s} {'wall s':>7s} {'angle':>7s} {'mean':>6s} {'max':>6s}")
    for name in ("acvd", "quadric", "fast", "pro"):
        start = time.perf_counter()
        try:
            cage = make_cage(mesh, n_vertices=200, simplifiers=(name,), find_smallest=False)
        except hcvis.CageError as exc:
            seconds = time.perf_counter() - start
            why = str(exc).split("(", 1)[-1].split(":", 1)[-1].strip()[:60]
            print(f"   {name:10s} {'no valid cage':>30s} {seconds:7.2f}   ({why})")
            continue
        seconds = time.perf_counter() - start
        q = cage_quality(cage, mesh)
        print(f"   {name:10s} {f'valid, {cage.n_vertices} vertices':>30s} {seconds:7.2f} "
              f"{q.min_angle:6.1f}° {q.mean_distance:6.3f} {q.max_distance:6.3f}")
    print(f"done; {load()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
