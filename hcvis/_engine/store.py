"""The lean store of a field's node values: only the nodes that matter, float32 in 3D.

A harmonic field needs coordinates at the nodes strictly inside the cage and at the nodes
on it; every other node is outside (NaN). :class:`NodeStore` keeps exactly those rows,
``values`` (K, N), in float32 (3D default: half the memory, and the float32 multigrid
solve writes its blocks straight in) or float64 (2D, and 3D on request).

Every row read from the store is corrected in float64 (:meth:`NodeStore.rows`): the
change that makes it sum to one and reproduce its node's position, each weight changed in
proportion to itself,

    w' = w + W A^T (A W A^T)^-1 (t - A w),   W = diag(w),  A = [1; C^T] (dim + 1, N),  t = [1, x],

so partition of unity and linear reproduction hold to float64 rounding whatever the
storage precision, and a weight stays non-negative: a zero stays zero and a positive one
changes by a relative amount of the solve's residual (1e-6 for the float32 multigrid
solve). A least-norm change (W = I) would spread that residual over every weight and push
the zeros of a non-convex cage's shadowed vertices below zero (-2.4e-7 on the 110-vertex
character cage at level 7, -1.3e-6 at level 8). A row whose weights do not span the space
(its weighted (dim + 1)^2 system is singular, e.g. a node on a cage face) gets the
least-norm change, whose size is then the storage rounding. ``(A W A^T)^-1 (t - A w)`` is
(dim + 1) numbers a node; they are computed once for all stored nodes and kept
(:attr:`NodeStore.multipliers`, K x (dim + 1) float64, with :attr:`NodeStore.weighted`
saying which kind of change each row gets), so a corrected row costs one small product.
Stored values are clipped at 0 when written (harmonic coordinates are non-negative; an
iterative solve can undershoot by its tolerance), so corrected coordinates are >= 0 in
every weighted row and above -1e-7 in the others.

What the correction hid is measured as it is made (:attr:`NodeStore.figures`, a
:class:`SolveFigures`): the largest partition-of-unity and linear-reproduction errors of
the rows as the solve wrote them (before the clip and the correction), and the largest
change the clip and the correction together made to any weight; the solver adds its
largest relative residual. ``field.diagnostics()`` reports them, and saved fields keep
them (field data ``"solve_figures"``).

Optionally (:meth:`NodeStore.sparsified`) weights below a threshold are dropped and each
node's remaining weights are corrected the same way, restricted to the kept entries
(so the row stays sparse): a CSR store.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Iterator

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

__all__ = ["NodeStore", "SolveFigures", "project_rows", "FIGURES_KEY"]

#: The field-data array (4,) float64 a saved field keeps its :class:`SolveFigures` in.
FIGURES_KEY = "solve_figures"


@dataclass(frozen=True)
class SolveFigures:
    """What a field's solve left before the store's row correction made it exact.

    Attributes
    ----------
    raw_partition_of_unity_error : float
        max |sum_i w_i - 1| over the stored rows as the solve wrote them.
    raw_linear_reproduction_error : float
        max |sum_i w_i C_i - x| over the same rows (cage units).
    correction : float
        The largest change the clip at 0 and the row correction made to any weight.
    residual : float
        The largest relative residual ||A x - b|| / ||b|| over the columns of the solve
        (of the values as stored); NaN where it is not known (a field loaded from a
        file written before these figures were kept).
    """

    raw_partition_of_unity_error: float
    raw_linear_reproduction_error: float
    correction: float
    residual: float = math.nan

    def as_array(self) -> NDArray[np.float64]:
        """(4,) float64, the order of the attributes (what a saved field keeps)."""
        return np.array([self.raw_partition_of_unity_error, self.raw_linear_reproduction_error,
                         self.correction, self.residual], dtype=np.float64)

    @classmethod
    def from_array(cls, values: ArrayLike) -> "SolveFigures | None":
        """From :meth:`as_array`'s (4,) values; None unless they are 4 numbers >= 0 or NaN."""
        a = np.asarray(values, dtype=np.float64).ravel() if np.size(values) == 4 else None
        if a is None or np.any(a < 0) or np.any(np.isinf(a)):
            return None
        return cls(*(float(v) for v in a))

    def with_residual(self, residual: float) -> "SolveFigures":
        return replace(self, residual=float(residual))

#: Rows corrected per block (bounds the float64 temporaries to BLOCK x N).
_ROW_BLOCK = 1 << 16
#: A row's weighted system is used when its determinant is at least this share of the
#: product of its diagonal (its weights span the space); below, the row gets the
#: least-norm change.
_SPAN_RATIO = 1e-10


def _affine_matrix(cage_vertices: NDArray[np.float64]) -> NDArray[np.float64]:
    """A = [1; C^T], (dim + 1, N)."""
    return np.vstack([np.ones(len(cage_vertices)), np.asarray(cage_vertices, np.float64).T])


def project_rows(
    rows: NDArray[np.floating[Any]], positions: NDArray[np.float64], cage_vertices: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Rows (M, N) corrected in float64 onto sum(w) = 1 and w @ C = x (least-norm).

    Parameters
    ----------
    rows : (M, N) float, any precision
    positions : (M, dim) float
    cage_vertices : (N, dim) float

    Returns
    -------
    (M, N) float64
    """
    a = _affine_matrix(cage_vertices)
    gram = a @ a.T
    out = np.array(rows, dtype=np.float64)
    target = np.column_stack([np.ones(len(positions)), positions])
    for _ in range(2):
        out += np.linalg.solve(gram, (target - out @ a.T).T).T @ a
    return out


def _outer_products(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, k * k): a_n a_n^T of every column of ``a`` (k, N), flattened, so that a block
    of rows W (M, N) gives its weighted systems A W A^T as ``(W @ outer).reshape(M, k, k)``."""
    k = a.shape[0]
    return np.einsum("in,jn->nij", a, a).reshape(-1, k * k)


def _spans(systems: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(M,) whether each weighted system A W A^T (M, k, k) is safely invertible.

    det / product of the diagonal is in (0, 1] for a positive definite system and near 0
    when the row's weights do not span the space.
    """
    diag = np.einsum("mii->mi", systems).prod(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.linalg.det(systems) > _SPAN_RATIO * diag


class NodeStore:
    """Values of the stored grid nodes, (K, N), and their float64 corrections.

    Parameters
    ----------
    dims : (dim,) int
        Grid dimensions (x-fastest flat node index ``i + nx * (j + ny * k)``).
    origin : (dim,) float
    spacing : float
    cage_vertices : (N, dim) float
    node_ids : (K,) int
        Flat indices of the stored nodes, strictly increasing.
    values : (K, N) float32 or float64, or scipy.sparse CSR
        Row k holds the coordinates of node ``node_ids[k]`` (filled later if the caller
        writes into :attr:`values`; call :meth:`finish` after the last write).
    """

    def __init__(
        self, dims: ArrayLike, origin: ArrayLike, spacing: float, cage_vertices: ArrayLike,
        node_ids: ArrayLike, values: Any,
    ) -> None:
        self.dims = np.asarray(dims, dtype=np.int64)
        self.dim = len(self.dims)
        self.origin = np.asarray(origin, dtype=np.float64)[: self.dim]
        self.spacing = float(spacing)
        self.cage_vertices = np.asarray(cage_vertices, dtype=np.float64)
        self.node_ids = np.asarray(node_ids, dtype=np.int64)
        self.values = values
        self.n_points = int(np.prod(self.dims))
        self.strides = np.concatenate([[1], np.cumprod(self.dims[:-1])]).astype(np.int64)
        if self.node_ids.size and (
            np.any(np.diff(self.node_ids) <= 0)
            or self.node_ids[0] < 0
            or self.node_ids[-1] >= self.n_points
        ):
            raise ValueError("node_ids must be increasing flat indices inside the grid")
        if values.shape != (self.node_ids.size, len(self.cage_vertices)):
            raise ValueError(
                f"values have shape {values.shape}, expected "
                f"({self.node_ids.size}, {len(self.cage_vertices)})"
            )
        self._row_of: NDArray[np.int32] | None = None
        self.multipliers: NDArray[np.float64] | None = None
        self.weighted: NDArray[np.bool_] | None = None
        #: What the solve left before the correction (set by :meth:`finish`).
        self.figures: SolveFigures | None = None
        self._centre = self.cage_vertices.mean(axis=0)
        self._a = _affine_matrix(self.cage_vertices - self._centre)

    @classmethod
    def empty(
        cls, dims: ArrayLike, origin: ArrayLike, spacing: float, cage_vertices: ArrayLike,
        node_ids: NDArray[np.int64], *, dtype: type[np.floating[Any]] = np.float32,
    ) -> "NodeStore":
        """A store whose values are to be written (uninitialised (K, N) of ``dtype``)."""
        values = np.empty((len(node_ids), len(np.asarray(cage_vertices))), dtype=dtype)
        return cls(dims, origin, spacing, cage_vertices, node_ids, values)

    @classmethod
    def from_dense(
        cls, dims: ArrayLike, origin: ArrayLike, spacing: float, cage_vertices: ArrayLike,
        dense: ArrayLike, *, dtype: type[np.floating[Any]] = np.float64,
    ) -> "NodeStore":
        """From (n_points, N) node values with NaN rows outside (a loaded ``.vti``)."""
        dense = np.asarray(dense)
        known = np.flatnonzero(~np.isnan(dense[:, 0]))
        store = cls(dims, origin, spacing, cage_vertices, known,
                    np.ascontiguousarray(dense[known], dtype=dtype))
        store.finish()
        return store

    # -- sizes -----------------------------------------------------------------------
    @property
    def n_vertices(self) -> int:
        return int(len(self.cage_vertices))

    @property
    def n_stored(self) -> int:
        """K, the stored nodes."""
        return int(self.node_ids.size)

    @property
    def dtype(self) -> np.dtype[Any]:
        return self.values.dtype

    @property
    def nbytes(self) -> int:
        """Bytes held: the values, the node ids, the row index and the multipliers."""
        if sp.issparse(self.values):
            v = self.values.data.nbytes + self.values.indices.nbytes + self.values.indptr.nbytes
        else:
            v = self.values.nbytes
        extra = 0 if self.multipliers is None or self.weighted is None else (
            self.multipliers.nbytes + self.weighted.nbytes)
        index = 0 if self._row_of is None else self._row_of.nbytes
        return int(v + self.node_ids.nbytes + extra + index)

    @staticmethod
    def bytes_for(n_points: int, n_stored: int, n_vertices: int, dim: int, itemsize: int) -> int:
        """What :attr:`nbytes` will be for a dense store of these sizes."""
        return int(n_stored * (n_vertices * itemsize + 9 + 8 * (dim + 1)) + 4 * n_points)

    # -- lookup ----------------------------------------------------------------------
    @property
    def row_of(self) -> NDArray[np.int32]:
        """(n_points,) int32: the store row of every node, -1 where nothing is stored."""
        if self._row_of is None:
            row_of = np.full(self.n_points, -1, dtype=np.int32)
            row_of[self.node_ids] = np.arange(self.n_stored, dtype=np.int32)
            self._row_of = row_of
        return self._row_of

    @property
    def known(self) -> NDArray[np.bool_]:
        """(n_points,) bool: nodes with values (inside the cage or on it)."""
        return self.row_of >= 0

    def positions(self, node_ids: NDArray[np.int64]) -> NDArray[np.float64]:
        """(..., dim) float: where grid nodes are."""
        ids = np.asarray(node_ids, dtype=np.int64)
        ijk = np.stack(np.unravel_index(ids.ravel(), tuple(self.dims), order="F"), axis=-1)
        return (self.origin + ijk * self.spacing).reshape(ids.shape + (self.dim,))

    # -- correction ------------------------------------------------------------------
    def _raw(self, rows: NDArray[np.int64] | slice) -> NDArray[np.float64]:
        """Rows (an index array or a slice) as float64."""
        if sp.issparse(self.values):
            return np.asarray(self.values[rows].toarray(), dtype=np.float64)
        return self.values[rows].astype(np.float64)

    def finish(self) -> None:
        """Clip values at 0 and compute every stored node's correction multipliers.

        Call once after the values are written; blocks of ``_ROW_BLOCK`` rows, so no
        float64 copy of the store is made. The affine matrix is centred on the cage's
        centroid, which keeps the (dim + 1)^2 systems well conditioned, so one float64
        solve per row is exact to rounding.
        """
        k = self.dim + 1
        mult = np.zeros((self.n_stored, k), dtype=np.float64)
        weighted = np.zeros(self.n_stored, dtype=bool)
        gram = self._a @ self._a.T
        # a_n and a_n a_n^T of every cage vertex side by side: one product of a block of
        # rows gives both A w and the rows' weighted (dim + 1)^2 systems A W A^T
        both = np.hstack([self._a.T, _outer_products(self._a)])
        dense = not sp.issparse(self.values)
        raw_pou = raw_lin = largest_change = 0.0
        for start in range(0, self.n_stored, _ROW_BLOCK):
            stop = min(self.n_stored, start + _ROW_BLOCK)
            if dense:
                block = self.values[start:stop]
                written = block.astype(np.float64)  # as the solve wrote it
                np.maximum(block, 0, out=block)
                rows = np.maximum(written, 0.0)
            else:
                rows = written = np.asarray(self.values[start:stop].toarray(), dtype=np.float64)
            target = np.empty((stop - start, k))
            target[:, 0] = 1.0
            target[:, 1:] = self.positions(self.node_ids[start:stop]) - self._centre
            # the written rows' errors (w @ C - x = centred error + centre * (sum w - 1))
            sums = written.sum(axis=1)
            raw_pou = max(raw_pou, float(np.abs(sums - 1.0).max(initial=0.0)))
            lin = written @ self._a[1:].T - target[:, 1:] + np.outer(sums - 1.0, self._centre)
            raw_lin = max(raw_lin, float(np.abs(lin).max(initial=0.0)))
            product = rows @ both
            resid = target - product[:, :k]
            systems = product[:, k:].reshape(-1, k, k)
            ok = _spans(systems)
            if ok.any():
                mult[start:stop][ok] = np.linalg.solve(systems[ok], resid[ok][:, :, None])[:, :, 0]
            if (~ok).any():
                mult[start:stop][~ok] = np.linalg.solve(gram, resid[~ok].T).T
            weighted[start:stop] = ok
            change = mult[start:stop] @ self._a
            change = np.where(ok[:, None], rows * change, change) + (rows - written)
            largest_change = max(largest_change, float(np.abs(change).max(initial=0.0)))
        self.multipliers = mult
        self.weighted = weighted
        self.figures = SolveFigures(raw_pou, raw_lin, largest_change)

    def _change(
        self, rows: NDArray[np.int64] | slice, raw: NDArray[np.float64],
        columns: int | slice = slice(None),
    ) -> NDArray[np.float64]:
        """What the correction adds to ``raw`` (stored rows ``rows``, cage columns ``columns``)."""
        if self.multipliers is None or self.weighted is None:
            raise RuntimeError("NodeStore.finish() was not called")
        # an inner axis of dim + 1: einsum, not BLAS (whose threads made this 40 times
        # slower for a few thousand rows on a busy 2-core machine)
        change = np.einsum("ij,j...->i...", self.multipliers[rows], self._a[:, columns])
        weighted = self.weighted[rows]
        if change.ndim == 2:
            weighted = weighted[:, None]
        return np.where(weighted, raw * change, change)

    def corrected(self, rows: NDArray[np.int64] | slice) -> NDArray[np.float64]:
        """(len(rows), N) float64: stored rows ``rows`` (store row numbers), corrected."""
        if self.multipliers is None:
            raise RuntimeError("NodeStore.finish() was not called")
        out = self._raw(rows)
        out += self._change(rows, out)
        return out

    def rows(self, node_ids: NDArray[np.int64]) -> NDArray[np.float64]:
        """(..., N) float64: the corrected values of grid nodes; NaN rows where none."""
        ids = np.asarray(node_ids, dtype=np.int64)
        flat = ids.ravel()
        row = self.row_of[flat]
        out = np.full((flat.size, self.n_vertices), np.nan)
        have = row >= 0
        if have.any():
            out[have] = self.corrected(row[have].astype(np.int64))
        return out.reshape(ids.shape + (self.n_vertices,))

    def column(self, index: int) -> NDArray[np.float64]:
        """(n_points,) float64: coordinate ``index`` at every node (corrected; NaN outside)."""
        if self.multipliers is None:
            raise RuntimeError("NodeStore.finish() was not called")
        out = np.full(self.n_points, np.nan)
        if sp.issparse(self.values):
            raw = np.asarray(self.values[:, index].toarray()).ravel()
        else:
            raw = np.asarray(self.values[:, index], dtype=np.float64)
        out[self.node_ids] = raw + self._change(slice(None), raw, index)
        return out

    def blocks(self, block: int = _ROW_BLOCK) -> Iterator[tuple[NDArray[np.int64], NDArray[np.float64]]]:
        """Yield (node ids, corrected rows) over the whole store, ``block`` rows at a time."""
        for start in range(0, self.n_stored, block):
            rows = slice(start, min(self.n_stored, start + block))
            yield self.node_ids[rows], self.corrected(rows)

    def dense(self) -> NDArray[np.float64]:
        """(n_points, N) float64, NaN rows outside: the whole grid (small grids only)."""
        out = np.full((self.n_points, self.n_vertices), np.nan)
        for ids, rows in self.blocks():
            out[ids] = rows
        return out

    # -- sparsification --------------------------------------------------------------
    def sparsified(self, threshold: float) -> "NodeStore":
        """A CSR copy without weights below ``threshold``, each row corrected on its support.

        The kept entries are corrected as every stored row is (:meth:`finish`): each w_i
        changes by w_i (lambda . a_i), with lambda the (dim + 1) numbers that restore
        partition of unity and linear reproduction, so dropped entries stay zero and
        small ones stay non-negative; rows whose kept vertices do not span the space
        keep all entries.

        Returns
        -------
        NodeStore with ``values`` a float32 CSR matrix (float64 for a float64 store).
        """
        n, k = self.n_vertices, self.dim + 1
        dtype = self.values.dtype
        outer = _outer_products(self._a)
        pieces = []
        for start in range(0, self.n_stored, _ROW_BLOCK):
            rows = np.arange(start, min(self.n_stored, start + _ROW_BLOCK))
            w = self.corrected(rows)
            kept = np.where(w >= threshold, w, 0.0)
            # a row whose kept vertices do not span the space keeps all its entries
            spans = _spans((kept @ outer).reshape(-1, k, k))
            kept[~spans] = w[~spans]
            pieces.append(sp.csr_matrix(kept.astype(dtype)))
        values = sp.vstack(pieces, format="csr") if pieces else sp.csr_matrix((0, n), dtype=dtype)
        store = NodeStore(self.dims, self.origin, self.spacing, self.cage_vertices,
                          self.node_ids, values)
        store._row_of = self._row_of
        figures = self.figures
        # finish() corrects each kept weight in proportion to itself: dropped entries
        # stay zero, small ones stay non-negative
        store.finish()
        store.figures = figures  # the solve's, not the sparsification's
        return store
