"""Automatic cages: an enclosing cage around any mesh or point set, in 2D and 3D.

The route (the same in 2D and 3D, on one voxel grid):

1. **occupancy**: the mesh's points, and samples of its edges or triangles no farther
   apart than half a cell, mark the cells they fall in;
2. **dilate, fill and close**: the Euclidean distance to the marked cells
   (:func:`scipy.ndimage.distance_transform_edt`) grows the occupancy by
   ``offset + closing``; holes are filled (the inside of a closed surface, voids);
   a second distance transform shrinks it back by ``closing`` (a morphological closing
   that bridges slits narrower than ``2 (offset + closing)``, so that limbs further
   apart than that keep their own sleeves);
3. **iso-surface** of that signed distance at zero: VTK's flying edges in 3D, VTK's
   contour filter in 2D (a closed polyline);
4. **simplification** to ``n_vertices``: VTK's polyline decimation in 2D; in 3D the
   library chosen by ``benchmarks/bench_cage.py`` (see :data:`SIMPLIFIERS`);
5. **inflation**: wherever the simplified cage cuts into the margin around the mesh,
   the vertices of the nearest cage edge or triangle are moved outward along their
   normals until every point is inside with at least the margin;
6. **checks**: :class:`hcvis.Cage` (simple polygon; closed, manifold, oriented,
   non-self-intersecting surface) and a final exact containment test with hcvis's own
   inside test (:mod:`hcvis._engine.polygon` / :mod:`hcvis._engine.surface`) and exact distances.

Where ``n_vertices`` is too few for a valid cage, :class:`CageTooSmallError` names the
smallest vertex count that worked.

The stages live in their own modules: :mod:`hcvis._autocage.voxels` (steps 1-3),
:mod:`hcvis._autocage.simplify` (step 4) and :mod:`hcvis._autocage.fit` (steps 5-6 and
:func:`cage_quality`); this module holds :func:`make_cage`, which runs them and tries
vertex counts.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._autocage.fit import CageQuality, cage_quality, inflate
from ._autocage.simplify import simplify_polygon, simplify_surface
from ._autocage.voxels import contour_2d, contour_3d, mesh_points, offset_field, sample_cells
from ._typing import ProgressCallback
from .cage import Cage
from .errors import CageError, HcvisInputError

__all__ = [
    "CageQuality",
    "CageTooSmallError",
    "cage_quality",
    "make_cage",
    "mesh_points",
]

#: Default vertex counts.
DEFAULT_VERTICES_2D = 40
DEFAULT_VERTICES_3D = 200
#: Default offset, as a fraction of the mesh's bounding-box diagonal.
DEFAULT_OFFSET_FRACTION = 0.02
#: The 3D simplifiers, tried in this order at each vertex count: ``"acvd"`` (pyacvd's
#: approximate centroidal Voronoi clustering: exactly N vertices, smallest angles of
#: 20-35 degrees) and ``"quadric"`` (VTK's quadric decimation: closer to the mesh where
#: ACVD's clusters leave a non-manifold edge, but angles of 1-13 degrees).
#: ``"fast"`` (fast-simplification) and ``"pro"`` (VTK decimate pro) are available to
#: the benchmark, which measured them (benchmarks/bench_cage.py).
SIMPLIFIERS = ("acvd", "quadric")


class CageTooSmallError(CageError):
    """No valid enclosing cage has that few vertices.

    Attributes
    ----------
    requested : int
        The vertex count asked for.
    smallest : int or None
        The smallest vertex count that gave a valid cage (``None`` if none was found).
    """

    def __init__(self, message: str, *, requested: int, smallest: int | None) -> None:
        super().__init__(message)
        self.requested = requested
        self.smallest = smallest


def _check_offset_fits(points: NDArray[np.float64], offset: float, diagonal: float,
                       level: int | None) -> None:
    """Refuse an offset the voxel grid cannot hold: larger than the mesh's diagonal (the
    grid around it would not fit: 1e308 overflowed, #24), or smaller than a cell of the
    finest grid the level is chosen from when none is given (1e-300 ran for minutes, #24)."""
    dim = points.shape[1]
    finest = 10 if dim == 2 else 8
    cell = float(np.ptp(points, axis=0).max()) / 2.0**finest
    if offset > diagonal:
        raise HcvisInputError(f"--offset {offset:.4g} is larger than the mesh's diagonal "
                              f"({diagonal:.4g}): use --offset {diagonal:.4g} or less")
    if level is None and offset < cell:  # a given --level bounds the grid itself
        raise HcvisInputError(
            f"--offset {offset:.4g} is smaller than a cell of the finest voxel grid "
            f"({cell:.4g} at level {finest} for a {dim}D cage): use --offset {cell:.4g} or more"
        )


def _default_spacing(points: NDArray[np.float64], offset: float, level: int | None) -> float:
    longest = float(np.ptp(points, axis=0).max())
    dim = points.shape[1]
    if level is None:
        level = int(math.ceil(math.log2(max(2.0, 2.5 * longest / offset))))
        level = min(max(level, 5), 10 if dim == 2 else 8)
    if not 3 <= level <= (12 if dim == 2 else 9):
        raise HcvisInputError(
            f"--level must be between 3 and {12 if dim == 2 else 9} for a {dim}D cage, got {level}"
        )
    return longest / 2.0**level


def _attempt(
    contour: tuple[NDArray[np.float64], NDArray[np.int64] | None],
    points: NDArray[np.float64],
    n_vertices: int,
    offset: float,
    methods: tuple[str, ...],
) -> Cage | str:
    """A valid enclosing cage of about ``n_vertices``, or why there is none.

    In 3D each simplifier of ``methods`` is tried in turn; the first valid cage wins.
    """
    vertices, faces = contour
    if faces is None:
        return _attempt_one(simplify_polygon(vertices, n_vertices), None, points, offset, n_vertices)
    reasons = []
    for method in methods:
        try:
            v, f = simplify_surface(vertices, faces, n_vertices, method)
        except (ValueError, RuntimeError, IndexError) as exc:
            reasons.append(f"{method}: the simplification failed ({exc})")
            continue
        result = _attempt_one(v, f, points, offset, n_vertices)
        if isinstance(result, Cage):
            return result
        reasons.append(f"{method}: {result}")
    return "; ".join(reasons)


def _attempt_one(
    v: NDArray[np.float64],
    f: NDArray[np.int64] | None,
    points: NDArray[np.float64],
    offset: float,
    n_vertices: int,
) -> Cage | str:
    """Check, inflate and check again one simplified cage."""
    if abs(len(v) - n_vertices) > max(2, 0.1 * n_vertices):
        return f"the simplification gave {len(v)} vertices"
    try:
        cage = Cage(v, f)
    except CageError as exc:
        return f"the simplified surface is invalid: {exc}"
    v, enclosed = inflate(np.asarray(cage.vertices), cage.faces, points, offset)
    if not enclosed:
        return f"pushing the cage out did not bring every point inside by {offset:.3g}"
    try:
        return Cage(v, cage.faces)
    except CageError as exc:
        return f"pushing the cage out of the mesh made it invalid: {exc}"


def make_cage(
    mesh: Any,
    *,
    n_vertices: int | None = None,
    offset: float | None = None,
    level: int | None = None,
    closing: float | None = None,
    progress: ProgressCallback | None = None,
    simplifiers: tuple[str, ...] | None = None,
    find_smallest: bool = True,
) -> Cage:
    """An enclosing cage around a mesh or point set, in 2D or 3D.

    Parameters
    ----------
    mesh : pyvista.DataSet or (M, 2) / (M, 3) float
        A 2D mesh (two columns, or ``z = 0``: polygon, polyline, triangles or points)
        or a 3D triangle mesh or point cloud.
    n_vertices : int, optional, keyword-only
        About how many cage vertices (2D: within 10 %; default 40 in 2D, 200 in 3D).
    offset : float, optional, keyword-only
        The least distance from every mesh point to the cage, in mesh units
        (default 2 % of the bounding-box diagonal).
    level : int, optional, keyword-only
        Voxel grid resolution, ``2**level`` cells along the mesh's longest side
        (default: from the offset, about 2.5 cells per offset).
    closing : float, optional, keyword-only
        Radius of the morphological closing: gaps narrower than
        ``2 (offset + closing)`` are bridged (default ``offset / 2``).
    progress : callable(fraction, stage), optional, keyword-only
    simplifiers : tuple of str, optional, keyword-only
        3D simplifiers to try in order (default :data:`SIMPLIFIERS`).
    find_smallest : bool, keyword-only
        When no valid cage has ``n_vertices``, try larger counts to name the smallest
        that works in the error (default True; False fails at once).

    Returns
    -------
    Cage
        A valid cage: every mesh point is inside by at least ``offset``.

    Raises
    ------
    CageTooSmallError
        If no valid cage has ``n_vertices`` vertices; names the smallest count found.
    hcvis.CageError
        If the mesh is in pieces that one cage cannot join at this offset.
    hcvis.HcvisInputError
        For bad input (shape, non-finite, a negative offset or vertex count).
    """
    report = progress or (lambda fraction, stage: None)
    points, cells, dim = mesh_points(mesh)
    if n_vertices is None:
        n_vertices = DEFAULT_VERTICES_2D if dim == 2 else DEFAULT_VERTICES_3D
    n_vertices = int(n_vertices)
    smallest_allowed = 3 if dim == 2 else 4
    if n_vertices < smallest_allowed:
        raise HcvisInputError(f"a {dim}D cage needs at least {smallest_allowed} vertices, got {n_vertices}")
    diagonal = float(np.linalg.norm(np.ptp(points, axis=0)))
    if offset is None:
        offset = DEFAULT_OFFSET_FRACTION * diagonal
    offset = float(offset)
    if not (math.isfinite(offset) and offset > 0):
        raise HcvisInputError(f"--offset must be a positive distance, got {offset}")
    _check_offset_fits(points, offset, diagonal, level)
    closing = 0.5 * offset if closing is None else float(closing)
    if not (math.isfinite(closing) and closing >= 0):
        raise HcvisInputError(f"closing must be zero or a positive distance, got {closing}")
    methods = tuple(simplifiers or SIMPLIFIERS)
    spacing = _default_spacing(points, offset, level)
    report(0.05, "voxels")
    samples = sample_cells(cells, 0.5 * spacing)
    grid = offset_field(points, samples, offset=offset + 0.9 * spacing, closing=closing, spacing=spacing)
    report(0.3, "iso-surface")
    if dim == 2:
        contour: tuple[NDArray[np.float64], NDArray[np.int64] | None] = (contour_2d(grid), None)
    else:
        contour = contour_3d(grid)
    # what must be inside by the offset: the points, and samples of the cells no farther
    # apart than half the offset (so every point of every cell is inside by half of it)
    targets = np.concatenate([points, sample_cells(cells, 0.5 * offset)])
    report(0.5, "simplification")
    result = _attempt(contour, targets, n_vertices, offset, methods)
    if isinstance(result, Cage):
        report(1.0, "done")
        return result
    smallest = None
    if find_smallest:
        smallest = _smallest_working(contour, targets, n_vertices, offset, methods, report)
    if smallest is None:
        raise CageTooSmallError(
            f"no valid cage with {n_vertices}{' or more' if find_smallest else ''} vertices "
            f"encloses the mesh with offset {offset:.4g} ({result}): try "
            f"{'' if find_smallest else 'more vertices, '}a larger --offset or a higher --level",
            requested=n_vertices,
            smallest=None,
        )
    raise CageTooSmallError(
        f"no valid cage with {n_vertices} vertices encloses the mesh with offset "
        f"{offset:.4g} ({result}); the smallest vertex count that worked is "
        f"{smallest}: ask for --vertices {smallest}",
        requested=n_vertices,
        smallest=smallest,
    )


def _smallest_working(
    contour: tuple[NDArray[np.float64], NDArray[np.int64] | None],
    targets: NDArray[np.float64],
    n_vertices: int,
    offset: float,
    methods: tuple[str, ...],
    report: ProgressCallback,
) -> int | None:
    """The smallest vertex count above ``n_vertices`` found to give a valid cage.

    Grows the count by a quarter until a cage is valid, then bisects between the last
    count that failed and the first that worked (validity need not be monotonic in the
    count, so this is the smallest found, each of whose cages was checked).
    """
    failed, tried = n_vertices, n_vertices
    limit = max(len(contour[0]), n_vertices)
    works = None
    while tried < limit:
        tried = min(limit, int(math.ceil(tried * 1.25)) + 1)
        report(0.6, f"trying {tried} vertices")
        if isinstance(_attempt(contour, targets, tried, offset, methods), Cage):
            works = tried
            break
        failed = tried
    if works is None:
        return None
    for _ in range(4):
        if works - failed <= max(1, works // 20):
            break
        middle = (failed + works) // 2
        report(0.8, f"trying {middle} vertices")
        if isinstance(_attempt(contour, targets, middle, offset, methods), Cage):
            works = middle
        else:
            failed = middle
    return works
