#!/usr/bin/env python
"""Make the 3D example in ``data/3d/``: pyvista's airplane inside a coarse cage.

The mesh is :func:`pyvista.examples.load_airplane` (shipped inside the pyvista package:
no download), a model nobody here made. The cage is made by this script, with no hand
editing, so anyone can remake or change it (:func:`planform_cage`): the airplane's
top-view outline as a star-shaped polygon of ``--sides`` vertices around its centre,
grown until every mesh point is inside with a margin, extruded from below the mesh to
above it (50 vertices with the default 24 sides). The wings and the tail each get
their own cage vertices, so dragging them bends the wings.

Written (atomically, through hcvis.io):

* ``data/3d/airplane_mesh.vtp`` — the mesh, centred at the origin, scaled to unit size;
* ``data/3d/airplane_cage.vtp`` — the cage (a closed triangle surface);
* ``data/3d/airplane_moved.csv`` — the cage with its wing-tip vertices raised and the
  nose lowered (for ``hcvis deform`` / ``hcvis render --moved``);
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


def planform_cage(mesh, *, sides: int = 24, margin: float = 0.04):
    """A prism cage around ``mesh``: its top-view outline, extruded over its height.

    The outline is a star-shaped polygon around the mesh's centre: ``sides`` directions,
    each vertex as far out as the farthest mesh point within the neighbouring directions,
    then pushed out (vertex by vertex) until every point is inside with ``margin`` (of
    the mesh's size) to spare. Extruded from below the mesh to above it, with a centre
    vertex on each cap so the caps fan into triangles.
    """
    import hcvis
    from hcvis._polygon import contains as polygon_contains

    points = np.asarray(mesh.points, dtype=np.float64)
    size = float(np.ptp(points, axis=0).max())
    xy = points[:, :2]
    angle = np.arctan2(xy[:, 1], xy[:, 0])
    radius = np.hypot(xy[:, 0], xy[:, 1])
    directions = np.linspace(-np.pi, np.pi, sides, endpoint=False)
    half_window = 0.6 * np.pi / sides
    r = np.empty(sides)
    for k, theta in enumerate(directions):
        near = np.abs((angle - theta + np.pi) % (2 * np.pi) - np.pi) <= half_window
        r[k] = radius[near].max() if near.any() else 0.1 * size
    r = r + margin * size
    outline = np.c_[r * np.cos(directions), r * np.sin(directions)]
    grown = xy * (1.0 + margin) + margin * size * xy / np.maximum(radius, 1e-12)[:, None] * 0.5
    for _ in range(100):
        inside = polygon_contains(hcvis.Cage(outline), grown)
        if inside.all():
            break
        # push out the two outline vertices around each point still outside
        k = np.floor((angle[~inside] + np.pi) / (2 * np.pi / sides)).astype(int) % sides
        bump = np.zeros(sides, dtype=bool)
        bump[k] = True
        bump[(k + 1) % sides] = True
        outline[bump] *= 1.02
    else:  # pragma: no cover - the loop always ends for a bounded mesh
        raise RuntimeError("could not grow the outline around the mesh")
    z0 = points[:, 2].min() - margin * size
    z1 = points[:, 2].max() + margin * size
    n = sides
    vertices = np.r_[
        np.c_[outline, np.full(n, z0)],
        np.c_[outline, np.full(n, z1)],
        [[0.0, 0.0, z0], [0.0, 0.0, z1]],
    ]
    bottom, top = 2 * n, 2 * n + 1
    faces = []
    for i in range(n):
        j = (i + 1) % n
        faces += [(i, j, j + n), (i, j + n, i + n), (top, i + n, j + n), (bottom, j, i)]
    return hcvis.Cage(vertices, faces)


def moved_cage(cage):
    """Wing tips up and the nose down: a deformation that shows the mesh following."""
    v = np.array(cage.vertices, dtype=np.float64)
    reach = np.abs(v[:, 1]) / np.abs(v[:, 1]).max()
    moved = v.copy()
    tips = reach > 0.55
    moved[tips, 2] += 0.3 * reach[tips]  # wings bend up towards their tips
    nose = v[:, 0] > 0.8 * v[:, 0].max()
    moved[nose, 2] -= 0.15
    return moved


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "..", "data", "3d"))
    parser.add_argument("--sides", type=int, default=24,
                        help="vertices of the top-view outline (the cage has 2 * sides + 2)")
    parser.add_argument("--level", type=int, default=5)
    args = parser.parse_args(argv)

    from hcvis import io

    os.makedirs(args.out, exist_ok=True)
    mesh = airplane_mesh()
    cage = planform_cage(mesh, sides=args.sides)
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
        selected_vertex=int(np.argmax(np.abs(cage.vertices[:, 0]) + np.abs(cage.vertices[:, 1]))),
        isolines=8,
        show_edges=False,
    )
    io.write_scene(scene_path, scene)
    print(
        f"airplane: mesh {mesh.n_points} points, cage {cage.n_vertices} vertices / "
        f"{len(cage.faces)} triangles -> {os.path.normpath(args.out)}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
