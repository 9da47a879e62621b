"""Reading a 1,000,000-vertex OBJ: hcvis.io.read_mesh against today's reader (VTK's).

Run:  python benchmarks/bench_io.py            (a few minutes on a busy 2-core machine)
      python benchmarks/bench_io.py --quick    (100,000 vertices, 3 rounds)

Files (written once into benchmarks/results/obj_cache/, not kept in git):

* ``full``: a 1000 x 1000 vertex grid as Blender writes it: ``v``, ``vt``, ``vn`` (one
  each per vertex), 1,996,002 triangles ``f v/vt/vn``; 202 MB.
* ``plain``: the same vertices and triangles, ``v`` and ``f v`` only; 77 MB.

Readers, each timed on the same file, interleaved round by round so that a shared
machine's load hits both alike (wall-clock median and CPU-time median):

* baseline: ``pyvista.read`` (VTK's ``vtkOBJReader``), which ``hcvis.io.read_mesh``
  called before (hcvis f341007). It gives one point per face corner when the file
  has ``vt``/``vn`` (6 million here, instead of 1 million);
* hcvis: ``hcvis.io.read_mesh`` (``hcvis/_obj.py``): the file's 1,000,000 vertices
  and the records kept for writing back.

Target (issue #10.5): reading a 1,000,000-vertex OBJ takes at most 3 s.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))  # this checkout's hcvis


def write_grid_obj(path: str, n: int, *, full: bool) -> None:
    """An n x n vertex grid OBJ (2 (n-1)^2 triangles); with vt and vn when ``full``."""
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    x, y = i.ravel() / n, j.ravel() / n
    z = 0.1 * np.sin(7 * x) * np.cos(5 * y)
    index = (i * n + j)[:-1, :-1].ravel() + 1
    a, b, c, d = index, index + n, index + n + 1, index + 1
    triangles = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    tmp = path + ".part"
    with open(tmp, "w") as fh:
        fh.write("# Blender 4.1.1\n# www.blender.org\nmtllib grid.mtl\no Grid\n")
        np.savetxt(fh, np.column_stack([x, y, z]), fmt="v %.6f %.6f %.6f")
        if full:
            np.savetxt(fh, np.column_stack([x, y]), fmt="vt %.6f %.6f")
            np.savetxt(fh, np.column_stack([0 * x, 0 * x, 1 + 0 * x]), fmt="vn %.4f %.4f %.4f")
        fh.write("s 0\nusemtl Material\n")
        if full:
            np.savetxt(fh, np.repeat(triangles, 3, axis=1), fmt="f %d/%d/%d %d/%d/%d %d/%d/%d")
        else:
            np.savetxt(fh, triangles, fmt="f %d %d %d")
    os.replace(tmp, path)


def timed(function):
    wall, cpu = time.perf_counter(), time.process_time()
    result = function()
    return time.perf_counter() - wall, time.process_time() - cpu, result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--rounds", type=int, default=None)
    args = parser.parse_args()
    import pyvista as pv

    from hcvis import io

    n = 316 if args.quick else 1000
    rounds = args.rounds or (3 if args.quick else 5)
    cache = os.path.join(HERE, "results", "obj_cache")
    os.makedirs(cache, exist_ok=True)
    print(f"load average before: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} "
          f"{os.getloadavg()[2]:.2f} (2 cores)")
    for kind in ("plain", "full"):
        path = os.path.join(cache, f"grid_{n}_{kind}.obj")
        if not os.path.exists(path):
            write_grid_obj(path, n, full=kind == "full")
        size = os.path.getsize(path) / 1e6
        readers = {"baseline pv.read": lambda: pv.read(path), "hcvis read_mesh": lambda: io.read_mesh(path)}
        times = {name: ([], []) for name in readers}
        points = {}
        for _ in range(rounds):
            for name, reader in readers.items():
                wall, cpu, mesh = timed(reader)
                times[name][0].append(wall)
                times[name][1].append(cpu)
                points[name] = (mesh.n_points, mesh.n_cells)
                del mesh
        print(f"\n{kind}: {n * n:,} v records, {size:.0f} MB; median of {rounds} rounds")
        base = statistics.median(times["baseline pv.read"][0])
        for name, (walls, cpus) in times.items():
            wall = statistics.median(walls)
            print(f"  {name:18s} wall {wall:6.2f} s  cpu {statistics.median(cpus):6.2f} s  "
                  f"({base / wall:4.2f}x baseline)  -> {points[name][0]:,} points, "
                  f"{points[name][1]:,} cells")
    print(f"\nload average after: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} "
          f"{os.getloadavg()[2]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
