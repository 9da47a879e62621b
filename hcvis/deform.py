"""Bind a mesh to a coordinate field once, then deform it by moving the cage.

A point p bound to a cage C with coordinates h(p) goes, for a moved cage C', to

    p' = sum_i h_i(p) C'_i  =  p + sum_i h_i(p) (C'_i - C_i)

(the second form uses linear reproduction, sum_i h_i(p) C_i = p, and gives back the
rest mesh bit for bit when C' = C).

The weight store
----------------
A dense (M, N) weight matrix costs M * N * 8 bytes to read on every drag: about 5 ms for
100,000 points and 100 ms for 1,000,000 points with a 64-vertex cage on this project's
machine, too slow for a mouse move. But a grid field's weights are not arbitrary:

* in a cell the cage does not cut, :meth:`hcvis.CoordinateField.weights` is the
  multilinear blend of the cell's 2**dim corner nodes;
* in a cell the cage cuts, it is a combination of the cell's known corner nodes and the
  exact boundary values, which involve only the vertices of the cage edges (faces)
  through the cell. The deformer finds that combination by least squares, cell by cell.

So the deformer stores

* ``node_weights`` : (R, N) dense, the coordinates of the grid nodes the mesh uses, one
  identity row per cage vertex, and (rarely) a point's own weights when neither rule
  above reproduces them (a field of another kind, a point outside the grid);
* ``interpolation`` : (M, R) sparse, about 2**dim entries a row (nothing for a point
  outside the cage);

and deforms with ``p + interpolation @ (node_weights @ (C' - C))``. The dense product has
R rows (grid nodes, not mesh points), the sparse one a handful of entries a row. It is
the same arithmetic as the dense product, not an approximation. Points in cells that
the field reports as multilinear (:meth:`hcvis.CoordinateField.cell_kinds`: every cell
the cage does not cut) get the cell's corner blend directly, which is how the field
itself evaluates them, and points in cells wholly outside are outside, so most points
are bound without evaluating a dense row of weights. Every other point's representation
is checked against the field's own weights to 1e-12, and a point that fails keeps its
own row. The grid-node rows are then corrected by the
least-norm change that makes partition of unity and linear reproduction hold to rounding
at their nodes, so translating, rotating or scaling the cage moves the mesh by the same
transform to about 1e-14 times the cage size, whatever the field's own solver tolerance.
When the mesh has fewer points than the grid nodes it touches, one dense row per point
is smaller, and the deformer stores that instead.

During a drag, when only one or a few vertices moved since the last call, the last result
is updated with those vertices' weight columns ``interpolation @ node_weights[:, i]``
(made once per dragged vertex and kept for the last few): one pass over the points,
nothing else read (:class:`hcvis._engine.carried.CarriedPoints`, which the painters use
too). A full product is made again every ``REFRESH_STEPS`` updates, so rounding never
builds up. This keeps state between calls: a deformer is not meant to be
shared between threads.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Any, Callable, Iterator, Sequence, cast

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from ._files.mesh_files import recompute_normals
from ._engine.binding import (
    MULTILINEAR_TOLERANCE, CellGeometry, check_points, exact_affine, mesh_points,
)
from ._engine.carried import INCREMENTAL_VERTICES, CarriedPoints, blocked_product_t
from ._typing import CELL_MULTILINEAR, CELL_OTHER, CELL_OUTSIDE
from .errors import HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from .animation import Frame, PoseSequence
    from .cage import Cage
    from .distortion import DistortionSummary
    from .field import CoordinateField
    from .green import GreenField
    from .green import GreenBinding

__all__ = ["Deformer"]

#: Points bound per block while binding (bounds the (block, N) dense weights in memory).
_BIND_BLOCK = 32768


class Deformer:
    """A mesh bound to a coordinate field: deform it by moving the cage.

    Parameters
    ----------
    field : hcvis.CoordinateField
        Coordinates of the rest cage (any family).
    mesh : pyvista.DataSet or (M, dim) float
        The points to deform. A 2D cage takes ``z = 0`` meshes (points ``(M, 3)``) or
        ``(M, 2)`` arrays.
    progress : callable, keyword-only, optional
        ``progress(fraction, stage)`` between blocks of points while binding; it may
        raise :class:`hcvis.Cancelled` to stop.
    warn : bool, keyword-only
        Warn when mesh points are outside the cage (default). ``False``: the caller
        reports :attr:`outside` itself (the window's worker thread, where changing the
        warning filters would race with the interface thread's).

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
        Indices of the points outside the cage (sorted).
    node_weights : (R, N) float
        The dense part of the weight store: grid nodes used, then one identity row per
        cage vertex, then points' own rows (see the module's notes).
    interpolation : scipy.sparse.csr_matrix, (M, R)
        The sparse part: ``weights() == interpolation @ node_weights``.
    n_grid_nodes, n_own_rows : int
        How many rows of :attr:`node_weights` are grid nodes, and points' own rows.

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

    def __init__(
        self,
        field: "CoordinateField",
        mesh: "pv.DataSet | ArrayLike",
        *,
        progress: "Callable[[float, str], None] | None" = None,
        warn: bool = True,
    ) -> None:
        from .field import CoordinateField

        if not isinstance(field, CoordinateField):
            raise HcvisInputError(
                "Deformer needs a coordinate field (hcvis.harmonic_field(cage) or "
                f"hcvis.CoordinateField.load(path)), got {type(field).__name__}"
            )
        self.field = field
        self.cage = field.cage
        self.rest_vertices = np.asarray(field.cage.vertices, dtype=np.float64)
        self.mesh, points3 = mesh_points(mesh)
        self.points = check_points(points3, self.cage.dim)
        self.points.setflags(write=False)
        self._z = points3[:, 2].copy() if points3.shape[1] == 3 else None
        # the positions for the last cage, updated in place on a drag
        self._carried = CarriedPoints(self._full_positions, self._column, len(self.points),
                                      self.cage.dim)
        self._columns: dict[int, NDArray[np.float64]] = {}  # weight columns of dragged vertices
        self._scratch_array: NDArray[np.float64] | None = None
        #: What the last :meth:`deformed_mesh` did to the mesh (hcvis.distortion).
        self.last_distortion: "DistortionSummary | None" = None
        #: Green coordinates (family "green") bind vertex *and* face coordinates and
        #: deform with the moved faces' normals: their own store (hcvis.green).
        self._green: "GreenBinding | None" = None
        if field.family == "green":
            self._bind_green(progress)
        else:
            self._bind(progress)
        if self.outside.size and warn:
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
        """R, the rows of the dense part of the weight store (:attr:`node_weights`)."""
        return int(self._node_weights_t.shape[1])

    @property
    def node_weights(self) -> NDArray[np.float64]:
        """(R, N) float, read-only: the dense part of the weight store.

        Kept transposed, (N, R) C-ordered, which makes both products of :meth:`deform`
        and a vertex's weight column contiguous; this is a view.
        """
        return self._node_weights_t.T

    def _set_node_weights(self, rows: NDArray[np.float64]) -> None:
        self._node_weights_t = np.ascontiguousarray(rows.T)
        self._node_weights_t.setflags(write=False)

    # -- binding ----------------------------------------------------------------------
    def _bind_green(self, progress: "Callable[[float, str], None] | None") -> None:
        """Bind every inside point's Green coordinates (closed form, exact at the point):
        phi (M, N) and psi (M, F), kept by a :class:`hcvis.green.GreenBinding`."""
        from .green import GreenBinding

        field = self.field
        n = self.cage.n_vertices
        vertex_rows, face_rows = [], []
        for start in range(0, self.n_points, _BIND_BLOCK):
            if progress is not None:
                progress(start / max(self.n_points, 1), "binding the mesh")
            vertex, face = cast("GreenField", field).green_weights(
                self.points[start : start + _BIND_BLOCK])
            vertex_rows.append(vertex)
            face_rows.append(face)
        vertex = np.concatenate(vertex_rows) if vertex_rows else np.zeros((0, n))
        face = np.concatenate(face_rows) if face_rows else np.zeros((0, 0))
        is_out = np.isnan(vertex).any(axis=1)
        self.outside = np.flatnonzero(is_out)
        self.outside.setflags(write=False)
        inside_rows = np.flatnonzero(~is_out)
        self._green = GreenBinding(self.cage, self.points[inside_rows], vertex[inside_rows],
                                   face[inside_rows])
        self._green_rows = inside_rows
        # the generic store holds the vertex coordinates (weights(), vertex columns)
        self._set_node_weights(vertex[inside_rows])
        self.interpolation = sp.csr_matrix(
            (np.ones(inside_rows.size), (inside_rows, np.arange(inside_rows.size))),
            shape=(self.n_points, inside_rows.size),
        )
        self.n_grid_nodes = 0
        self.n_own_rows = int(inside_rows.size)
        if progress is not None:
            progress(1.0, "binding the mesh")

    def _bind(self, progress: "Callable[[float, str], None] | None") -> None:
        field = self.field
        dim = self.dim
        n = self.cage.n_vertices
        origin, spacing, dims = field.grid_geometry()  # (not field.grid: no dense arrays)
        strides = np.cumprod(np.concatenate([[1], dims[:-1]])).astype(np.int64)
        corners = np.array(np.meshgrid(*[[0, 1]] * dim, indexing="ij")).reshape(dim, -1).T
        geometry = CellGeometry(self.cage, origin, spacing, strides, corners)
        # Cells whose points need no evaluation: the field's weights there are the
        # multilinear blend of the corners (or NaN, outside) by construction.
        cell_kinds = field.cell_kinds()
        cell_strides = np.cumprod(np.concatenate([[1], (dims - 1)[:-1]])).astype(np.int64)

        m = self.n_points
        # sparse part as COO triplets; columns: ("node", grid node id), ("vertex", i)
        # or ("own", j) -- renumbered once every block is bound
        rows_nodes, cols_nodes, vals_nodes = [], [], []
        rows_vertices, cols_vertices, vals_vertices = [], [], []
        own_rows: list[NDArray[np.float64]] = []
        own_index: list[NDArray[np.int64]] = []
        outside: list[NDArray[np.int64]] = []
        # Bind in blocks of points sorted by grid cell, so that every cut cell is
        # handled (one least-squares solve) in as few blocks as possible.
        cell_of = np.floor(np.clip((self.points - origin) / spacing, 0, dims - 2)).astype(np.int64)
        order = np.argsort(cell_of @ strides, kind="stable")
        del cell_of
        for start in range(0, m, _BIND_BLOCK):
            if progress is not None:
                progress(start / m, "binding the mesh")
            stop = min(m, start + _BIND_BLOCK)
            rows = order[start:stop]
            pts = self.points[rows]
            f = (pts - origin) / spacing
            in_grid = np.all((f >= 0) & (f <= dims - 1), axis=1)
            f = np.clip(f, 0, dims - 1)  # far-away points: no overflow below
            cell = np.minimum(np.floor(f).astype(np.int64), dims - 2)
            frac = f - cell
            nodes = np.stack([cell @ strides + off @ strides for off in corners], axis=1)
            nodes = np.where(in_grid[:, None], nodes, 0)
            factors = np.stack(
                [np.prod(np.where(off == 1, frac, 1.0 - frac), axis=1) for off in corners],
                axis=1,
            )
            # 0. whole cells the field vouches for: multilinear rows, or outside
            if cell_kinds is not None:
                kind = np.where(in_grid, cell_kinds[cell @ cell_strides], CELL_OTHER)
                known = kind == CELL_MULTILINEAR
                rows_nodes.append(np.repeat(rows[known], len(corners)))
                cols_nodes.append(nodes[known].ravel())
                vals_nodes.append(factors[known].ravel())
                outside.append(rows[kind == CELL_OUTSIDE])
                todo = np.flatnonzero(kind == CELL_OTHER)
                if todo.size == 0:
                    continue
                rows, pts, in_grid = rows[todo], pts[todo], in_grid[todo]
                cell, nodes, factors = cell[todo], nodes[todo], factors[todo]
            weights = np.asarray(field.weights(pts), dtype=np.float64)
            if weights.shape != (len(pts), n):
                raise HcvisInputError(
                    f"the field gave weights of shape {weights.shape} for {len(pts)} points; "
                    f"expected ({len(pts)}, {n})"
                )
            is_out = np.isnan(weights).any(axis=1)
            outside.append(rows[is_out])
            # 1. plain cells: the weights are the multilinear blend of the corner nodes
            corner_values = field.node_values(nodes.ravel()).reshape(*nodes.shape, n)
            predicted = np.einsum("mk,mkn->mn", factors, corner_values)
            del corner_values
            with np.errstate(invalid="ignore"):
                error = np.abs(predicted - weights).max(axis=1)
            plain = in_grid & ~is_out & np.isfinite(error) & (error <= MULTILINEAR_TOLERANCE)
            rows_nodes.append(np.repeat(rows[plain], len(corners)))
            cols_nodes.append(nodes[plain].ravel())
            vals_nodes.append(factors[plain].ravel())
            # 2. cut cells: the weights combine the known corner nodes and the cage
            #    vertices of the edges (faces) through the cell -- find the combination
            rest = np.flatnonzero(in_grid & ~is_out & ~plain)
            found = np.zeros(len(rest), dtype=bool)
            if rest.size:
                for sel, node_cols, node_coef, vertex_cols, vertex_coef in geometry.combine(
                    cell[rest], weights[rest], field.node_values
                ):
                    found[sel] = True
                    r = rows[rest[sel]]
                    rows_nodes.append(np.repeat(r, node_cols.shape[1]))
                    cols_nodes.append(node_cols.ravel())
                    vals_nodes.append(node_coef.ravel())
                    rows_vertices.append(np.repeat(r, vertex_cols.shape[1]))
                    cols_vertices.append(vertex_cols.ravel())
                    vals_vertices.append(vertex_coef.ravel())
            # 3. anything else keeps its own row of weights
            own = np.zeros(len(pts), dtype=bool)
            own[rest[~found]] = True
            own |= ~in_grid & ~is_out
            own_rows.append(weights[own])
            own_index.append(rows[own])
        self.outside = np.sort(np.concatenate(outside)) if outside else np.zeros(0, np.int64)
        self.outside.setflags(write=False)
        own_index_all = np.concatenate(own_index) if own_index else np.zeros(0, np.int64)
        own_weights = np.concatenate(own_rows) if own_rows else np.zeros((0, n))

        node_ids = np.concatenate(cols_nodes) if cols_nodes else np.zeros(0, dtype=np.int64)
        # the grid nodes used, in increasing order, and each entry's place among them
        # (a mask over the grid's nodes instead of np.unique's sort of every entry)
        is_used = np.zeros(int(np.prod(dims)), dtype=bool)
        is_used[node_ids] = True
        used = np.flatnonzero(is_used)
        place = np.cumsum(is_used, dtype=np.int64) - 1
        compact = place[node_ids]
        del is_used, place
        node_positions = origin + np.stack(
            np.unravel_index(used, tuple(dims), order="F"), axis=1
        ).reshape(-1, dim) * spacing
        # Dense part: the grid nodes used, the cage vertices (identity rows), own rows.
        dense = np.vstack([field.node_values(used), np.eye(n), own_weights])
        positions = np.vstack([node_positions, self.rest_vertices, self.points[own_index_all]])
        self._set_node_weights(exact_affine(dense, positions, self.rest_vertices))

        def cat(parts: Sequence[NDArray[Any]], dtype: type[np.generic]) -> NDArray[Any]:
            return np.concatenate(parts) if parts else np.zeros(0, dtype)

        rows_all = np.concatenate([
            cat(rows_nodes, np.int64), cat(rows_vertices, np.int64), own_index_all
        ])
        cols_all = np.concatenate([
            compact.ravel(),
            len(used) + cat(cols_vertices, np.int64),
            len(used) + n + np.arange(own_index_all.size),
        ])
        vals_all = np.concatenate([
            cat(vals_nodes, np.float64), cat(vals_vertices, np.float64), np.ones(own_index_all.size)
        ])
        self.interpolation = sp.coo_matrix(
            (vals_all, (rows_all, cols_all)), shape=(m, len(dense))
        ).tocsr()
        self.interpolation.sum_duplicates()
        if progress is not None:
            progress(1.0, "binding the mesh")
        self.n_grid_nodes = int(len(used))
        self.n_own_rows = int(own_index_all.size)
        # When the mesh has fewer points than the grid nodes it touches (a small mesh on
        # a fine grid), one dense row per point reads less memory: store that instead.
        inside_rows = np.flatnonzero(np.diff(self.interpolation.indptr) > 0)
        grid_bytes = self.node_weights.nbytes + 12 * self.interpolation.nnz
        point_bytes = inside_rows.size * (8 * n + 12)
        if point_bytes < grid_bytes:
            per_point = np.asarray(self.interpolation[inside_rows] @ self.node_weights)
            self._set_node_weights(
                exact_affine(per_point, self.points[inside_rows], self.rest_vertices)
            )
            self.interpolation = sp.csr_matrix(
                (np.ones(inside_rows.size), (inside_rows, np.arange(inside_rows.size))),
                shape=(m, inside_rows.size),
            )
            self.n_grid_nodes = 0
            self.n_own_rows = int(inside_rows.size)

    # -- deforming --------------------------------------------------------------------
    def deform(
        self, moved_vertices: ArrayLike, *, out: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64]:
        """Positions of the bound points for a moved cage.

        Parameters
        ----------
        moved_vertices : (N, dim) float
            The cage's vertices, moved (same count and order as the rest cage).
        out : (M, dim) float64 array, keyword-only, optional
            Where to write the positions (for instance the points array of the dataset
            being drawn): no new array is made, which on a drag of a large mesh saves an
            allocation and a copy per call.

        Returns
        -------
        (M, dim) float64
            ``sum_i h_i(p) C'_i`` for each point inside; points outside stay put.
            ``out`` when given, else a new array.

        Raises
        ------
        hcvis.CageError
            If ``moved_vertices`` does not match the cage's shape or is not finite.
        hcvis.HcvisInputError
            If ``out`` is not a writable (M, dim) float64 array.
        """
        moved = self.cage.moved(moved_vertices)
        result = self._output(out)
        if self._green is not None:
            return self._deform_green(moved, result)
        if np.array_equal(moved, self.rest_vertices):
            self._carried.forget()  # the rest cage: the rest points, bit for bit
            np.copyto(result, self.points)
            return result
        # a drag updates the kept positions from the moved vertices' columns
        np.copyto(result, self._carried.place(moved))
        return result

    def _full_positions(self, moved: NDArray[np.float64], out: NDArray[np.float64]) -> None:
        """Write ``p + interpolation @ (node_weights @ (C' - C))`` into ``out`` (M, dim)."""
        # (dim, R): node displacements, one contiguous row per axis
        node_displacement = blocked_product_t(
            np.ascontiguousarray((moved - self.rest_vertices).T), self._node_weights_t
        )
        np.copyto(out, self.points)
        for axis in range(out.shape[1]):  # one sparse matrix-vector product per axis:
            # faster than one product with a (R, dim) block (scipy's csr_matvecs)
            out[:, axis] += self.interpolation @ node_displacement[axis]

    def deform_sequence(
        self,
        poses: "Sequence[ArrayLike] | PoseSequence",
        *,
        times: ArrayLike | None = None,
        frames: "int | ArrayLike | None" = None,
        interpolation: str = "linear",
        out: NDArray[np.float64] | None = None,
    ) -> "Iterator[Frame]":
        """The bound points frame after frame, the cage interpolated between ``poses``.

        Bound once (this deformer); each frame is one :meth:`deform` of that frame's
        interpolated cage. See :func:`hcvis.animation.deform_sequence` for the
        parameters (``times`` of the keyframes, ``frames`` as a count or times,
        ``interpolation`` ``"linear"`` or ``"catmull-rom"``, ``out`` to deform in place).

        Yields
        ------
        hcvis.animation.Frame
            ``index``, ``time``, ``cage_vertices`` (N, dim) and ``points`` (M, dim).

        Examples
        --------
        >>> import numpy as np, hcvis
        >>> cage = hcvis.Cage([[0, 0], [2, 0], [2, 1], [0, 1]])
        >>> d = hcvis.Deformer(hcvis.harmonic_field(cage, level=5), [[1.0, 0.5]])
        >>> walk = [cage.vertices, cage.vertices + [1.0, 0.0]]
        >>> [round(float(f.points[0, 0]), 9) for f in d.deform_sequence(walk, frames=3)]
        [1.0, 1.5, 2.0]
        """
        from .animation import deform_sequence

        return deform_sequence(self, poses, times=times, frames=frames,
                               interpolation=interpolation, out=out)

    def _deform_green(self, moved: NDArray[np.float64], result: NDArray[np.float64]) -> NDArray[np.float64]:
        """Green coordinates: sum phi_i v'_i + sum psi_j s_j n'_j at the inside points,
        the rest points bit for bit for the rest cage; points outside stay put."""
        assert self._green is not None
        np.copyto(result, self.points)
        if np.array_equal(moved, self.rest_vertices):
            return result
        rows = self._green_rows
        if rows.size == self.n_points:
            return self._green.deform(moved, result)
        inside = self._scratch()[: rows.size]
        result[rows] = self._green.deform(moved, inside)
        return result

    def _output(self, out: NDArray[np.float64] | None) -> NDArray[np.float64]:
        shape = (self.n_points, self.dim)
        if out is None:
            return np.empty(shape)
        if (
            not isinstance(out, np.ndarray)
            or out.shape != shape
            or out.dtype != np.float64
            or not out.flags.writeable
        ):
            raise HcvisInputError(
                f"out must be a writable {shape} float64 array, got "
                f"{getattr(out, 'shape', type(out).__name__)} "
                f"{getattr(out, 'dtype', '')}".rstrip()
            )
        return out

    def _scratch(self) -> NDArray[np.float64]:
        """An (M, dim) float64 work array for drag updates, made once."""
        if self._scratch_array is None:
            self._scratch_array = np.empty((self.n_points, self.dim))
        return self._scratch_array

    def _column(self, vertex: int) -> NDArray[np.float64]:
        """(M,) float: the bound weight of cage vertex ``vertex`` at every point (cached
        for the few vertices dragged last)."""
        columns = self._columns
        column = columns.pop(vertex, None)
        if column is None:
            column = self.interpolation @ self._node_weights_t[vertex]
            if len(columns) >= INCREMENTAL_VERTICES:
                columns.pop(next(iter(columns)))  # the least recently used
        columns[vertex] = column  # most recently used last
        return column

    def deformed_mesh(self, moved_vertices: ArrayLike) -> "pv.DataSet":
        """A copy of the mesh (same connectivity and arrays) with the deformed points.

        Point and cell ``Normals`` are recomputed for the deformed shape
        (:func:`hcvis._files.mesh_files.recompute_normals`); a mesh read from an OBJ keeps its
        records, so :func:`hcvis.io.write_mesh` writes it back line for line.

        Points are ``(M, 3)``; for a 2D cage the mesh's ``z`` is kept. When an array was
        bound, the result is a :class:`pyvista.PolyData` point cloud. Image and
        rectilinear grids become structured grids (their points are implicit).

        The copy also carries what the deformation did (:mod:`hcvis.distortion`):
        ``point_data["displacement"]`` (M, 3), and for polygon faces
        ``cell_data["area_ratio"]`` and ``cell_data["angle_distortion"]`` (degrees);
        :attr:`last_distortion` sums them up.
        """
        import pyvista as pv

        from .distortion import add_distortion_arrays

        new = self.deform(moved_vertices)
        rest = self._rest_points3()
        if new.shape[1] == 2:
            new = np.column_stack([new, rest[:, 2]])
        out: pv.DataSet
        if self.mesh is None:
            out = pv.PolyData(new)
        else:
            mesh: pv.DataSet = self.mesh
            if isinstance(mesh, (pv.ImageData, pv.RectilinearGrid)):
                mesh = mesh.cast_to_structured_grid()
            out = mesh.copy(deep=True)
            out.points = new
            recompute_normals(out)  # normals follow the posed shape; other arrays are kept
        self.last_distortion = add_distortion_arrays(out, rest)
        return out

    def _rest_points3(self) -> NDArray[np.float64]:
        """(M, 3) float: the rest points with their z (0 for 2D arrays)."""
        if self.points.shape[1] == 3:
            return np.asarray(self.points)
        z = self._z if self._z is not None else np.zeros(self.n_points)
        return np.column_stack([self.points, z])

    def weights(self) -> NDArray[np.float64]:
        """(M, N) float: the bound weights of every point, dense (zero rows outside).

        ``deform(C')`` equals ``points + weights() @ (C' - C)``; the weights equal the
        field's (:meth:`hcvis.CoordinateField.weights`) up to rounding and the
        affine-exactness correction. Memory: M * N * 8 bytes.
        """
        return np.asarray(self.interpolation @ self.node_weights)

    # -- notebooks ----------------------------------------------------------------------
    def plot(
        self,
        moved: ArrayLike | None = None,
        *,
        vertex: int = 0,
        cmap: str | None = None,
        isolines: "int | list[float] | None" = None,
        mesh_colouring: str | None = None,
        plotter: "pv.BasePlotter | None" = None,
        show: bool = True,
        **pyvista_kwargs: Any,
    ) -> Any:
        """Draw the bound mesh deformed by ``moved``, over coordinate ``vertex``.

        The same picture as ``hcvis render SCENE`` and the window
        (:class:`hcvis.scene.Scene`, :mod:`hcvis.plotting`); this binding is used as it is.

        Parameters
        ----------
        moved : (N, dim) float, optional
            Moved cage vertices (default: the rest cage).
        vertex : int, keyword-only
            The cage vertex whose coordinate is drawn.
        cmap, isolines, mesh_colouring : keyword-only, optional
            View settings as for ``hcvis render`` (``mesh_colouring``: ``"displacement"``,
            ``"area_ratio"`` or ``"angle_distortion"`` colours the mesh by the pose).
        plotter : pyvista.BasePlotter, keyword-only, optional
            Draw on it and return it (not shown).
        show : bool, keyword-only
            False: return the new plotter without showing it.
        **pyvista_kwargs
            ``pv.Plotter`` and ``Plotter.show`` options.

        Returns
        -------
        What ``Plotter.show`` returns, or the plotter (``show=False``, or ``plotter``).
        """
        from .plotting import plot_deformer

        return plot_deformer(self, moved=moved, vertex=vertex, cmap=cmap, isolines=isolines,
                             mesh_colouring=mesh_colouring, plotter=plotter, show=show,
                             **pyvista_kwargs)

    @property
    def nbytes(self) -> int:
        """Bytes held by the binding (node weights and the sparse interpolation)."""
        sparse = self.interpolation
        return int(self.node_weights.nbytes + sparse.data.nbytes + sparse.indices.nbytes
                   + sparse.indptr.nbytes)

    def _summary(self) -> list[tuple[str, str]]:
        from ._html import format_bytes

        field = self.field
        mesh = "an array of points" if self.mesh is None else (
            f"{type(self.mesh).__name__}, {self.mesh.n_cells} cells")
        rows = [
            ("bound points", str(self.n_points)),
            ("outside the cage", f"{self.outside.size} (stay put; Deformer.outside)"),
            ("mesh", mesh),
            ("cage", f"{self.cage.dim}D, {self.cage.n_vertices} vertices"),
            ("field", f"{field.family}, level {field.level}"),
            ("memory", format_bytes(self.nbytes)),
        ]
        if self.last_distortion is not None:
            rows.append(("last pose", self.last_distortion.line()))
        return rows

    def __repr__(self) -> str:
        from ._html import format_bytes

        return (
            f"Deformer({self.n_points} points bound to {self.cage.n_vertices} vertices, "
            f"{self.outside.size} outside, {self.field.family} level {self.field.level}, "
            f"{format_bytes(self.nbytes)})"
        )

    def _repr_html_(self) -> str:
        from ._html import html_table

        return html_table("hcvis.Deformer", self._summary())
