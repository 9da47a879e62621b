"""What binding a mesh to a lattice field needs beside :class:`hcvis.Deformer`.

* :class:`CellGeometry` -- the cut cells: which grid nodes and cage vertices a point's
  weights can be made of, and the least-squares combination for each point;
* :func:`exact_affine` -- the least-norm row correction that makes partition of unity
  and linear reproduction hold to rounding;
* :func:`mesh_points` and :func:`check_points` -- a mesh (or an array) as checked
  (M, dim) float64 points for a cage of dimension ``dim``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, Iterator

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import HcvisInputError
from .carried import blocked_product

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from ..cage import Cage

__all__ = [
    "COMBINE_CHUNK",
    "MULTILINEAR_TOLERANCE",
    "CellGeometry",
    "check_points",
    "exact_affine",
    "mesh_points",
]

#: Cut cells whose corner values are read from the field at once while binding.
COMBINE_CHUNK = 512
#: A point's weights count as multilinear in its cell when they agree to this much.
MULTILINEAR_TOLERANCE = 1e-12


class CellGeometry:
    """Which nodes and cage vertices a cut cell's weights can be made of."""

    def __init__(
        self, cage: "Cage", origin: NDArray[np.float64], spacing: float,
        strides: NDArray[np.int64], corners: NDArray[np.int64],
    ) -> None:
        self.origin, self.spacing, self.strides, self.corners = origin, spacing, strides, corners
        v = np.asarray(cage.vertices, dtype=np.float64)
        elements = cage.edges if cage.dim == 2 else np.asarray(cage.faces)
        self.elements = np.asarray(elements, dtype=np.int64)
        self.lower = v[self.elements].min(axis=1)  # (F, dim) bounding boxes
        self.upper = v[self.elements].max(axis=1)
        self.n_vertices = cage.n_vertices

    def combine(
        self, cells: NDArray[np.int64], weights: NDArray[np.float64],
        node_values: Callable[[NDArray[np.int64]], NDArray[np.float64]],
    ) -> Iterator[tuple[NDArray[np.intp], NDArray[np.int64], NDArray[np.float64],
                        NDArray[np.int64], NDArray[np.float64]]]:
        """Yield (selection, node ids, node coefficients, vertex ids, vertex coefficients).

        For each cut cell, the weights of its points are written as a combination of the
        cell's known corner nodes and the vertices of the cage elements that meet the
        cell (least squares); points whose weights are not reproduced to
        ``MULTILINEAR_TOLERANCE`` are left out (they keep their own rows).
        """
        flat = cells @ self.strides
        order = np.argsort(flat, kind="stable")
        unique, first = np.unique(flat[order], return_index=True)
        bounds = np.append(first, len(order))
        pad = 1e-9 * self.spacing
        identity = np.eye(self.n_vertices)
        offsets = self.corners @ self.strides
        # a chunk of cells at a time: their corner values in one read of the field's
        # store, and which cage elements meet each cell in one box test
        for lo in range(0, len(unique), COMBINE_CHUNK):
            ks = np.arange(lo, min(lo + COMBINE_CHUNK, len(unique)))
            chunk_cells = cells[order[first[ks]]]  # (C, dim)
            chunk_nodes = (chunk_cells @ self.strides)[:, None] + offsets  # (C, 2**dim)
            chunk_values = node_values(chunk_nodes.ravel()).reshape(*chunk_nodes.shape, -1)
            box_lo = self.origin + chunk_cells * self.spacing - pad
            box_hi = box_lo + self.spacing + 2 * pad
            meets = np.all(
                (self.lower[None] <= box_hi[:, None]) & (self.upper[None] >= box_lo[:, None]),
                axis=2,
            )  # (C, F)
            for j, k in enumerate(ks):
                sel = order[bounds[k] : bounds[k + 1]]
                known = np.isfinite(chunk_values[j, :, 0])
                nodes, corner_values = chunk_nodes[j][known], chunk_values[j][known]
                vertices = np.unique(self.elements[meets[j]])
                basis = np.vstack([corner_values, identity[vertices]])  # (k, N)
                if len(basis) == 0:
                    continue
                target = weights[sel]  # (m, N)
                coef, *_ = np.linalg.lstsq(basis.T, target.T, rcond=None)  # (k, m)
                error = np.abs(coef.T @ basis - target).max(axis=1)
                good = error <= 10 * MULTILINEAR_TOLERANCE
                if not good.any():
                    continue
                coef = coef[:, good].T  # (m_good, k)
                kn = len(nodes)
                yield (
                    sel[good],
                    np.broadcast_to(nodes, (len(coef), kn)),
                    coef[:, :kn],
                    np.broadcast_to(vertices, (len(coef), len(vertices))),
                    coef[:, kn:],
                )


def mesh_points(mesh: "pv.DataSet | ArrayLike") -> tuple["pv.DataSet | None", NDArray[np.float64]]:
    """(the mesh or None, its points as an (M, 2|3) float64 array)."""
    points_attr = getattr(mesh, "points", None)
    if np.iscomplexobj(mesh if points_attr is None else points_attr):
        raise HcvisInputError("mesh points are complex numbers: give real coordinates")
    if points_attr is not None and hasattr(mesh, "n_points"):
        return mesh, np.array(points_attr, dtype=np.float64)  # type: ignore[return-value]
    try:
        points = np.array(mesh, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise HcvisInputError(f"mesh points are not an array of numbers: {exc}") from None
    return None, points


def check_points(points: NDArray[np.float64], dim: int) -> NDArray[np.float64]:
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise HcvisInputError(
            f"mesh points must have shape (M, 2) or (M, 3), got {points.shape}"
        )
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        raise HcvisInputError(f"mesh point {bad[0]} has a non-finite coordinate")
    if dim == 2 and points.shape[1] == 3:
        scale = max(1.0, float(np.abs(points[:, :2]).max(initial=0.0)))
        off = np.flatnonzero(np.abs(points[:, 2]) > 1e-9 * scale)
        if off.size:
            raise HcvisInputError(
                f"the cage is 2D (z = 0) but {off.size} mesh points have z != 0 "
                f"(point {off[0]} has z = {points[off[0], 2]:.6g})"
            )
        points = points[:, :2]
    elif dim == 3 and points.shape[1] == 2:
        raise HcvisInputError("the cage is 3D: mesh points must have shape (M, 3)")
    return np.ascontiguousarray(points)


def exact_affine(
    weights: NDArray[np.float64], positions: NDArray[np.float64], cage_vertices: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Correct each row so that sum(w) = 1 and w @ C = x hold to rounding.

    The least-norm change: with A = [1; C^T] (dim + 1, N) and residual r = b - A w,
    w += A^T (A A^T)^{-1} r. A is the same for every row, so this costs one small
    solve and two thin products.
    """
    if len(weights) == 0:
        return np.ascontiguousarray(weights)
    a = np.vstack([np.ones(len(cage_vertices)), cage_vertices.T])  # (dim + 1, N)
    target = np.column_stack([np.ones(len(positions)), positions])  # (R, dim + 1)
    corrected = np.array(weights, dtype=np.float64, order="C")
    gram = a @ a.T
    for _ in range(2):  # a second pass removes the rounding of the first
        residual = target - blocked_product(corrected, np.ascontiguousarray(a.T))
        corrected += np.linalg.solve(gram, residual.T).T @ a
    return corrected
