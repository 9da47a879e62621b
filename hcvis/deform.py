"""Bind a mesh to a coordinate field once, then deform it by moving the cage.

A point p bound to a cage C with coordinates h(p) goes, for a moved cage C', to

    p' = sum_i h_i(p) C'_i  =  p + sum_i h_i(p) (C'_i - C_i)

(the second form uses linear reproduction, sum_i h_i(p) C_i = p, and gives back the
rest mesh bit for bit when C' = C).

The weight store
----------------
A dense (M, N) weight matrix costs M * N * 8 bytes to read on every drag: about 5 ms for
100,000 points and 100 ms for 1,000,000 points with a 64-vertex cage on this project's
machine, too slow for a mouse move. But a grid field's weights are not arbitrary: in a
cell the cage does not cut, :meth:`hcvis.CoordinateField.weights` is the multilinear
interpolation of the 2**dim corner nodes' coordinates. So the deformer stores

* ``node_weights`` : (R, N) the coordinates of the grid nodes the mesh uses, followed by
  one row for each mesh point that lies in a cut cell (its own weights);
* ``interpolation`` : (M, R) sparse, 2**dim multilinear factors per point in a plain
  cell, a single 1 for a point with its own row, nothing for a point outside;

and deforms with two small products, ``p + interpolation @ (node_weights @ (C' - C))``:
the dense one has only R rows (grid nodes, not mesh points), the sparse one 2**dim entries
a row. This is the same arithmetic as the dense product (to rounding), not an
approximation. Each row of ``node_weights`` is then corrected by the least-norm change
that makes partition of unity and linear reproduction hold to rounding at its node, so
translating, rotating or scaling the cage moves the mesh by the same transform to about
1e-15 times the cage size whatever the field's own solver tolerance was. Whether a
point's weights really are multilinear in its cell is checked against the field, point by
point, so a field of any family works (points that fail the check get their own row).
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from .errors import HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from .field import CoordinateField

__all__ = ["Deformer"]

#: Points bound per block while binding (bounds the (block, N) dense weights in memory).
_BIND_BLOCK = 32768
#: A point's weights count as multilinear in its cell when they agree to this much.
_MULTILINEAR_TOLERANCE = 1e-12


class Deformer:
    """A mesh bound to a coordinate field: deform it by moving the cage.

    Parameters
    ----------
    field : hcvis.CoordinateField
        Coordinates of the rest cage (any family).
    mesh : pyvista.DataSet or (M, dim) float
        The points to deform. A 2D cage takes ``z = 0`` meshes (points ``(M, 3)``) or
        ``(M, 2)`` arrays.

    Warns
    -----
    UserWarning
        Once, if some points are outside the cage: they stay where they are and their
        indices are in :attr:`outside`.

    Attributes
    ----------
    field : hcvis.CoordinateField
    mesh : pyvista.DataSet or None
        The mesh given (``None`` when an array was given).
    points : (M, dim) float
        Rest positions of the bound points (read-only).
    outside : (K,) int
        Indices of the points outside the cage.

    Examples
    --------
    >>> import numpy as np, hcvis
    >>> cage = hcvis.Cage([[0, 0], [2, 0], [2, 1], [0, 1]])
    >>> field = hcvis.harmonic_field(cage, level=5)
    >>> d = hcvis.Deformer(field, [[0.5, 0.5], [1.5, 0.25]])
    >>> moved = cage.vertices + [1.0, 0.0]          # translate the cage
    >>> np.allclose(d.deform(moved), [[1.5, 0.5], [2.5, 0.25]])
    True
    """

    def __init__(self, field: "CoordinateField", mesh: "pv.DataSet | ArrayLike") -> None:
        self.field = field
        self.cage = field.cage
        self.rest_vertices = np.asarray(field.cage.vertices, dtype=np.float64)
        self.mesh, points3 = _mesh_points(mesh)
        self.points = _check_points(points3, self.cage.dim)
        self.points.setflags(write=False)
        self._z = points3[:, 2].copy() if points3.shape[1] == 3 else None
        self._bind()
        if self.outside.size:
            warnings.warn(
                f"{self.outside.size} of {self.n_points} mesh points are outside the cage: "
                f"they stay where they are (their indices are in Deformer.outside)",
                UserWarning,
                stacklevel=2,
            )

    # -- properties -------------------------------------------------------------------
    @property
    def n_points(self) -> int:
        """M, the number of bound points."""
        return int(self.points.shape[0])

    @property
    def dim(self) -> int:
        return self.cage.dim

    @property
    def inside(self) -> NDArray[np.bool_]:
        """(M,) bool: which points follow the cage (the others are :attr:`outside`)."""
        mask = np.ones(self.n_points, dtype=bool)
        mask[self.outside] = False
        return mask

    @property
    def n_stored_rows(self) -> int:
        """R, the rows of the dense part of the weight store (grid nodes + own rows)."""
        return int(self.node_weights.shape[0])

    # -- binding ----------------------------------------------------------------------
    def _bind(self) -> None:
        field = self.field
        grid = field.grid
        dim = self.dim
        n = self.cage.n_vertices
        origin = np.asarray(grid.origin, dtype=np.float64)[:dim]
        spacing = float(grid.spacing[0])
        dims = np.asarray(grid.dimensions, dtype=np.int64)[:dim]
        strides = np.cumprod(np.concatenate([[1], dims[:-1]])).astype(np.int64)
        node_values = np.asarray(grid.point_data["coordinates"], dtype=np.float64)
        corners = np.array(np.meshgrid(*[[0, 1]] * dim, indexing="ij")).reshape(dim, -1).T
        n_corners = len(corners)

        m = self.n_points
        counts = np.zeros(m, dtype=np.int64)           # entries per row of the sparse part
        row_nodes = np.full((m, n_corners), -1, dtype=np.int64)
        row_factors = np.zeros((m, n_corners))
        own_rows: list[NDArray[np.float64]] = []
        own_index: list[NDArray[np.int64]] = []
        outside: list[NDArray[np.int64]] = []
        for start in range(0, m, _BIND_BLOCK):
            stop = min(m, start + _BIND_BLOCK)
            pts = self.points[start:stop]
            weights = np.asarray(field.weights(pts), dtype=np.float64)
            if weights.shape != (len(pts), n):
                raise HcvisInputError(
                    f"the field gave weights of shape {weights.shape} for {len(pts)} points; "
                    f"expected ({len(pts)}, {n})"
                )
            is_out = np.isnan(weights).any(axis=1)
            f = (pts - origin) / spacing
            cell = np.clip(np.floor(f).astype(np.int64), 0, dims - 2)
            frac = f - cell
            lower = cell @ strides
            nodes = np.stack([lower + off @ strides for off in corners], axis=1)
            factors = np.stack(
                [np.prod(np.where(off == 1, frac, 1.0 - frac), axis=1) for off in corners],
                axis=1,
            )
            in_grid = np.all((f >= 0) & (f <= dims - 1), axis=1)
            nodes = np.where(in_grid[:, None], nodes, 0)
            predicted = np.einsum("mk,mkn->mn", factors, node_values[nodes])
            with np.errstate(invalid="ignore"):
                error = np.abs(predicted - weights).max(axis=1)
            plain = in_grid & ~is_out & np.isfinite(error) & (error <= _MULTILINEAR_TOLERANCE)
            own = ~is_out & ~plain
            rows = np.arange(start, stop)
            row_nodes[rows[plain]] = nodes[plain]
            row_factors[rows[plain]] = factors[plain]
            counts[rows[plain]] = n_corners
            counts[rows[own]] = 1
            own_rows.append(weights[own])
            own_index.append(rows[own])
            outside.append(rows[is_out])
        self.outside = np.concatenate(outside) if outside else np.zeros(0, dtype=np.int64)
        self.outside.setflags(write=False)
        own_index_all = np.concatenate(own_index) if own_index else np.zeros(0, dtype=np.int64)
        own_weights = np.concatenate(own_rows) if own_rows else np.zeros((0, n))

        # Dense part: the grid nodes used (compact numbering), then the own rows.
        plain_rows = counts == n_corners
        used, compact = np.unique(row_nodes[plain_rows], return_inverse=True)
        node_positions = origin + np.stack(
            np.unravel_index(used, tuple(dims), order="F"), axis=1
        ) * spacing
        dense = np.vstack([node_values[used], own_weights])
        positions = np.vstack([node_positions, self.points[own_index_all]])
        self.node_weights = _exact_affine(dense, positions, self.rest_vertices)
        self.node_weights.setflags(write=False)

        # Sparse part, CSR: rows in point order.
        indptr = np.concatenate([[0], np.cumsum(counts)])
        indices = np.empty(indptr[-1], dtype=np.int64)
        data = np.empty(indptr[-1])
        plain_idx = np.flatnonzero(plain_rows)
        if plain_idx.size:
            pos = indptr[plain_idx][:, None] + np.arange(n_corners)
            indices[pos.ravel()] = compact.reshape(-1, n_corners).ravel()
            data[pos.ravel()] = row_factors[plain_idx].ravel()
        if own_index_all.size:
            indices[indptr[own_index_all]] = len(used) + np.arange(own_index_all.size)
            data[indptr[own_index_all]] = 1.0
        index_type = np.int32 if max(len(dense), indptr[-1]) < 2**31 else np.int64
        self.interpolation = sp.csr_matrix(
            (data, indices.astype(index_type), indptr.astype(index_type)),
            shape=(m, len(dense)),
        )
        self.n_grid_nodes = int(len(used))

    # -- deforming --------------------------------------------------------------------
    def deform(self, moved_vertices: ArrayLike) -> NDArray[np.float64]:
        """Positions of the bound points for a moved cage.

        Parameters
        ----------
        moved_vertices : (N, dim) float
            The cage's vertices, moved (same count and order as the rest cage).

        Returns
        -------
        (M, dim) float64
            ``sum_i h_i(p) C'_i`` for each point inside; points outside stay put.

        Raises
        ------
        hcvis.CageError
            If ``moved_vertices`` does not match the cage's shape or is not finite.
        """
        moved = self.cage.moved(moved_vertices)
        displacement = moved - self.rest_vertices
        return self.points + self.interpolation @ (self.node_weights @ displacement)

    def deformed_mesh(self, moved_vertices: ArrayLike) -> "pv.DataSet":
        """A copy of the mesh (same connectivity and arrays) with the deformed points.

        Points are ``(M, 3)``; for a 2D cage the mesh's ``z`` is kept. When an array was
        bound, the result is a :class:`pyvista.PolyData` point cloud. Image and
        rectilinear grids become structured grids (their points are implicit).
        """
        import pyvista as pv

        new = self.deform(moved_vertices)
        if new.shape[1] == 2:
            z = self._z if self._z is not None else np.zeros(self.n_points)
            new = np.column_stack([new, z])
        if self.mesh is None:
            return pv.PolyData(new)
        mesh = self.mesh
        if isinstance(mesh, (pv.ImageData, pv.RectilinearGrid)):
            mesh = mesh.cast_to_structured_grid()
        out = mesh.copy(deep=True)
        out.points = new
        return out

    def weights(self) -> NDArray[np.float64]:
        """(M, N) float: the bound weights of every point, dense (zero rows outside).

        ``deform(C')`` equals ``points + weights() @ (C' - C)``; the weights equal the
        field's (:meth:`hcvis.CoordinateField.weights`) up to rounding and the
        affine-exactness correction. Memory: M * N * 8 bytes.
        """
        return np.asarray(self.interpolation @ self.node_weights)

    def __repr__(self) -> str:
        return (
            f"Deformer(n_points={self.n_points}, n_vertices={self.cage.n_vertices}, "
            f"outside={self.outside.size}, stored_rows={self.n_stored_rows})"
        )


def _mesh_points(mesh: "pv.DataSet | ArrayLike") -> tuple["pv.DataSet | None", NDArray[np.float64]]:
    """(the mesh or None, its points as an (M, 2|3) float64 array)."""
    points_attr = getattr(mesh, "points", None)
    if points_attr is not None and hasattr(mesh, "n_points"):
        return mesh, np.array(points_attr, dtype=np.float64)  # type: ignore[return-value]
    try:
        points = np.array(mesh, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise HcvisInputError(f"mesh points are not an array of numbers: {exc}") from None
    return None, points


def _check_points(points: NDArray[np.float64], dim: int) -> NDArray[np.float64]:
    if points.ndim != 2 or points.shape[1] not in (2, 3) or len(points) == 0:
        raise HcvisInputError(
            f"mesh points must have shape (M, 2) or (M, 3) with M >= 1, got {points.shape}"
        )
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        raise HcvisInputError(f"mesh point {bad[0]} has a non-finite coordinate")
    if dim == 2 and points.shape[1] == 3:
        scale = max(1.0, float(np.abs(points[:, :2]).max()))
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


def _exact_affine(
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
        residual = target - corrected @ a.T
        corrected += np.linalg.solve(gram, residual.T).T @ a
    return corrected
