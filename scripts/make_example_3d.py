#!/usr/bin/env python
"""Make the 3D example in ``data/3d/``: pyvista's airplane inside a coarse cage.

The mesh is :func:`pyvista.examples.load_airplane` (shipped inside the pyvista package:
no download), a model nobody here made. The cage is made by this script, with no hand
editing, so anyone can remake or change it (:func:`planform_cage`): the airplane's
top-view outline (its triangles drawn into a coarse image, grown by 5 % of its size,
traced and simplified), extruded from below the mesh to above it. The wings, the
tail and the nose each get their own cage vertices, so dragging them bends the wings.

Written (atomically, through hcvis.io):

* ``data/3d/airplane_mesh.vtp`` — the mesh, centred at the origin, scaled to unit size;
* ``data/3d/airplane_cage.vtp`` — the cage (a closed triangle surface);
* ``data/3d/airplane_moved.csv`` — the cage with its wings bent up towards the tips
  (for ``hcvis deform`` / ``hcvis render --moved``);
* ``data/3d/airplane.json`` — a scene file tying them together (level 5).

Usage::

    python scripts/make_example_3d.py [--out data/3d] [--vertices 40]
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np


def airplane_mesh():
    """The airplane, centred at the origin, its longest side 2 units long."""
    from pyvista import examples

    mesh = examples.load_airplane().triangulate().clean()
    points = np.asarray(mesh.points, dtype=np.float64)
    lower, upper = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lower + upper)
    scale = 2.0 / float((upper - lower).max())
    mesh.points = (points - centre) * scale
    mesh.clear_data()
    return mesh


def _simplify(points, tolerance: float):
    """Douglas-Peucker simplification of a closed polyline (M, 2) (last != first)."""
    keep = np.zeros(len(points), dtype=bool)
    # split the loop at its two farthest-apart points, simplify both halves
    start = 0
    end = int(np.argmax(np.linalg.norm(points - points[0], axis=1)))
    stack = [(start, end), (end, len(points))]
    keep[start] = keep[end] = True
    while stack:
        a, b = stack.pop()
        idx = np.arange(a + 1, b)
        if idx.size == 0:
            continue
        p, q = points[a], points[b % len(points)]
        d = q - p
        rel = points[idx] - p
        length = np.hypot(*d)
        dist = np.abs(d[0] * rel[:, 1] - d[1] * rel[:, 0]) / length if length > 0 else np.hypot(rel[:, 0], rel[:, 1])
        k = int(np.argmax(dist))
        if dist[k] > tolerance:
            m = int(idx[k])
            keep[m] = True
            stack += [(a, m), (m, b)]
    return points[keep]


def planform_cage(mesh, *, cells: int = 48, grow: float = 0.05, tolerance: float = 1.2):
    """A prism cage around ``mesh``: its top-view outline, extruded over its height.

    The outline: the mesh's triangles drawn into a ``cells``-wide image of its top view,
    grown by ``grow`` (a fraction of the mesh's size), traced at the 0.5 level
    (contourpy, which matplotlib installs), simplified (Douglas-Peucker, ``tolerance``
    pixels) and checked to hold every mesh point. The caps are the outline polygon
    triangulated (ear clipping, VTK); the sides are quads split in two.
    """
    import contourpy
    import pyvista as pv
    from scipy import ndimage

    import hcvis
    from hcvis._engine.polygon import contains as polygon_contains

    points = np.asarray(mesh.points, dtype=np.float64)
    size = float(np.ptp(points, axis=0).max())
    tri = mesh.triangulate().regular_faces
    # points spread over every triangle, so thin parts (wings) fill their pixels
    u = np.linspace(0, 1, 7)
    a, b = np.meshgrid(u, u)
    keep = a + b <= 1
    bary = np.c_[1 - a[keep] - b[keep], a[keep], b[keep]]
    samples = np.einsum("kd,fdj->fkj", bary, points[tri][:, :, :2]).reshape(-1, 2)
    pixel = size / cells
    pad = int(np.ceil(grow * size / pixel)) + 3
    lower = samples.min(axis=0) - pad * pixel
    shape = np.ceil((samples.max(axis=0) + pad * pixel - lower) / pixel).astype(int) + 1
    image = np.zeros((shape[1], shape[0]), dtype=bool)  # rows: y, columns: x
    ij = np.floor((samples - lower) / pixel).astype(int)
    image[ij[:, 1], ij[:, 0]] = True
    image = ndimage.binary_fill_holes(image)
    radius = max(1, int(round(grow * size / pixel)))
    yy, xx = np.mgrid[-radius : radius + 1, -radius : radius + 1]
    image = ndimage.binary_dilation(image, structure=xx**2 + yy**2 <= radius**2)
    x = lower[0] + pixel * (np.arange(shape[0]) + 0.5)
    y = lower[1] + pixel * (np.arange(shape[1]) + 0.5)
    lines = contourpy.contour_generator(x, y, image.astype(np.float64)).lines(0.5)
    loop = max(lines, key=len)
    if np.allclose(loop[0], loop[-1]):
        loop = loop[:-1]
    outline = _simplify(np.asarray(loop, dtype=np.float64), tolerance * pixel)
    area = 0.5 * np.sum(outline[:, 0] * np.roll(outline[:, 1], -1) - np.roll(outline[:, 0], -1) * outline[:, 1])
    if area < 0:
        outline = outline[::-1]
    if not polygon_contains(hcvis.Cage(outline), points[:, :2]).all():
        raise RuntimeError("the outline does not hold the mesh: raise grow")
    n = len(outline)
    cap = pv.PolyData(np.c_[outline, np.zeros(n)], faces=np.r_[n, np.arange(n)]).triangulate()
    cap_tri = cap.regular_faces
    # every cap triangle counter-clockwise seen from above
    o = outline[cap_tri]
    ccw = (o[:, 1, 0] - o[:, 0, 0]) * (o[:, 2, 1] - o[:, 0, 1]) - (o[:, 2, 0] - o[:, 0, 0]) * (o[:, 1, 1] - o[:, 0, 1]) > 0
    cap_tri[~ccw] = cap_tri[~ccw][:, ::-1]
    margin = grow * size
    z0 = points[:, 2].min() - margin
    z1 = points[:, 2].max() + margin
    vertices = np.r_[np.c_[outline, np.full(n, z0)], np.c_[outline, np.full(n, z1)]]
    faces = [tuple(t[::-1]) for t in cap_tri] + [tuple(t + n) for t in cap_tri]
    for i in range(n):
        j = (i + 1) % n
        faces += [(i, j, j + n), (i, j + n, i + n)]
    return hcvis.Cage(vertices, faces)


def wing_axis(cage) -> int:
    """0 or 1: the horizontal axis along the wings (the cage's wider side)."""
    return int(np.argmax(np.ptp(cage.vertices[:, :2], axis=0)))


def moved_cage(cage):
    """Wings bent up towards their tips: a deformation that shows the mesh following."""
    v = np.array(cage.vertices, dtype=np.float64)
    along = v[:, wing_axis(cage)]
    reach = np.abs(along) / np.abs(along).max()
    moved = v.copy()
    tips = reach > 0.5
    moved[tips, 2] += 0.45 * (reach[tips] - 0.5)
    return moved


def tip_vertex(cage) -> int:
    """The top outer corner of a wing tip: a vertex whose field the slices show well."""
    v = cage.vertices
    along = v[:, wing_axis(cage)]
    return int(np.argmax(along + 0.5 * v[:, 2]))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "..", "data", "3d"))
    parser.add_argument("--cells", type=int, default=48,
                        help="resolution of the top-view image the outline is traced in")
    parser.add_argument("--level", type=int, default=5)
    args = parser.parse_args(argv)

    from hcvis import io

    os.makedirs(args.out, exist_ok=True)
    mesh = airplane_mesh()
    cage = planform_cage(mesh, cells=args.cells)
    moved = moved_cage(cage)
    mesh_path = os.path.join(args.out, "airplane_mesh.vtp")
    cage_path = os.path.join(args.out, "airplane_cage.vtp")
    moved_path = os.path.join(args.out, "airplane_moved.csv")
    scene_path = os.path.join(args.out, "airplane.json")
    io.write_mesh(mesh, mesh_path)
    io.write_cage(cage, cage_path)
    io.write_points(moved, moved_path)
    scene = io.SceneFile(
        cage=cage,
        moved_vertices=moved,
        mesh=mesh,
        mesh_path="airplane_mesh.vtp",
        level=args.level,
        selected_vertex=tip_vertex(cage),
        isolines=8,
        show_edges=False,
        extra={"view": {"up": "z"}},  # the airplane's file is Z-up: seen from the front
    )
    io.write_scene(scene_path, scene)
    print(
        f"airplane: mesh {mesh.n_points} points, cage {cage.n_vertices} vertices / "
        f"{len(cage.faces)} triangles -> {os.path.normpath(args.out)}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
