"""Built-in 2D examples, made by code (so ``hcvis demo`` and the tests need no file).

>>> import hcvis.examples
>>> hcvis.examples.names()
['figure', 'horseshoe', 'simple']
>>> example = hcvis.examples.load("figure")
>>> example.cage.n_vertices
34

Each example is a cage and a mesh strictly inside it. The mesh is a
:class:`pyvista.PolyData` in the ``z = 0`` plane whose first ``n_outline`` points are a
closed polygon (one closed polyline cell, in order), followed by interior points; its
faces triangulate the inside of that polygon (a "fill", for drawing a deformed shape
and for deforming many points at once). ``scripts/make_examples.py`` writes them to
``data/`` as ``NAME_cage.csv``, ``NAME_mesh.vtp``, ``NAME_outline.csv`` and ``NAME.json``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
from numpy.typing import NDArray

from .cage import Cage
from .errors import HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = ["Example", "names", "load", "DEFAULT"]

#: The example ``hcvis demo`` opens.
DEFAULT = "figure"


@dataclass(frozen=True)
class Example:
    """A built-in example.

    Attributes
    ----------
    name : str
    cage : Cage
    mesh : pyvista.PolyData
        ``z = 0``; points ``[0, n_outline)`` form the closed outline polygon (the
        polyline cell), the rest are interior points of the triangle fill.
    outline : (K, 2) float
        The outline polygon (the mesh's first ``K = n_outline`` points).
    description : str
    moved_vertices : (N, 2) float
        A sample pose: the cage with some vertices moved (for demos and tests).
    """

    name: str
    cage: Cage
    mesh: "pv.PolyData"
    outline: NDArray[np.float64]
    description: str
    moved_vertices: NDArray[np.float64]

    @property
    def n_outline(self) -> int:
        return int(len(self.outline))


# ---------------------------------------------------------------------------------------
# the shapes
# ---------------------------------------------------------------------------------------
def _figure_cage() -> NDArray[np.float64]:
    """A character (head, arms out, legs apart): 34 vertices, symmetric about x = 0."""
    right = np.array(
        [
            [0.30, 2.92],   # head
            [0.42, 2.64],
            [0.32, 2.38],
            [0.16, 2.26],   # neck
            [0.62, 2.16],   # shoulder
            [1.40, 2.02],   # arm, upper side
            [1.68, 1.98],   # hand
            [1.70, 1.72],
            [1.38, 1.74],   # arm, lower side
            [0.58, 1.80],   # armpit
            [0.46, 1.12],   # waist
            [0.58, 0.86],   # hip
            [0.62, -0.20],  # leg, outer side
            [0.66, -0.34],  # foot
            [0.14, -0.34],
            [0.14, 0.56],   # leg, inner side
        ]
    )
    top = np.array([[0.0, 3.02]])
    crotch = np.array([[0.0, 0.70]])
    left = right * [-1.0, 1.0]  # head to inner leg, on the left
    # counter-clockwise: top, down the left side, crotch, up the right side
    return np.vstack([top, left, crotch, right[::-1]])


def _horseshoe_cage() -> NDArray[np.float64]:
    """A ring sector with a narrow gap at the bottom: the arm tips are close in a
    straight line but far apart inside the shape. 26 vertices."""
    gap = np.deg2rad(24.0)
    start, stop = -np.pi / 2 + gap / 2, 3 * np.pi / 2 - gap / 2
    angles = np.linspace(start, stop, 13)
    outer = 1.0 * np.column_stack([np.cos(angles), np.sin(angles)])
    inner = 0.52 * np.column_stack([np.cos(angles[::-1]), np.sin(angles[::-1])])
    return np.vstack([outer, inner])


def _simple_cage() -> NDArray[np.float64]:
    """A regular pentagon of radius 1."""
    angles = np.pi / 2 + 2 * np.pi * np.arange(5) / 5
    return np.column_stack([np.cos(angles), np.sin(angles)])


def _figure_pose(cage: NDArray[np.float64]) -> NDArray[np.float64]:
    """Raise the figure's right arm (vertices right of the shoulder) by 35 degrees."""
    moved = cage.copy()
    shoulder = np.array([0.62, 1.98])
    arm = cage[:, 0] > 0.9
    angle = np.deg2rad(35.0)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    moved[arm] = (cage[arm] - shoulder) @ rotation.T + shoulder
    return moved


def _horseshoe_pose(cage: NDArray[np.float64]) -> NDArray[np.float64]:
    """Pull the right arm's tip (vertices 0 and 25) down and out."""
    moved = cage.copy()
    moved[[0, len(cage) - 1]] += [0.35, -0.25]
    return moved


def _simple_pose(cage: NDArray[np.float64]) -> NDArray[np.float64]:
    """Lift the top vertex and push it right."""
    moved = cage.copy()
    moved[0] += [0.4, 0.3]
    return moved


def _horseshoe_outline() -> NDArray[np.float64]:
    gap = np.deg2rad(24.0)
    # an arc keeps a margin of 0.05 from the cage's straight chords and tips
    start, stop = -np.pi / 2 + gap / 2 + 0.09, 3 * np.pi / 2 - gap / 2 - 0.09
    angles = np.linspace(start, stop, 160)
    outer = 0.93 * np.column_stack([np.cos(angles), np.sin(angles)])
    inner = 0.60 * np.column_stack([np.cos(angles[::-1]), np.sin(angles[::-1])])
    return np.vstack([outer, inner])


def _simple_outline() -> NDArray[np.float64]:
    angles = np.linspace(0.0, 2 * np.pi, 120, endpoint=False)
    radius = 0.55 + 0.1 * np.cos(3 * angles)
    return np.column_stack([radius * np.cos(angles), 0.05 + radius * np.sin(angles)])


def _figure_outline(cage: NDArray[np.float64]) -> NDArray[np.float64]:
    """A smooth silhouette inside the figure cage: the cage rounded off and pulled in."""
    return _inset_smooth(cage, inset=0.07, rounds=3, samples=2)


# ---------------------------------------------------------------------------------------
# geometry helpers
# ---------------------------------------------------------------------------------------
def _chaikin(points: NDArray[np.float64], rounds: int) -> NDArray[np.float64]:
    p = points
    for _ in range(rounds):
        q = np.roll(p, -1, axis=0)
        p = np.stack([0.75 * p + 0.25 * q, 0.25 * p + 0.75 * q], axis=1).reshape(-1, 2)
    return p


def _inset_smooth(
    cage: NDArray[np.float64], *, inset: float, rounds: int, samples: int
) -> NDArray[np.float64]:
    """Offset the cage ``inset`` inward (mitred corners), then round it off (Chaikin).

    ``samples`` points per edge before rounding keep long edges straight.
    """
    inner = _miter_inset(cage, inset)
    nxt = np.roll(inner, -1, axis=0)
    t = np.arange(samples) / samples
    dense = inner[:, None, :] * (1 - t)[None, :, None] + nxt[:, None, :] * t[None, :, None]
    return _chaikin(dense.reshape(-1, 2), rounds)


def _miter_inset(polygon: NDArray[np.float64], inset: float) -> NDArray[np.float64]:
    """Every vertex moved so that each edge shifts ``inset`` into the polygon."""
    sign = 1.0 if _signed_area(polygon) > 0 else -1.0
    prev = np.roll(polygon, 1, axis=0)
    nxt = np.roll(polygon, -1, axis=0)

    def inward(d: NDArray[np.float64]) -> NDArray[np.float64]:
        n = sign * np.column_stack([-d[:, 1], d[:, 0]])
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    n_in = inward(polygon - prev)    # normal of the edge arriving at each vertex
    n_out = inward(nxt - polygon)    # normal of the edge leaving it
    bisector = n_in + n_out
    bisector /= np.linalg.norm(bisector, axis=1, keepdims=True)
    cos_half = np.einsum("kd,kd->k", bisector, n_out)
    return polygon + (inset / cos_half)[:, None] * bisector


def _signed_area(p: NDArray[np.float64]) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def distance_to_polygon(polygon: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.float64]:
    """(M,) float: distance from each point to the closed polygon's edges."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    ab = b - a
    t = np.clip(
        np.einsum("mkd,kd->mk", points[:, None, :] - a[None], ab) / np.einsum("kd,kd->k", ab, ab),
        0,
        1,
    )
    nearest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - nearest, axis=2).min(axis=1)


def _fill(outline: NDArray[np.float64], *, spacing: float) -> "pv.PolyData":
    """Triangulate the inside of ``outline`` with interior points about ``spacing`` apart.

    Points ``[0, K)`` of the result are the outline, in order, joined by one closed
    polyline; the triangles are a constrained Delaunay triangulation.
    """
    import pyvista as pv

    from ._engine.polygon import contains

    k = len(outline)
    lower, upper = outline.min(axis=0), outline.max(axis=0)
    xs = np.arange(lower[0] + spacing / 2, upper[0], spacing)
    ys = np.arange(lower[1] + spacing / 2, upper[1], spacing * np.sqrt(3) / 2)
    gx, gy = np.meshgrid(xs, ys)
    gx = gx + (np.arange(len(ys))[:, None] % 2) * spacing / 2  # hexagonal rows
    candidates = np.column_stack([gx.ravel(), gy.ravel()])
    outline_cage = Cage(outline)
    inside = contains(outline_cage, candidates)
    candidates = candidates[inside]
    candidates = candidates[distance_to_polygon(outline, candidates) > 0.45 * spacing]
    points = np.vstack([outline, candidates])
    points3 = np.column_stack([points, np.zeros(len(points))])
    cloud = pv.PolyData(points3)
    edges = np.column_stack([np.full(k, 2), np.arange(k), (np.arange(k) + 1) % k]).ravel()
    boundary = pv.PolyData(points3[:k], lines=edges)
    tri = cloud.delaunay_2d(edge_source=boundary)
    faces = np.asarray(tri.faces).reshape(-1, 4)
    # keep triangles whose centroid is inside the outline (delaunay_2d keeps the inside
    # of the edge source, but be sure) and whose points are ours, in our order
    centroids = points[faces[:, 1:]].mean(axis=1)
    keep = contains(outline_cage, centroids)
    tri_faces = faces[keep]
    if not np.array_equal(np.asarray(tri.points), points3):
        raise RuntimeError("delaunay_2d reordered the points")  # pragma: no cover
    lines = np.concatenate([[k + 1], np.arange(k), [0]]).astype(np.int64)
    return pv.PolyData(points3, faces=tri_faces.ravel(), lines=lines)


# ---------------------------------------------------------------------------------------
# public
# ---------------------------------------------------------------------------------------
_DESCRIPTIONS = {
    "figure": "a character silhouette with a head, arms and legs (34-vertex cage)",
    "horseshoe": "a strongly concave horseshoe whose arm tips nearly touch: shows that "
    "influence travels inside the shape (26-vertex cage)",
    "simple": "a regular pentagon with a rounded shape inside (5-vertex cage)",
}

_MAKERS: dict[str, Callable[[], tuple[NDArray[np.float64], NDArray[np.float64], float]]] = {
    "figure": lambda: (_figure_cage(), _figure_outline(_figure_cage()), 0.07),
    "horseshoe": lambda: (_horseshoe_cage(), _horseshoe_outline(), 0.05),
    "simple": lambda: (_simple_cage(), _simple_outline(), 0.06),
}
_POSES = {"figure": _figure_pose, "horseshoe": _horseshoe_pose, "simple": _simple_pose}


def names() -> list[str]:
    """The names of the built-in examples, the default (``"figure"``) first."""
    return list(_MAKERS)


def load(name: str = DEFAULT) -> Example:
    """Make the example called ``name``.

    Raises
    ------
    hcvis.HcvisInputError
        If there is no such example (the message lists the names).
    """
    if name not in _MAKERS:
        raise HcvisInputError(f"no example called {name!r}: choose one of {', '.join(names())}")
    import pyvista as pv

    cage_vertices, outline, points, faces, lines, moved = _made(name)
    mesh = pv.PolyData(points.copy(), faces=faces.copy(), lines=lines.copy())
    return Example(
        name=name,
        cage=Cage(cage_vertices),
        mesh=mesh,
        outline=outline.copy(),
        description=_DESCRIPTIONS[name],
        moved_vertices=moved.copy(),
    )


@functools.lru_cache(maxsize=None)
def _made(name: str) -> tuple[NDArray[Any], ...]:
    """The arrays of an example, made once per process (the triangulation takes a while);
    :func:`load` builds fresh objects from them so callers may change what they get."""
    cage_vertices, outline, spacing = _MAKERS[name]()
    cage = Cage(cage_vertices)
    mesh = _fill(outline, spacing=spacing)
    moved = _POSES[name](np.array(cage.vertices))
    arrays = (
        np.array(cage.vertices),
        np.array(outline),
        np.array(mesh.points),
        np.array(mesh.faces),
        np.array(mesh.lines),
        moved,
    )
    for a in arrays:
        a.setflags(write=False)
    return arrays
