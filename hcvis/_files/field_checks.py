"""Checks of a field read from a file, before anything trusts it (issue #11 item 8).

A ``.vti`` field is a file like any other: its grid may have been moved or rescaled,
its values replaced by noise or NaN. :func:`check_loaded_field` refuses, with a
:class:`hcvis.FileFormatError` that says what is wrong, a field whose

* grid is not the one its cage and level imply (:func:`hcvis.field.make_grid`: the
  same dimensions, origin and spacing);
* labels are not the three known ones, or disagree with where values are known
  (NaN exactly at the outside nodes);
* values are not finite at the inside nodes, or fail the field's own diagnostics:
  partition of unity and linear reproduction (every family reproduces these), and
  the range [0, 1] for harmonic coordinates.

The tolerances are far above what hcvis writes (about 1e-13 in 2D, 1e-10 for the 3D
iterative solver; ``hcvis info`` prints them) and far below what an edited file shows.
"""

from __future__ import annotations

import numpy as np
from typing import TYPE_CHECKING, Any, Iterable

from numpy.typing import ArrayLike

from ..errors import FileFormatError, HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    from ..cage import Cage

__all__ = ["check_loaded_field", "check_grid", "check_rows", "GRID_TOLERANCE", "VALUE_TOLERANCE",
           "STORED_TOLERANCE"]

#: Origin and spacing may differ from the expected grid by this much (relative to the
#: cage's size): what a round trip through the file's ASCII/binary floats can change.
GRID_TOLERANCE = 1e-9
#: Partition of unity, range and linear reproduction (relative to the cage's size)
#: must hold to this at every inside node.
VALUE_TOLERANCE = 1e-6
#: The same for the raw float32 rows a ``.vtkhdf`` or a float32 ``.vti`` stores (before
#: the reader's row correction): what hcvis writes holds them to about 2e-7 with the
#: direct solve (a level-4 character cage) and to 8.8e-5 with the float32 multigrid
#: (level 7, docs/3d.md "What the correction hides"); edited values (noise, 1e300) are
#: off by far more.
STORED_TOLERANCE = 1e-3


def check_loaded_field(
    path: str,
    *,
    cage: "Cage",
    level: int,
    family: str,
    origin: ArrayLike,
    spacing: ArrayLike,
    dimensions: ArrayLike,
    coordinates: ArrayLike,
    labels: ArrayLike,
    face_coordinates: ArrayLike | None = None,
    face_vectors: ArrayLike | None = None,
) -> None:
    """Raise :class:`hcvis.FileFormatError` if the stored field cannot be trusted.

    Parameters
    ----------
    path : str
        The file, for messages.
    cage : hcvis.Cage
        The stored cage (already checked).
    level : int
    family : str
    origin, spacing : (3,) float
        The stored grid's.
    dimensions : (3,) int
    coordinates : (n_points, N) float
        The stored coordinates, x-fastest node order.
    labels : (n_points,) int
        The stored node labels.
    face_coordinates : (n_points, F) float, optional
        Green coordinates' face coordinates: linear reproduction is then checked as
        ``coordinates @ C + face_coordinates @ face_vectors = p`` (NaN exactly where
        ``coordinates`` are).
    face_vectors : (F, dim) float, optional
        The rest cage's outward unit face normals, with ``face_coordinates``.
    """
    from .._typing import LABEL_BOUNDARY, LABEL_INSIDE, LABEL_OUTSIDE

    check_grid(path, cage=cage, level=level, origin=origin, spacing=spacing, dimensions=dimensions)
    dims = np.asarray(dimensions, dtype=np.int64).reshape(-1)
    origin_got = np.asarray(origin, dtype=np.float64).reshape(-1)
    spacing_got = np.asarray(spacing, dtype=np.float64).reshape(-1)

    labels = np.asarray(labels).reshape(-1)
    values = np.asarray(coordinates)
    if np.iscomplexobj(values) or not np.issubdtype(values.dtype, np.floating):
        raise FileFormatError(f"{path}: 'coordinates' must be real floats, not {values.dtype}")
    if labels.shape[0] != values.shape[0]:
        raise FileFormatError(
            f"{path}: {labels.shape[0]} labels for {values.shape[0]} grid nodes"
        )
    known_labels = np.isin(labels, (LABEL_OUTSIDE, LABEL_BOUNDARY, LABEL_INSIDE))
    if not known_labels.all():
        node = int(np.flatnonzero(~known_labels)[0])
        raise FileFormatError(
            f"{path}: node {node} has label {labels[node]!r}: labels are 0 (outside), "
            "1 (boundary) or 2 (inside)"
        )
    inside = labels != LABEL_OUTSIDE
    with np.errstate(invalid="ignore", over="ignore"):
        finite = np.isfinite(values).all(axis=1)
        nan_rows = np.isnan(values).all(axis=1)
    bad = inside & ~finite
    if bad.any():
        node = int(np.flatnonzero(bad)[0])
        raise FileFormatError(
            f"{path}: {int(bad.sum())} inside grid nodes have NaN or infinite "
            f"coordinates (the first is node {node})"
        )
    stray = ~inside & ~nan_rows
    if stray.any():
        node = int(np.flatnonzero(stray)[0])
        raise FileFormatError(
            f"{path}: {int(stray.sum())} grid nodes labelled outside have coordinates "
            f"(the first is node {node}); outside nodes hold NaN"
        )
    if not inside.any():
        return
    index = np.flatnonzero(inside)
    check_rows(path, values, index, cage_vertices=cage.vertices, family=family, dims=dims,
               origin=origin_got[: cage.dim], spacing=spacing_got[: cage.dim],
               # a float32 .vti holds a harmonic store's raw rows, as a .vtkhdf does (the
               # float32 multigrid leaves them off partition of unity by 8e-5 at level 7)
               tolerance=STORED_TOLERANCE if values.dtype == np.float32 else VALUE_TOLERANCE,
               face_coordinates=face_coordinates, face_vectors=face_vectors)


def check_grid(path: str, *, cage: "Cage", level: int, origin: ArrayLike, spacing: ArrayLike,
               dimensions: ArrayLike) -> None:
    """Raise :class:`hcvis.FileFormatError` unless the stored grid (``dimensions``,
    ``origin``, ``spacing``: (3,) each) is the one ``cage`` and ``level`` imply, naming
    what differs (the dimensions, the origin or the spacing)."""
    from ..grid import make_grid

    try:
        expected = make_grid(cage, level)
    except HcvisInputError as exc:
        raise FileFormatError(f"{path}: {exc}") from None
    dim = cage.dim
    lower, upper = cage.bounds
    size = float(np.max(upper - lower))
    dims = np.asarray(dimensions, dtype=np.int64).reshape(-1)
    if tuple(dims) != tuple(expected.dimensions):
        raise FileFormatError(
            f"{path}: the grid has {_dims(dims)} nodes, but a level-{level} field of its "
            f"cage has {_dims(expected.dimensions)}: the file was changed"
        )
    origin_got = np.asarray(origin, dtype=np.float64).reshape(-1)
    spacing_got = np.asarray(spacing, dtype=np.float64).reshape(-1)
    for name, got, expected_value in (("origin", origin_got, expected.origin),
                                      ("spacing", spacing_got, expected.spacing)):
        want = np.asarray(expected_value, dtype=np.float64)
        if not (np.all(np.isfinite(got)) and np.all(np.abs(got - want)[:dim] <= GRID_TOLERANCE * size)):
            raise FileFormatError(
                f"{path}: the grid's {name} is {_vec(got[:dim])}, but a level-{level} "
                f"field of its cage has {_vec(want[:dim])}: the file was changed"
            )


def check_rows(path: str, values: Any, index: Any, *, cage_vertices: ArrayLike, family: str,
               dims: Any, origin: ArrayLike, spacing: ArrayLike, tolerance: float,
               face_coordinates: Any = None, face_vectors: ArrayLike | None = None) -> None:
    """Raise :class:`hcvis.FileFormatError` unless the coordinate rows of the grid nodes
    ``index`` are finite and hold partition of unity, linear reproduction and (harmonic
    coordinates) the range [0, 1] to ``tolerance`` (relative to the cage's size).

    Parameters
    ----------
    values : (n_points, N) or (len(index), N) float array-like
        ``values[index[k]]`` is node ``index[k]``'s row; with ``len(index)`` rows (a
        store's), ``values[k]`` is.
    index : (M,) int
        Node ids, x-fastest in a grid of ``dims`` nodes.
    cage_vertices : (N, dim) float
    origin, spacing : (dim,) float
    face_coordinates : like ``values`` (F columns), optional
        Green coordinates' face coordinates, with ``face_vectors`` (F, dim): linear
        reproduction is then ``values @ C + face_coordinates @ face_vectors = p``.
    """
    vertices = np.asarray(cage_vertices, dtype=np.float64)
    with np.errstate(all="ignore"):  # edited values (1e300) overflow: refused, not warned about
        _check_row_blocks(path, values, np.asarray(index), vertices, family, dims,
                          np.asarray(origin, dtype=np.float64), np.asarray(spacing, dtype=np.float64),
                          tolerance, face_coordinates, face_vectors)


def _check_row_blocks(path: str, values: Any, index: Any, vertices: Any, family: str, dims: Any,
                      origin: Any, spacing: Any, tolerance: float, face_coordinates: Any,
                      face_vectors: Any) -> None:
    dim = vertices.shape[1]
    size = float(np.max(vertices.max(axis=0) - vertices.min(axis=0)))
    compact = len(values) == len(index)
    for start in range(0, index.size, 1 << 16):  # blocks: no (n_inside, N) temporaries
        block = index[start : start + (1 << 16)]
        where = slice(start, start + len(block)) if compact else block
        rows = np.asarray(values[where], dtype=np.float64)
        finite = np.isfinite(rows).all(axis=1)
        if not finite.all():
            raise FileFormatError(f"{path}: node {int(block[int(np.argmin(finite))])} has NaN or "
                                  "infinite coordinates: the values were changed")
        pou = np.abs(rows.sum(axis=1) - 1.0)
        if pou.max() > tolerance:
            node = int(block[int(np.argmax(pou))])
            raise FileFormatError(
                f"{path}: the coordinates of node {node} sum to "
                f"{rows.sum(axis=1)[int(np.argmax(pou))]:.6g}, not 1 (partition of unity): "
                "the values were changed"
            )
        if family == "harmonic" and (rows.min() < -tolerance or rows.max() > 1 + tolerance):
            raise FileFormatError(
                f"{path}: harmonic coordinates lie in [0, 1], but the file holds values "
                f"from {rows.min():.6g} to {rows.max():.6g}: the values were changed"
            )
        nodes = np.stack(np.unravel_index(block, tuple(int(d) for d in dims), order="F"),
                         axis=1)[:, :dim]
        points = origin[:dim] + nodes * spacing[:dim]
        reproduced = rows @ vertices
        if face_coordinates is not None:
            face_rows = np.asarray(face_coordinates[where], dtype=np.float64)
            if not np.isfinite(face_rows).all():
                raise FileFormatError(
                    f"{path}: inside grid nodes have NaN or infinite face coordinates"
                )
            reproduced += face_rows @ np.asarray(face_vectors, dtype=np.float64)
        error = np.abs(reproduced - points).max(axis=1)
        if error.max() > tolerance * size:
            node = int(block[int(np.argmax(error))])
            raise FileFormatError(
                f"{path}: the coordinates of node {node} do not reproduce its position "
                f"(off by {error.max():.3g}; linear reproduction): the values were changed"
            )


def _dims(dims: Iterable[Any]) -> str:
    return " x ".join(str(int(d)) for d in dims)


def _vec(values: Iterable[Any]) -> str:
    return "(" + ", ".join(f"{float(v):.9g}" for v in values) + ")"
