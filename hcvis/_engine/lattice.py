"""The dimension-generic harmonic-coordinate engine on a regular grid.

Discretisation (DESIGN.md): the 5-point (2D) / 7-point (3D) Laplacian at every node
strictly inside the cage. Where an arm from an inside node towards a neighbour meets the
cage at a fraction ``theta`` of a cell, the missing neighbour is replaced by the ghost
value that extrapolates linearly through the crossing (Gibou, Fedkiw, Cheng & Kang,
J. Comput. Phys. 176, 2002). The arm then contributes ``(g - u_i) / theta`` instead of
``u_j - u_i``, where ``g`` is the exact boundary value at the crossing. The matrix stays
symmetric positive definite and an M-matrix (so coordinates stay in [0, 1]), and linear
functions are reproduced exactly, so partition of unity and linear reproduction hold at
every node up to the solver's rounding.

Reading weights at a point (:meth:`Lattice.interpolate`): multilinear interpolation in
cells the cage does not touch. In a cell the cage cuts, the value is built by linear
interpolation along one axis at a time between the nearest *known* points — grid nodes
inside the cage, or the exact boundary values where a segment meets the cage — so the
result is a convex combination of exact boundary values and node values: it keeps
partition of unity, linear reproduction and [0, 1] right up to the cage.

The geometry backend (:func:`hcvis._engine.geometry.backend`: ``polygon`` in 2D,
``surface`` in 3D) supplies ``rasterize``, ``first_crossing`` and ``contains`` with the
same shapes in both dimensions.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .._typing import (
    CELL_MULTILINEAR,
    CELL_OTHER,
    CELL_OUTSIDE,
    LABEL_BOUNDARY,
    LABEL_INSIDE,
    LABEL_OUTSIDE,
    ProgressCallback,
)
from ..cage import Cage
from .geometry import backend

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = ["Lattice", "solve_harmonic", "assemble", "rasterize_cage", "largest_relative_residual"]

#: Cells whose corners are looked at together when cut cells and cell kinds are made
#: (bounds those temporaries to a few tens of MB at any level).
CELLS_PER_SLAB = 1 << 20

def grid_geometry(grid: "pv.ImageData", dim: int):
    """(origin (d,), spacing, dims (d,)) of an ImageData for a d-dimensional cage."""
    origin = np.asarray(grid.origin, dtype=np.float64)[:dim]
    spacing = float(grid.spacing[0])
    dims = np.asarray(grid.dimensions, dtype=np.int64)[:dim]
    return origin, spacing, dims


def _strides(dims: NDArray[np.int64]) -> NDArray[np.int64]:
    return np.concatenate([[1], np.cumprod(dims[:-1])]).astype(np.int64)


def _nearest_crossings(ras, strides: NDArray[np.int64], dim: int):
    """For every (node, axis, direction) with a crossing on its arm, the nearest one.

    Returns a dict key -> row arrays, with key = (node * dim + axis) * 2 + (0 for +, 1
    for -), sorted by key, and theta (fraction of a cell from the node), ids, weights.
    """
    node_lo = ras.arm_node
    node_hi = ras.arm_node + strides[ras.arm_axis]
    key = np.concatenate(
        [(node_lo * dim + ras.arm_axis) * 2, (node_hi * dim + ras.arm_axis) * 2 + 1]
    )
    theta = np.concatenate([ras.arm_t, 1.0 - ras.arm_t])
    ids = np.concatenate([ras.arm_ids, ras.arm_ids])
    weights = np.concatenate([ras.arm_weights, ras.arm_weights])
    order = np.lexsort((theta, key))
    key, theta, ids, weights = key[order], theta[order], ids[order], weights[order]
    first = np.ones(key.size, dtype=bool)
    first[1:] = key[1:] != key[:-1]
    return key[first], theta[first], ids[first], weights[first]


def assemble(cage: Cage, ras, dims: NDArray[np.int64]):
    """Matrix and right-hand sides of the ghost-value scheme.

    Returns
    -------
    unknown : (n_unknown,) int64
        Flat node indices of the unknowns (nodes strictly inside the cage).
    A : (n_unknown, n_unknown) sparse SPD (CSC)
    B : (n_unknown, N) sparse (CSR) float64
    near_boundary : (n_unknown,) bool
        Unknowns with at least one arm that meets the cage.
    """
    dim = len(dims)
    n_points = int(np.prod(dims))
    n_vertices = cage.n_vertices
    strides = _strides(dims)
    unknown = np.flatnonzero(ras.inside)
    n_u = unknown.size
    index = np.full(n_points, -1, dtype=np.int64)
    index[unknown] = np.arange(n_u)
    on_index = np.full(n_points, -1, dtype=np.int64)
    on_index[np.flatnonzero(ras.on_cage)] = np.arange(int(ras.on_cage.sum()))

    c_key, c_theta, c_ids, c_w = _nearest_crossings(ras, strides, dim)

    diag = np.zeros(n_u)
    near = np.zeros(n_u, dtype=bool)
    rows_off, cols_off = [], []
    rhs_rows, rhs_cols, rhs_vals = [], [], []
    for axis in range(dim):
        for direction, sign in ((0, 1), (1, -1)):
            neighbour = unknown + sign * strides[axis]
            key = (unknown * dim + axis) * 2 + direction
            pos = np.searchsorted(c_key, key)
            pos_c = np.minimum(pos, max(c_key.size - 1, 0))
            has_cross = (c_key.size > 0) & (c_key[pos_c] == key) if c_key.size else np.zeros(n_u, bool)
            nb_unknown = index[neighbour] >= 0
            nb_on = on_index[neighbour] >= 0
            ghost_on = ~has_cross & nb_on
            regular = ~has_cross & ~nb_on & nb_unknown
            stray = ~has_cross & ~nb_on & ~nb_unknown
            # regular neighbour: u_j - u_i
            diag[regular] += 1.0
            rows_off.append(np.flatnonzero(regular))
            cols_off.append(index[neighbour[regular]])
            # crossing on the arm: (g - u_i) / theta
            r = np.flatnonzero(has_cross)
            theta = np.maximum(c_theta[pos_c[r]], 1e-12)
            diag[r] += 1.0 / theta
            near[r] = True
            rhs_rows.append(np.repeat(r, c_ids.shape[1]))
            rhs_cols.append(c_ids[pos_c[r]].ravel())
            rhs_vals.append((c_w[pos_c[r]] / theta[:, None]).ravel())
            # neighbour on the cage: theta = 1, g = its boundary value
            r = np.flatnonzero(ghost_on)
            diag[r] += 1.0
            near[r] = True
            o = on_index[neighbour[r]]
            rhs_rows.append(np.repeat(r, ras.on_cage_ids.shape[1]))
            rhs_cols.append(ras.on_cage_ids[o].ravel())
            rhs_vals.append(ras.on_cage_weights[o].ravel())
            # outside neighbour but no crossing found (rounding at a tangency): take the
            # boundary value where the arm, slightly extended, meets the cage.
            if stray.any():
                r = np.flatnonzero(stray)
                _fix_stray(cage, ras, dims, strides, unknown[r], axis, sign, r,
                           diag, near, rhs_rows, rhs_cols, rhs_vals)
    # off-diagonals are all -1 and every regular pair is listed from both ends, so the
    # matrix is exactly symmetric by construction
    rows = np.concatenate(rows_off + [np.arange(n_u)])
    cols = np.concatenate(cols_off + [np.arange(n_u)])
    vals = np.concatenate([-np.ones(rows.size - n_u), diag])
    A = sp.csc_matrix((vals, (rows, cols)), shape=(n_u, n_u))
    # sparse: only unknowns next to the cage have boundary terms (dense, B would be
    # 1.4 GB at 3D level 7; the 3D solver takes it sparse, the 2D one densifies it)
    B = sp.csr_matrix(
        (np.concatenate(rhs_vals), (np.concatenate(rhs_rows), np.concatenate(rhs_cols))),
        shape=(n_u, n_vertices),
    )
    return unknown, A, B, near


def _fix_stray(cage, ras, dims, strides, nodes, axis, sign, r, diag, near,
               rhs_rows, rhs_cols, rhs_vals):
    geo = backend(cage)
    dim = len(dims)
    # positions are needed: recover them from the flat index
    coords = np.stack(np.unravel_index(nodes, tuple(dims), order="F"), axis=1).astype(float)
    origin, spacing = ras._origin, ras._spacing  # set by rasterize_cage
    start = origin + coords * spacing
    end = start.copy()
    end[:, axis] += sign * 1.5 * spacing
    t, ids, w = geo.first_crossing(cage, start, end)
    found = np.isfinite(t)
    theta = np.clip(1.5 * np.where(found, t, 1.0), 1e-12, None)
    diag[r[found]] += 1.0 / theta[found]
    near[r] = True
    rhs_rows.append(np.repeat(r[found], ids.shape[1]))
    rhs_cols.append(ids[found].ravel())
    rhs_vals.append((w[found] / theta[found, None]).ravel())
    # where nothing is found at all the arm is dropped (zero flux); never seen in tests


def rasterize_cage(cage: Cage, grid: "pv.ImageData"):
    """The cage against the grid: (Rasterization, origin, spacing, dims)."""
    origin, spacing, dims = grid_geometry(grid, cage.dim)
    ras = backend(cage).rasterize(cage, origin, spacing, dims)
    ras._origin = origin  # type: ignore[attr-defined]
    ras._spacing = spacing  # type: ignore[attr-defined]
    return ras, origin, spacing, dims


def solve_harmonic(
    cage: Cage,
    grid: "pv.ImageData",
    *,
    solver: str = "auto",
    progress: ProgressCallback | None = None,
    dtype=np.float64,
    block: int | None = None,
    column_solver=None,
) -> "Lattice":
    """Compute harmonic coordinates on ``grid`` into a lean store.

    Writes ``grid.point_data["label"]`` (n_points,) uint8. The coordinates go to a
    :class:`hcvis._engine.store.NodeStore` of ``dtype`` holding the nodes inside the cage and
    on it (the solver writes each block of right-hand sides straight into it). Returns
    the :class:`Lattice` that reads them at nodes and arbitrary points.

    ``column_solver(A, B, out=, out_rows=, block=, progress=)``, when given, solves
    instead of the in-process 3D solver (:func:`hcvis._engine.dask.dask_column_solver`).
    """
    from .solvers import solve_spd
    from .store import NodeStore

    if progress is not None:
        progress(0.0, "finding where the cage cuts the grid")
    ras, origin, spacing, dims = rasterize_cage(cage, grid)
    if progress is not None:
        progress(0.1, "assembling")
    unknown, A, B, near = assemble(cage, ras, dims)
    on = np.flatnonzero(ras.on_cage)
    # disjoint (on the cage is not strictly inside), so the stored nodes are one mask
    # (np.union1d sorts them again: 8 s at level 8)
    node_ids = np.flatnonzero(ras.inside | ras.on_cage)
    store = NodeStore.empty(dims, origin, spacing, cage.vertices, node_ids, dtype=dtype)
    rows_unknown = np.searchsorted(node_ids, unknown)
    if column_solver is not None:
        column_solver(A, B, out=store.values, out_rows=rows_unknown, block=block,
                      progress=progress)
        residual = largest_relative_residual(A, B, store.values, rows_unknown)
        del A
    elif cage.dim == 3 and solver == "auto":
        from .solvers3d import BlockSolver, solve_spd_3d

        system = BlockSolver(A, keep_float64=np.dtype(dtype) != np.float32,
                             progress=None if progress is None
                             else (lambda stage: progress(0.15, stage)))
        if system.vcycle is not None:
            # the multigrid keeps its (reordered) fine matrix: the assembled one goes
            # (level 8: 0.7 GB), and the residual is taken with the kept one
            del A
            A, order = system.vcycle.fine_matrix32, system.vcycle.perm
        else:
            order = None  # a direct factor: the matrix is small next to it
        solve_spd_3d(system, B, progress=progress, out=store.values, out_rows=rows_unknown,
                     block=block)
        del system
        if progress is not None:
            progress(0.97, "measuring the residual")
        residual = largest_relative_residual(
            A, B, store.values, rows_unknown if order is None else rows_unknown[order],
            order=order)
        del A
    else:
        X = solve_spd(A, B.toarray(), method=solver, progress=progress,
                      progress_range=(0.15, 1.0))
        store.values[rows_unknown] = X
        residual = largest_relative_residual(A, B, X, np.arange(len(X)))
        del X, A
    del B
    n_points = int(np.prod(dims))
    if on.size:
        rows_on = np.searchsorted(node_ids, on)
        on_values = np.zeros((on.size, cage.n_vertices))
        np.add.at(
            on_values,
            (np.repeat(np.arange(on.size), ras.on_cage_ids.shape[1]), ras.on_cage_ids.ravel()),
            ras.on_cage_weights.ravel(),
        )
        store.values[rows_on] = on_values
    if progress is not None:
        progress(0.99, "correcting rows (partition of unity, linear reproduction)")
    store.finish()
    assert store.figures is not None  # (finish() measured them)
    store.figures = store.figures.with_residual(residual)
    label = np.full(n_points, LABEL_OUTSIDE, dtype=np.uint8)
    label[unknown] = np.where(near, LABEL_BOUNDARY, LABEL_INSIDE)
    label[on] = LABEL_BOUNDARY
    grid.point_data["label"] = label
    lattice = Lattice(cage, store, origin, spacing, dims, ras)
    if progress is not None:
        progress(1.0, "done")
    return lattice


def largest_relative_residual(A, B, values, rows, *, order=None, block: int = 16) -> float:
    """max over the columns of ||A x - b|| / ||b||, x = ``values[rows]`` as written.

    Parameters
    ----------
    A : (n, n) sparse
        The matrix (any precision; a float32 one gives the float32 product).
    B : (n, N) sparse or dense
        The right-hand sides, in the unknowns' order (``B[order]`` is used when ``order``
        (n,) int reorders them like ``A``'s rows).
    values : (K, N) array
        Where the solution was written; ``rows`` (n,) int are the rows of the unknowns
        in ``A``'s order.

    Columns with ``b = 0`` count their ||A x|| instead. ``block`` columns at a time.
    """
    worst = 0.0
    n_columns = B.shape[1]
    for start in range(0, n_columns, block):
        cols = slice(start, min(n_columns, start + block))
        b = B[:, cols]
        b = np.asarray(b.toarray() if sp.issparse(b) else b, dtype=np.float64)
        if order is not None:
            b = b[order]
        x = np.asarray(values[rows, cols])
        r = np.asarray(A @ x, dtype=np.float64) - b
        norm_b = np.linalg.norm(b, axis=0)
        ratio = np.linalg.norm(r, axis=0) / np.where(norm_b > 0, norm_b, 1.0)
        worst = max(worst, float(ratio.max(initial=0.0)))
    return worst


class Lattice:
    """Reads coordinates off a solved grid at arbitrary points.

    Node values come from a :class:`hcvis._engine.store.NodeStore` (corrected float64 rows);
    re-derives the cut cells from the cage (cheap next to the solve), so loaded fields
    work the same.
    """

    def __init__(self, cage: Cage, store, origin, spacing, dims, ras):
        self.cage = cage
        self.store = store
        self.origin = origin
        self.spacing = spacing
        self.dims = dims
        self.dim = len(dims)
        self.strides = _strides(dims)
        self.geo = backend(cage)
        self._ras = ras
        self._cut: NDArray[np.bool_] | None = None
        self._cell_kinds: NDArray[np.int8] | None = None

    @property
    def cut(self) -> NDArray[np.bool_]:
        """(n_cells,) bool: cells that need the cut-cell path (made on first use)."""
        if self._cut is None:
            self._cut = self._cut_cells(self._ras)
        return self._cut

    @classmethod
    def from_grid(cls, cage: Cage, grid: "pv.ImageData") -> "Lattice":
        """From a grid whose point data holds ``coordinates`` (a loaded ``.vti``)."""
        from .store import NodeStore

        ras, origin, spacing, dims = rasterize_cage(cage, grid)
        values = np.asarray(grid.point_data["coordinates"])
        dtype = np.float32 if values.dtype == np.float32 else np.float64
        store = NodeStore.from_dense(dims, origin, spacing, cage.vertices, values, dtype=dtype)
        return cls(cage, store, origin, spacing, dims, ras)

    @classmethod
    def from_store(cls, cage: Cage, store) -> "Lattice":
        """From a store (a loaded ``.vtkhdf``); the cage cuts are found again."""
        import pyvista as pv

        grid = pv.ImageData(dimensions=tuple(int(d) for d in store.dims) + (1,) * (3 - store.dim),
                            origin=tuple(store.origin) + (0.0,) * (3 - store.dim),
                            spacing=(store.spacing,) * 3)
        ras, origin, spacing, dims = rasterize_cage(cage, grid)
        return cls(cage, store, origin, spacing, dims, ras)

    # -- cells ---------------------------------------------------------------------
    def _corner_offsets(self) -> NDArray[np.int64]:
        corners = np.array(np.meshgrid(*[[0, 1]] * self.dim, indexing="ij")).reshape(self.dim, -1).T
        return corners  # (2**d, d)

    def _cell_slabs(self):
        """Cells a slab of planes of the slowest axis at a time: ``(cells, lower)``.

        ``cells`` is the slice of flat cell indices (x fastest) of the slab, ``lower``
        (n,) int64 the flat node index of each of its cells' lower corner, made by
        broadcasting one axis at a time: no (n_cells, d) index arrays (at level 8 those
        were about 1 GB of temporaries at the first binding).
        """
        cell_dims = [int(c) for c in self.dims - 1]
        plane = int(np.prod(cell_dims[:-1]))
        # lower corners of one plane of cells (x fastest), as a sum of per-axis terms
        in_plane = np.zeros(cell_dims[-2::-1] if self.dim > 1 else (), dtype=np.int64)
        for axis in range(self.dim - 1):
            shape = [1] * (self.dim - 1)
            shape[self.dim - 2 - axis] = cell_dims[axis]
            in_plane = in_plane + (np.arange(cell_dims[axis]) * self.strides[axis]).reshape(shape)
        in_plane = in_plane.ravel()
        planes = max(1, CELLS_PER_SLAB // max(plane, 1))
        slow = self.strides[self.dim - 1]
        for first in range(0, cell_dims[-1], planes):
            last = min(cell_dims[-1], first + planes)
            lower = (np.arange(first, last, dtype=np.int64)[:, None] * slow + in_plane).ravel()
            yield slice(first * plane, last * plane), lower

    def _cut_cells(self, ras) -> NDArray[np.bool_]:
        """(n_cells,) bool: cells where plain multilinear interpolation is not valid."""
        dims, dim = self.dims, self.dim
        cell_dims = dims - 1
        n_cells = int(np.prod(cell_dims))
        cut = np.zeros(n_cells, dtype=bool)
        cut[ras.cut_cells] = True
        # a cell is cut if any corner is not strictly inside while another one is not
        # outside, or if one of its arms meets the cage: every arm belongs to up to
        # 2**(d-1) cells; mark them all.
        known = self.store.known  # inside or on the cage
        strict = ras.inside
        corners = self._corner_offsets() @ self.strides
        for cells, lower in self._cell_slabs():
            all_strict = np.ones(lower.size, dtype=bool)
            any_known = np.zeros(lower.size, dtype=bool)
            for offset in corners:
                node = lower + offset
                all_strict &= strict[node]
                any_known |= known[node]
            cut[cells] |= any_known & ~all_strict
        # arms with crossings
        if ras.arm_node.size:
            an = np.stack(np.unravel_index(ras.arm_node, tuple(dims), order="F"), axis=1)
            others = [a for a in range(dim)]
            for axis in range(dim):
                sel = ras.arm_axis == axis
                if not sel.any():
                    continue
                base = an[sel]
                other_axes = [a for a in others if a != axis]
                for shift in np.array(np.meshgrid(*[[0, -1]] * len(other_axes), indexing="ij")).reshape(len(other_axes), -1).T:
                    c = base.copy()
                    for k, a in enumerate(other_axes):
                        c[:, a] += shift[k]
                    ok = np.all((c >= 0) & (c < cell_dims), axis=1)
                    flat = c[ok] @ _strides(cell_dims)
                    cut[flat] = True
        return cut

    def cell_kinds(self) -> NDArray[np.int8]:
        """(n_cells,) int8: CELL_MULTILINEAR, CELL_OUTSIDE or CELL_OTHER per cell (see
        :meth:`hcvis.CoordinateField.cell_kinds`).

        A cell that is not cut has all its corners strictly inside (the multilinear
        blend of :meth:`interpolate`) or none of them known (outside), so its lower
        corner tells which.
        """
        if self._cell_kinds is None:
            kinds = np.empty(int(np.prod(self.dims - 1)), dtype=np.int8)
            known = self.store.known
            for cells, lower in self._cell_slabs():
                kinds[cells] = np.where(known[lower], CELL_MULTILINEAR, CELL_OUTSIDE)
            kinds[self.cut] = CELL_OTHER
            kinds.setflags(write=False)
            self._cell_kinds = kinds
        return self._cell_kinds

    # -- reading weights -------------------------------------------------------------
    def interpolate(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """(M, N) coordinates at ``points`` (M, d); NaN rows outside the cage."""
        m = len(points)
        n = self.cage.n_vertices
        out = np.full((m, n), np.nan)
        if m == 0:
            return out
        f = (points - self.origin) / self.spacing
        # compare as floats first: far-away (or non-finite) points would overflow int64
        in_grid = np.all((f >= 0) & (f <= self.dims - 1), axis=1)
        f = np.where(in_grid[:, None], f, 0.0)
        # points exactly on the upper grid face belong to the last cell
        cell = np.clip(np.floor(f).astype(np.int64), 0, self.dims - 2)
        frac = f - cell
        cell_dims = self.dims - 1
        flat_cell = cell @ _strides(cell_dims)
        cut = np.zeros(m, dtype=bool)
        cut[in_grid] = self.cut[flat_cell[in_grid]]
        plain = in_grid & ~cut
        if plain.any():
            idx = np.flatnonzero(plain)
            lower = cell[idx] @ self.strides
            acc = np.zeros((idx.size, n))
            for off in self._corner_offsets():
                w = np.prod(np.where(off == 1, frac[idx], 1.0 - frac[idx]), axis=1)
                acc += w[:, None] * self.store.rows(lower + off @ self.strides)
            out[idx] = acc  # NaN where the cell is wholly outside
        if cut.any():
            idx = np.flatnonzero(cut)
            out[idx] = self._interpolate_cut(points[idx], cell[idx])
        return out

    def _boundary_rows(self, ids, weights) -> NDArray[np.float64]:
        rows = np.zeros((len(ids), self.cage.n_vertices))
        np.add.at(rows, (np.repeat(np.arange(len(ids)), ids.shape[1]), ids.ravel()), weights.ravel())
        return rows

    def _interpolate_cut(self, points, cells) -> NDArray[np.float64]:
        out = np.full((len(points), self.cage.n_vertices), np.nan)
        inside = self.geo.contains(self.cage, points)
        if inside.any():
            idx = np.flatnonzero(inside)
            lower = self.origin + cells[idx] * self.spacing
            out[idx] = self._along_axes(points[idx], lower, self.dim)
        return out

    def _along_axes(self, points, lower, n_axes: int) -> NDArray[np.float64]:
        """Values at points of a cell face spanned by axes 0..n_axes-1 (see module doc)."""
        if n_axes == 0:
            node = np.rint((points - self.origin) / self.spacing).astype(np.int64) @ self.strides
            return self.store.rows(node)
        axis = n_axes - 1
        h = self.spacing
        lo_face = points.copy()
        lo_face[:, axis] = lower[:, axis]
        hi_face = points.copy()
        hi_face[:, axis] = lower[:, axis] + h
        dist_lo = points[:, axis] - lower[:, axis]
        dist_hi = lower[:, axis] + h - points[:, axis]
        t_lo, ids_lo, w_lo = self.geo.first_crossing(self.cage, points, lo_face)
        t_hi, ids_hi, w_hi = self.geo.first_crossing(self.cage, points, hi_face)
        result = np.empty((len(points), self.cage.n_vertices))
        # a point on the cage takes the cage's value
        on = (t_lo == 0) | (t_hi == 0)
        if on.any():
            use_lo = t_lo == 0
            ids = np.where(use_lo[:, None], ids_lo, ids_hi)
            w = np.where(use_lo[:, None], w_lo, w_hi)
            result[on] = self._boundary_rows(ids[on], w[on])
        rest = ~on
        if rest.any():
            hit_lo = np.isfinite(t_lo) & rest
            hit_hi = np.isfinite(t_hi) & rest
            d_lo = np.where(hit_lo, np.where(hit_lo, t_lo, 0.0) * dist_lo, dist_lo)
            d_hi = np.where(hit_hi, np.where(hit_hi, t_hi, 0.0) * dist_hi, dist_hi)
            v_lo = np.empty_like(result)
            v_hi = np.empty_like(result)
            if hit_lo.any():
                v_lo[hit_lo] = self._boundary_rows(ids_lo[hit_lo], w_lo[hit_lo])
            face_lo = rest & ~hit_lo
            if face_lo.any():
                v_lo[face_lo] = self._along_axes(lo_face[face_lo], lower[face_lo], axis)
            if hit_hi.any():
                v_hi[hit_hi] = self._boundary_rows(ids_hi[hit_hi], w_hi[hit_hi])
            face_hi = rest & ~hit_hi
            if face_hi.any():
                v_hi[face_hi] = self._along_axes(hi_face[face_hi], lower[face_hi], axis)
            total = d_lo + d_hi
            r = np.flatnonzero(rest)
            # total == 0 cannot happen for a cell of positive size
            a = (d_hi[r] / total[r])[:, None]
            result[r] = a * v_lo[r] + (1.0 - a) * v_hi[r]
        return result
