"""Cages shared by the tests: 2D ones as plain arrays (each test makes its own Cage),
3D ones as hcvis.Cage objects."""

from __future__ import annotations

import numpy as np


def star(n_tips: int = 16, inner: float = 0.45) -> np.ndarray:
    """(2 n_tips, 2): a star-shaped concave polygon, counter-clockwise."""
    n = 2 * n_tips
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    radius = np.where(np.arange(n) % 2 == 0, 1.0, inner)
    return np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)


def trefoil(n: int = 48, amplitude: float = 0.2) -> np.ndarray:
    """(n, 2): a smooth concave (three-lobed) polygon with shallow reflex angles."""
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    radius = 1 + amplitude * np.cos(3 * angle)
    return np.stack([radius * np.cos(angle), 0.8 * radius * np.sin(angle)], axis=1)


def horseshoe(gap: float = 0.1, n_arc: int = 12) -> np.ndarray:
    """A U: two arms of width ~0.95 separated by a slot ``gap`` wide, 2 tall.

    Vertex 0 is the tip of the left arm, (-1, 2); the right arm's tip is (1, 2).
    """
    outer_angle = np.linspace(np.pi, 2 * np.pi, n_arc)
    outer = np.stack([np.cos(outer_angle), np.sin(outer_angle)], axis=1)
    inner_angle = np.linspace(2 * np.pi, np.pi, n_arc)[1:-1]
    r = gap / 2
    inner = np.stack([r * np.cos(inner_angle), r * np.sin(inner_angle)], axis=1)
    return np.array(
        [[-1.0, 2.0], *outer, [1.0, 2.0], [r, 2.0], [r, 0.0], *inner, [-r, 0.0], [-r, 2.0]]
    )


def points_near_edges(vertices: np.ndarray, per_edge: int, offset: float, rng) -> np.ndarray:
    """Points at distance ``offset`` from the polygon's edges, on both sides."""
    a = vertices
    b = np.roll(vertices, -1, axis=0)
    s = rng.random((len(a), per_edge))
    p = a[:, None] + s[..., None] * (b - a)[:, None]
    d = b - a
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1)[:, None]
    side = rng.choice([-1.0, 1.0], size=(len(a), per_edge))
    p = p + (side * offset)[..., None] * normal[:, None]
    return p.reshape(-1, 2)


# -- 3D cages (hcvis.Cage objects) ------------------------------------------------------
#: A tetrahedron with outward faces: its coordinates are barycentric.
TET_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
TET_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def icosphere(nsub: int = 1):
    """A :class:`hcvis.Cage`: pyvista's icosphere of radius 1 (42 vertices at ``nsub=1``)."""
    import pyvista as pv

    from hcvis import Cage

    s = pv.Icosphere(nsub=nsub)
    return Cage(s.points, s.regular_faces)


def l_prism():
    """A :class:`hcvis.Cage`: an L-shaped prism with round coordinates, 0 <= z <= 1 (grid
    nodes lie on its faces, edges and vertices)."""
    from hcvis import Cage

    poly = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=float)
    n = len(poly)
    v = np.r_[np.c_[poly, np.zeros(n)], np.c_[poly, np.ones(n)]]
    fan = [(3, 4, 5), (3, 5, 0), (3, 0, 1), (3, 1, 2)]
    faces = [(a, c, b) for a, b, c in fan] + [(a + n, b + n, c + n) for a, b, c in fan]
    for i in range(n):
        j = (i + 1) % n
        faces += [(i, j, j + n), (i, j + n, i + n)]
    return Cage(v, faces)


def dented_cube():
    """A :class:`hcvis.Cage`: a subdivided cube with its top centre pushed in, rotated and
    shifted into general position."""
    import pyvista as pv

    from hcvis import Cage

    box = pv.Cube(x_length=2, y_length=2, z_length=2).triangulate().subdivide(1).clean()
    v = np.asarray(box.points).copy()
    top = np.flatnonzero(np.all(np.isclose(v, [0, 0, 1]), axis=1))[0]
    v[top] = [0, 0, 0.2]
    rot = pv.transformations.axis_angle_rotation([1, 2, 3], 25)[:3, :3]
    return Cage(v @ rot.T + [0.3, -0.2, 0.1], box.regular_faces)


def inside_points(cage, count: int, seed: int = 0) -> np.ndarray:
    """(count, 3) float (or fewer): uniform random points inside a 3D ``cage``."""
    from hcvis._engine.surface import contains

    rng = np.random.default_rng(seed)
    lower, upper = cage.bounds
    pts = rng.uniform(lower, upper, size=(count * 4, 3))
    return pts[contains(cage, pts)][:count]


def near_cage(cage, spacing: float, count: int, seed: int = 1, *,
              with_vertices: bool = False) -> np.ndarray:
    """(2 count, 3) float: random points on a 3D ``cage``'s faces and as many up to
    ``spacing`` inside them (and the cage's vertices after them ``with_vertices``)."""
    rng = np.random.default_rng(seed)
    v, f = cage.vertices, cage.faces
    face = rng.integers(0, len(f), size=count)
    bary = rng.dirichlet([1, 1, 1], size=count)
    on = np.einsum("kd,kdj->kj", bary, v[f[face]])
    normal = np.cross(v[f[face, 1]] - v[f[face, 0]], v[f[face, 2]] - v[f[face, 0]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    depth = rng.uniform(0, spacing, size=count)
    points = [on - depth[:, None] * normal, on]
    return np.concatenate(points + [v] if with_vertices else points)
