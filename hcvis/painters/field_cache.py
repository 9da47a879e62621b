"""What the 2D painter derives from one field, computed once: :class:`FieldCache`.

Extrapolated values on the rings of outside nodes next to the cage (so the texture and
the isolines reach the cage), the dominant-vertex and partition-of-unity-error views, the
isolines clipped to the cage, the triangulated cage polygon the field is drawn on, and
the exact signed distance and nearest-edge weights those need.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._typing import LABEL_INSIDE
from .base import POU_ERROR_FLOOR, xyz

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = ["FieldCache", "extrapolation_operator", "signed_depth", "edge_weights"]


class FieldCache:
    """What the painter derives from one field, computed once.

    The outside nodes next to the cage get values extrapolated from the inside (a
    sparse linear operator ``fill`` applied to a coordinate column), so that the
    texture's bilinear interpolation and the contour filter see the field continue
    smoothly up to (and a little past) the cage; the polygon clip and the isolines'
    clip then cut exactly at the cage.
    """

    def __init__(self, field: Any) -> None:
        self.field = field
        grid = field.grid
        self.dims = tuple(int(d) for d in grid.dimensions)
        self.origin = np.asarray(grid.origin, dtype=np.float64)
        self.spacing = float(grid.spacing[0])
        self.coordinates = np.asarray(grid.point_data["coordinates"])
        self.inside = ~np.isnan(self.coordinates[:, 0])
        self.fill, self.filled_mask = extrapolation_operator(self.inside, (self.dims[0], self.dims[1]))
        self._contour_grid: Any = None
        self._contour: Any = None
        self._filled_index: int | None = None
        self._filled_values: NDArray[np.float64] | None = None
        self._clear: NDArray[np.bool_] | None = None

    def filled(self, index: int) -> NDArray[np.float64]:
        """(n_points,) float: coordinate ``index``, extrapolated a little outside.

        Nodes that stay outside are set to -1 (below any colour or isoline in [0, 1]).
        """
        if self._filled_index == index and self._filled_values is not None:
            return self._filled_values  # colours and isolines ask for the same column
        column = self.coordinates[:, index]
        column = np.where(self.inside, column, 0.0)
        values = self.fill @ column
        values[~self.filled_mask] = -1.0
        self._filled_index, self._filled_values = index, values
        return values

    def _clear_cells(self) -> NDArray[np.bool_]:
        """(nx - 1, ny - 1) bool: grid cells whose four corners are LABEL_INSIDE nodes.

        No cage edge enters such a cell (every arm between its corners is free of the
        cage, and an edge entering the cell would cross one), so isoline points in it
        are inside the cage without testing.
        """
        if self._clear is None:
            nx, ny = self.dims[:2]
            label = np.asarray(self.field.grid.point_data["label"]).reshape((nx, ny), order="F")
            inside = label == LABEL_INSIDE
            self._clear = inside[:-1, :-1] & inside[1:, :-1] & inside[:-1, 1:] & inside[1:, 1:]
        return self._clear

    def _depth(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Signed distance to the cage, exact near it; +1 for points in clear cells."""
        nx, ny = self.dims[:2]
        cell = np.floor((points - self.origin[:2]) / self.spacing).astype(np.intp)
        i = np.clip(cell[:, 0], 0, nx - 2)
        j = np.clip(cell[:, 1], 0, ny - 2)
        clear = self._clear_cells()[i, j]
        depth = np.ones(len(points))
        near = ~clear
        if near.any():
            depth[near] = signed_depth(points[near], self.field.cage.vertices)
        return depth

    def dominant(self) -> NDArray[np.float64]:
        """(n_points,) float: index of the largest coordinate (nearest inside outside)."""
        if not hasattr(self, "_dominant"):
            values = np.nan_to_num(self.coordinates, nan=-1.0)
            best = values.argmax(axis=1).astype(np.float64)
            # spread to the filled ring: the extrapolated coordinates' argmax
            ring = self.filled_mask & ~self.inside
            if ring.any():
                extrapolated = self.fill[ring] @ np.nan_to_num(self.coordinates, nan=0.0)
                best[ring] = np.asarray(extrapolated).argmax(axis=1)
            self._dominant = best
        return self._dominant

    def pou_error_log10(self) -> NDArray[np.float64]:
        """(n_points,) float: log10 |sum_i h_i - 1| (floored), outside extended."""
        if not hasattr(self, "_pou"):
            error = np.abs(np.nansum(self.coordinates, axis=1) - 1.0)
            logged = np.log10(np.maximum(error, 10.0**POU_ERROR_FLOOR))
            logged[~self.inside] = POU_ERROR_FLOOR
            out = self.fill @ logged
            out[~self.filled_mask] = POU_ERROR_FLOOR
            self._pou = out
        return self._pou

    def isolines(self, index: int, values: NDArray[np.float64], *, z: float) -> "pv.PolyData":
        """Isolines of coordinate ``index`` at ``values``, clipped to the cage, at height z."""
        import pyvista as pv

        from vtkmodules.vtkFiltersCore import vtkFlyingEdges2D

        if self._contour_grid is None:
            grid = pv.ImageData(
                dimensions=self.dims, origin=tuple(self.origin), spacing=(self.spacing,) * 3
            )
            grid.point_data["value"] = np.zeros(grid.n_points)
            grid.point_data.active_scalars_name = "value"
            contour = vtkFlyingEdges2D()  # pyvista's contour filter for 2D images
            contour.SetInputData(grid)
            contour.ComputeScalarsOn()  # each line carries its value (for its colour)
            self._contour_grid, self._contour = grid, contour
        grid, contour = self._contour_grid, self._contour
        grid.point_data["value"][:] = self.filled(index)
        grid.GetPointData().GetArray("value").Modified()
        contour.SetNumberOfContours(len(values))
        for k, value in enumerate(values):
            contour.SetValue(k, float(value))
        contour.Update()
        lines = pv.wrap(contour.GetOutput()).copy(deep=False)
        if lines.n_points == 0:
            return pv.PolyData()
        depth = self._depth(np.asarray(lines.points)[:, :2])
        if depth.min() >= 0.0:
            clipped = lines
        else:
            from vtkmodules.vtkFiltersCore import vtkClipPolyData

            lines.point_data["cage_depth"] = depth
            lines.point_data.active_scalars_name = "cage_depth"
            clip = vtkClipPolyData()  # keeps depth >= 0, cutting segments at depth 0
            clip.SetInputData(lines)
            clip.SetValue(0.0)
            clip.Update()
            clipped = pv.wrap(clip.GetOutput())
        if clipped.n_points:
            clipped.points[:, 2] = z
        values_on_lines = np.array(clipped.point_data["value"]) if clipped.n_points else None
        clipped.clear_data()
        if values_on_lines is not None:
            clipped.point_data["isoline_value"] = values_on_lines
        return clipped

    def empty_texture(self, factor: int = 1) -> "pv.ImageData":
        """An RGBA image (uint8, all zero) with ``factor`` texels a grid cell."""
        import pyvista as pv

        image = pv.ImageData(dimensions=self.texture_dims(factor))
        image.point_data["rgba"] = np.zeros((image.n_points, 4), dtype=np.uint8)
        image.point_data.active_scalars_name = "rgba"
        return image

    def weights_at(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """(M, N) coordinates of rest points inside or on the cage.

        Points the field calls outside (on the cage up to rounding) get the boundary
        values of the nearest cage edge, so every row is a valid set of weights.
        """
        weights = np.asarray(self.field.weights(points), dtype=np.float64)
        bad = np.isnan(weights).any(axis=1)
        if bad.any():
            weights[bad] = edge_weights(points[bad], self.field.cage.vertices)
        return weights

    def field_surface(self, z: float) -> "pv.PolyData":
        """The rest cage's inside as triangles, texture-mapped onto the grid image.

        The triangles have points along the cage's edges and on a grid inside (about
        48 along the longest side), so the surface can be carried along by a moved
        cage (``surface_weights @ moved_vertices``) and still look smooth; their rest
        positions are ``surface_rest``. Falls back to the bare polygon (which cannot
        follow the cage smoothly) if the constrained triangulation fails.
        """
        surface = None
        try:
            surface = self._fine_triangulation(z)
        except Exception:  # pragma: no cover - VTK's Delaunay failing on odd input
            surface = None
        if surface is None:
            surface = self._polygon_triangulation(z)
        xy = np.array(surface.points)[:, :2]
        self.surface_rest = xy
        self.surface_weights = self.weights_at(xy)
        self._set_texture_coordinates(surface)
        return surface

    def _fine_triangulation(self, z: float) -> "pv.PolyData | None":
        import pyvista as pv

        vertices = self.field.cage.vertices
        ccw = vertices if self.field.cage.signed_area > 0 else vertices[::-1]
        lower, upper = vertices.min(axis=0), vertices.max(axis=0)
        step = max(float((upper - lower).max()) / 48.0, self.spacing)
        ring = []
        for a, b in zip(ccw, np.roll(ccw, -1, axis=0)):
            pieces = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
            ring.append(a + (np.arange(pieces) / pieces)[:, None] * (b - a))
        boundary = np.vstack(ring)
        xs = np.arange(lower[0] + step / 2, upper[0], step)
        ys = np.arange(lower[1] + step / 2, upper[1], step)
        inner = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
        inner = inner[signed_depth(inner, vertices) > 0.4 * step]
        m = len(boundary)
        outline = pv.PolyData(xyz(boundary, z), faces=np.r_[m, np.arange(m)])
        cloud = pv.PolyData(xyz(np.vstack([boundary, inner]), z))
        surface = cloud.delaunay_2d(edge_source=outline)
        if surface.n_cells == 0 or surface.n_points != len(cloud.points):
            return None
        centres = np.asarray(surface.cell_centers().points)[:, :2]
        if (signed_depth(centres, vertices) < 0).any():
            return None  # a constraint was not recovered: triangles outside the cage
        surface.clear_data()
        return surface

    def _polygon_triangulation(self, z: float) -> "pv.PolyData":
        import pyvista as pv
        from vtkmodules.vtkFiltersGeneral import vtkContourTriangulator

        vertices = self.field.cage.vertices
        n = len(vertices)
        outline = pv.PolyData(xyz(vertices, z), lines=np.r_[n + 1, np.arange(n), 0])
        triangulator = vtkContourTriangulator()
        triangulator.SetInputData(outline)
        triangulator.Update()
        return pv.wrap(triangulator.GetOutput())

    def _set_texture_coordinates(self, surface: "pv.PolyData") -> None:
        surface.active_texture_coordinates = self.texture_coordinates(1)

    def texture_dims(self, factor: int) -> tuple[int, int, int]:
        """Dimensions of a texture with ``factor`` texels per grid cell along each axis."""
        nx, ny = self.dims[:2]
        return (factor * (nx - 1) + 1, factor * (ny - 1) + 1, 1)

    def texture_coordinates(self, factor: int) -> NDArray[np.float64]:
        """(M, 2) texture coordinates of the surface's rest points for a texture of
        ``factor`` texels a cell (texel k sits on the grid at k / factor cells)."""
        tx, ty, _ = self.texture_dims(factor)
        step = self.spacing / factor
        xy = self.surface_rest
        # texel k's centre is at texture coordinate (k + 0.5) / n
        s = ((xy[:, 0] - self.origin[0]) / step + 0.5) / tx
        t = ((xy[:, 1] - self.origin[1]) / step + 0.5) / ty
        return np.c_[s, t]

    def dominant_fine(self, factor: int) -> NDArray[np.float64]:
        """Dominant vertex on a texture ``factor`` times finer than the grid.

        In each cell the candidates are the dominant vertices of its four corners; at
        each fine texel the candidates' coordinates are interpolated bilinearly and the
        largest wins, so region borders are smooth to 1/factor of a cell rather than
        stair steps of whole cells. Returns (n_texels,) float, x-fastest.
        """
        cached = getattr(self, "_dominant_fine", None)
        if cached is not None and cached[0] == factor:
            return cached[1]
        nx, ny = self.dims[:2]
        coarse = self.dominant().astype(np.intp).reshape((nx, ny), order="F")
        filled = np.asarray(self.fill @ np.where(self.inside[:, None], self.coordinates, 0.0))
        filled = filled.reshape((nx, ny, -1), order="F")
        corners = ((0, 0), (1, 0), (0, 1), (1, 1))
        cand = np.stack([coarse[di : nx - 1 + di, dj : ny - 1 + dj] for di, dj in corners],
                        axis=-1)  # (nx-1, ny-1, 4) candidate vertices a cell
        ii, jj = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
        values = np.stack(
            [np.take_along_axis(filled[ii + di, jj + dj], cand, axis=-1) for di, dj in corners],
            axis=-2,
        )  # (nx-1, ny-1, 4 corners, 4 candidates)
        tx, ty, _ = self.texture_dims(factor)
        result = np.empty((tx, ty))
        for a in range(factor + 1):
            for b in range(factor + 1):
                u, v = a / factor, b / factor
                w = np.array([(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v])
                inter = np.einsum("k,xykc->xyc", w, values)
                best = np.take_along_axis(cand, inter.argmax(axis=-1)[..., None], axis=-1)[..., 0]
                # texel (factor * i + a, factor * j + b) of cell (i, j); a = factor is
                # the next cell's a = 0 (same value at the shared edge)
                result[a : factor * (nx - 1) + a : factor, b : factor * (ny - 1) + b : factor] = best
        self._dominant_fine = (factor, result.ravel(order="F"))
        return self._dominant_fine[1]


def extrapolation_operator(
    inside: NDArray[np.bool_], dims: tuple[int, int]
) -> tuple[Any, NDArray[np.bool_]]:
    """Sparse (n, n) operator giving inside values, extrapolated values on two outside rings.

    Ring 1 (outside nodes with an inside neighbour along a grid line): the average over
    such neighbours a (with the next node b along the same line) of ``2 v_a - v_b``
    when b is inside, else ``v_a``: linear extrapolation, exact for linear fields.
    Ring 2 (outside nodes with a ring-1 or inside node among their 8 neighbours): the
    average of those neighbours' values. Returns the operator and the mask of nodes it
    gives a value.
    """
    import scipy.sparse as sp

    nx, ny = dims
    n = nx * ny
    idx = np.arange(n).reshape((nx, ny), order="F")
    inside2 = inside.reshape((nx, ny), order="F")

    def shifted(array: NDArray[Any], di: int, dj: int, fill: Any) -> NDArray[Any]:
        """array[i + di, j + dj] with ``fill`` off the grid."""
        out = np.full_like(array, fill)
        src_i = slice(max(di, 0), nx + min(di, 0))
        dst_i = slice(max(-di, 0), nx + min(-di, 0))
        src_j = slice(max(dj, 0), ny + min(dj, 0))
        dst_j = slice(max(-dj, 0), ny + min(-dj, 0))
        out[dst_i, dst_j] = array[src_i, src_j]
        return out

    rows, cols, vals = [idx[inside2]], [idx[inside2]], [np.ones(int(inside.sum()))]
    # ring 1
    count = np.zeros((nx, ny))
    terms: list[tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]] = []
    for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        a_in = shifted(inside2, di, dj, False) & ~inside2
        b_in = shifted(inside2, 2 * di, 2 * dj, False) & a_in
        a_idx = shifted(idx, di, dj, -1)
        b_idx = shifted(idx, 2 * di, 2 * dj, -1)
        count += a_in
        terms.append((a_in, a_idx, b_idx, b_in))
    ring1 = count > 0
    r1_rows, r1_cols, r1_vals = [], [], []
    for a_in, a_idx, b_idx, b_in in terms:
        w = np.where(ring1, 1.0 / np.maximum(count, 1), 0.0)
        sel = a_in
        r1_rows.append(idx[sel])
        r1_cols.append(a_idx[sel])
        r1_vals.append(np.where(b_in[sel], 2.0, 1.0) * w[sel])
        sel_b = b_in
        r1_rows.append(idx[sel_b])
        r1_cols.append(b_idx[sel_b])
        r1_vals.append(-w[sel_b])
    base = sp.csr_matrix(
        (np.concatenate(vals + r1_vals), (np.concatenate(rows + r1_rows),
                                          np.concatenate(cols + r1_cols))),
        shape=(n, n),
    )
    # ring 2: average of known 8-neighbours
    known = inside2 | ring1
    count2 = np.zeros((nx, ny))
    r2_rows, r2_cols = [], []
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == 0 and dj == 0:
                continue
            k = shifted(known, di, dj, False) & ~known
            count2 += k
            r2_rows.append(idx[k])
            r2_cols.append(shifted(idx, di, dj, -1)[k])
    ring2 = count2 > 0
    r2_rows_a = np.concatenate(r2_rows)
    r2_cols_a = np.concatenate(r2_cols)
    weights = 1.0 / count2.ravel(order="F")[r2_rows_a] if r2_rows_a.size else np.empty(0)
    average = sp.csr_matrix((weights, (r2_rows_a, r2_cols_a)), shape=(n, n))
    fill = (base + average @ base).tocsr()
    mask = (known | ring2).ravel(order="F")
    return fill, mask


def edge_weights(points: NDArray[np.float64], polygon: NDArray[np.float64]) -> NDArray[np.float64]:
    """(P, N) boundary weights at the point of the nearest polygon edge (linear on it)."""
    p = np.asarray(points, dtype=np.float64)
    a = np.asarray(polygon, dtype=np.float64)
    n = len(a)
    b = np.roll(a, -1, axis=0)
    ab = (b - a)[None]
    aq = p[:, None, :] - a[None]
    t = np.clip((aq * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0.0, 1.0)
    distance = ((aq - t[..., None] * ab) ** 2).sum(-1)
    edge = distance.argmin(axis=1)
    te = t[np.arange(len(p)), edge]
    weights = np.zeros((len(p), n))
    weights[np.arange(len(p)), edge] = 1.0 - te
    weights[np.arange(len(p)), (edge + 1) % n] += te
    return weights


def signed_depth(points: NDArray[np.float64], polygon: NDArray[np.float64]) -> NDArray[np.float64]:
    """(P,) float: distance of each point to the polygon, positive inside, negative outside."""
    p = np.asarray(points, dtype=np.float64)
    a = np.asarray(polygon, dtype=np.float64)
    b = np.roll(a, -1, axis=0)
    out = np.empty(len(p))
    chunk = max(1, 2_000_000 // max(len(a), 1))
    for start in range(0, len(p), chunk):
        q = p[start : start + chunk, None, :]
        ab = (b - a)[None]
        aq = q - a[None]
        t = np.clip((aq * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0.0, 1.0)
        d = np.sqrt(((aq - t[..., None] * ab) ** 2).sum(-1)).min(axis=1)
        # even-odd rule: count edges crossed by a ray towards +x
        ya, yb = a[None, :, 1], b[None, :, 1]
        y = q[..., 1]
        straddle = (ya > y) != (yb > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = a[None, :, 0] + (y - ya) * (b[None, :, 0] - a[None, :, 0]) / (yb - ya)
        inside = (straddle & (q[..., 0] < x_cross)).sum(axis=1) % 2 == 1
        out[start : start + chunk] = np.where(inside, d, -d)
    return out
