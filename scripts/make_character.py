#!/usr/bin/env python
"""Make a character-like test mesh with separated limbs: ``data/3d/limbs_character.obj``.

The character is the smooth union of capsules and spheres (head, neck, torso, two arms
with hands, two legs with feet), standing upright along +y in an A-pose: the arms
leave the torso at about 20 degrees below the horizontal, the legs stand apart, so
every hand and foot is far (about 0.3 units or more) from every other part. Its
surface is the zero level set of that implicit function, contoured with VTK's flying
edges and decimated (VTK quadric decimation) to the triangle count asked for: one
closed, 2-manifold triangle surface of genus 0, about 2.2 units wide and 2 tall.

Nobody edits the mesh by hand; anyone can remake or change it. Other tests and
benchmarks may reuse :func:`character_mesh` (``benchmarks/bench_cage.py`` makes its
100,000-triangle mesh with it).

Usage::

    python scripts/make_character.py [--out data/3d/limbs_character.obj] [--triangles 12000]
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

# (start, end, radius) of each capsule; a sphere is a capsule with start == end.
# Symmetric parts are listed for the right side (x > 0) and mirrored.
_CENTRE_PARTS = [
    ((0.0, 0.95, 0.0), (0.0, 1.45, 0.0), 0.20),  # torso
    ((0.0, 1.50, 0.0), (0.0, 1.65, 0.0), 0.07),  # neck
    ((0.0, 1.82, 0.0), (0.0, 1.82, 0.0), 0.16),  # head
]
_SIDE_PARTS = [
    ((0.20, 1.45, 0.0), (0.58, 1.30, 0.0), 0.065),  # upper arm
    ((0.58, 1.30, 0.0), (0.92, 1.16, 0.0), 0.055),  # forearm
    ((1.02, 1.12, 0.0), (1.07, 1.10, 0.0), 0.075),  # hand
    ((0.11, 0.95, 0.0), (0.19, 0.50, 0.0), 0.085),  # thigh
    ((0.19, 0.50, 0.0), (0.25, 0.10, 0.0), 0.070),  # shin
    ((0.25, 0.06, 0.02), (0.27, 0.04, 0.16), 0.055),  # foot
]

#: Where the right hand (x > 0) is: the centre of its sphere-capsule.
RIGHT_HAND = np.array([1.045, 1.11, 0.0])
#: The left hand, mirrored.
LEFT_HAND = RIGHT_HAND * np.array([-1.0, 1.0, 1.0])


def _parts() -> list[tuple[np.ndarray, np.ndarray, float]]:
    parts = [(np.array(a), np.array(b), r) for a, b, r in _CENTRE_PARTS]
    mirror = np.array([-1.0, 1.0, 1.0])
    for a, b, r in _SIDE_PARTS:
        parts.append((np.array(a), np.array(b), r))
        parts.append((np.array(a) * mirror, np.array(b) * mirror, r))
    return parts


def _capsule_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray, r: float) -> np.ndarray:
    """(M,) signed distance from points (M, 3) to the capsule a-b of radius r."""
    d = b - a
    dd = float(d @ d)
    t = np.zeros(len(points)) if dd == 0 else np.clip((points - a) @ d / dd, 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * d), axis=1) - r


def signed_distance(points: np.ndarray, *, blend: float = 0.03) -> np.ndarray:
    """(M,) smooth-union signed distance of the character at points (M, 3)."""
    result = None
    for a, b, r in _parts():
        dist = _capsule_distance(points, a, b, r)
        if result is None:
            result = dist
            continue
        # polynomial smooth minimum (Quilez): joints blend over about ``blend``
        h = np.clip(0.5 + 0.5 * (dist - result) / blend, 0.0, 1.0)
        result = dist * (1 - h) + result * h - blend * h * (1 - h)
    return result


def character_mesh(*, triangles: int = 12_000, spacing: float | None = None):
    """The character as a closed triangle surface (:class:`pyvista.PolyData`).

    Parameters
    ----------
    triangles : int, keyword-only
        About how many triangles (the contour is decimated down to this count).
    spacing : float, optional, keyword-only
        Grid spacing of the contoured implicit function (default: fine enough for
        ``triangles``).
    """
    import pyvista as pv

    lower = np.array([-1.25, -0.1, -0.25])
    upper = np.array([1.25, 2.1, 0.35])
    if spacing is None:
        spacing = float(np.clip(2.2 / np.sqrt(max(triangles, 100)), 0.007, 0.03))
    dims = np.ceil((upper - lower) / spacing).astype(int) + 1
    grid = pv.ImageData(dimensions=dims, spacing=(spacing,) * 3, origin=lower)
    grid.point_data["sdf"] = signed_distance(np.asarray(grid.points))
    surface = grid.contour([0.0], scalars="sdf", method="flying_edges")
    surface = surface.connectivity("largest").extract_surface(algorithm=None)
    surface = _triangles_only(surface.triangulate().clean())
    if surface.n_cells > triangles:
        surface = surface.decimate(1.0 - triangles / surface.n_cells)
    surface = _triangles_only(surface.clean())
    surface.clear_data()
    return surface


def _triangles_only(surface):
    """The triangles of a surface (cleaning can leave degenerate lines and points)."""
    import pyvista as pv

    faces = np.asarray(surface.faces)
    if surface.is_all_triangles and surface.n_lines == 0 and surface.n_verts == 0:
        return surface
    tri = pv.PolyData(surface.points, faces=faces).triangulate()
    return pv.PolyData(tri.points, faces=tri.faces).clean()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=os.path.join("data", "3d", "limbs_character.obj"))
    parser.add_argument("--triangles", type=int, default=12_000)
    args = parser.parse_args(argv)
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from hcvis.io import write_mesh

    mesh = character_mesh(triangles=args.triangles)
    write_mesh(mesh, args.out)
    print(f"{args.out}: {mesh.n_points} vertices, {mesh.n_cells} triangles")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
