"""What the 3D painter cuts from a field, with no plotter: slices and isosurfaces clipped
to the cage, the weights at their points, the grid nodes near the slices, and a vertex's
region of influence.

:func:`cut_slices` makes the three grid planes through a point, each cut exactly to the
inside of the rest cage; :func:`isosurfaces` the surfaces where one coordinate has given
values, cut the same way. :func:`weights_up_to_the_cage` reads every coordinate at their
points (the cage's own values where a point sits on it), so the painter changes only
scalars afterwards. :func:`region_of_influence` says where the slices that follow the
selected vertex cross and how far its colour range goes; :func:`label_planes` gives the
grid nodes of the three grid planes nearest the slices with their labels.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = [
    "INFLUENCE_SHARE",
    "SliceCutter",
    "cage_surface",
    "contour_lines",
    "cut_slices",
    "fill_outside",
    "isosurfaces",
    "label_planes",
    "nice_ceiling",
    "region_of_influence",
    "slice_weights",
    "weights_up_to_the_cage",
]

#: The region of influence of vertex i: the inside grid nodes where its coordinate is at
#: least this share of its largest value inside the cage. The slices that follow the
#: selection cross at the node of that region farthest from its border.
INFLUENCE_SHARE = 0.1
#: A point within this share of a cell of a grid node is read as that node
#: (:func:`slice_weights`): a slice's points are the grid's nodes up to rounding.
NODE_TOLERANCE = 1e-9


def region_of_influence(field: Any, index: int) -> tuple[NDArray[np.float64] | None, float]:
    """(origin, top): where the slices through vertex ``index``'s region cross, and the
    top of its colour range.

    The region is the inside grid nodes where h_index is at least
    :data:`INFLUENCE_SHARE` of its largest value inside the cage; ``origin`` (3,) float
    is its node farthest from the region's border (among equally deep ones, the larger
    coordinate), or None when no node is inside. ``top`` is that largest value rounded
    up by :func:`nice_ceiling` (1 when nothing is inside).
    """
    from scipy import ndimage

    from ..field import LABEL_INSIDE

    grid = field.grid
    dims = tuple(int(d) for d in grid.dimensions)
    values = np.asarray(field.coordinate(index), dtype=np.float64).reshape(dims, order="F")
    inside = np.asarray(grid.point_data["label"]).reshape(dims, order="F") == LABEL_INSIDE
    inside &= np.isfinite(values)
    if not inside.any():
        return None, 1.0
    largest = float(values[inside].max())
    top = nice_ceiling(largest)
    region = inside & (values >= INFLUENCE_SHARE * largest)
    # the region's box, one node wider, so its border counts as outside
    nz = np.nonzero(region)
    low = [max(int(a.min()) - 1, 0) for a in nz]
    high = [min(int(a.max()) + 2, d) for a, d in zip(nz, dims)]
    box = tuple(slice(lo, hi) for lo, hi in zip(low, high))
    padded = np.pad(region[box], 1)
    depth = ndimage.distance_transform_edt(padded)[1:-1, 1:-1, 1:-1]
    # deepest node; among equally deep ones the larger coordinate
    score = depth + 1e-6 * np.where(region[box], values[box], 0.0)
    k = np.unravel_index(int(np.argmax(score)), score.shape)
    ijk = np.array([k[a] + low[a] for a in range(3)], dtype=np.float64)
    origin = np.asarray(grid.origin, dtype=np.float64) + float(grid.spacing[0]) * ijk
    return origin, top


def cut_slices(field: Any, at: ArrayLike) -> "pv.PolyData":
    """The three grid planes through ``at`` ((3,) float, normal to x, y and z), each cut
    to the inside of the field's cage, merged into one triangle surface with no data.

    The painter uses :class:`SliceCutter`, which makes the same planes faster; this is
    the straightforward way (each plane's every node's distance to the cage).
    """
    import pyvista as pv

    surface_of_cage = cage_surface(field.cage)
    at = np.asarray(at, dtype=np.float64)
    pieces = [_cut_plane(field, axis, float(at[axis]), surface_of_cage) for axis in range(3)]
    pieces = [piece for piece in pieces if piece.n_points]
    if not pieces:
        return pv.PolyData()
    merged = pieces[0].merge(pieces[1:]) if len(pieces) > 1 else pieces[0]
    merged = merged.extract_surface(
        pass_pointid=False, pass_cellid=False, algorithm="dataset_surface"
    ).triangulate()
    merged.clear_data()
    return merged


def _cut_plane(field: Any, axis: int, position: float, surface_of_cage: Any) -> "pv.PolyData":
    """The grid plane ``x[axis] == position`` over the field's grid, cut to the inside
    of ``surface_of_cage`` (the cage as a surface) at its implicit distance 0."""
    import pyvista as pv

    grid = field.grid
    origin = np.asarray(grid.origin, dtype=np.float64)
    spacing = float(grid.spacing[0])
    dims = np.asarray(grid.dimensions)
    others = [a for a in range(3) if a != axis]
    size = [1, 1, 1]
    size[others[0]], size[others[1]] = int(dims[others[0]]), int(dims[others[1]])
    plane_origin = origin.copy()
    plane_origin[axis] = position
    plane = pv.ImageData(dimensions=size, spacing=(spacing,) * 3, origin=plane_origin)
    surface = plane.extract_surface(pass_pointid=False, pass_cellid=False, algorithm="dataset_surface").triangulate()
    surface = surface.compute_implicit_distance(surface_of_cage)
    cut = surface.clip_scalar(scalars="implicit_distance", value=0.0, invert=True)
    cut = cut.extract_surface(pass_pointid=False, pass_cellid=False, algorithm="dataset_surface")
    cut.clear_data()
    return cut


def isosurfaces(field: Any, index: int, values: ArrayLike) -> "pv.PolyData":
    """The surfaces where coordinate ``index`` has ``values`` ((K,) float), cut to the
    inside of the cage, with that coordinate as ``point_data["h"]`` (empty if none)."""
    import pyvista as pv

    grid = field.grid
    column = np.asarray(field.coordinate(index), dtype=np.float64)
    filled = fill_outside(column, np.asarray(grid.dimensions))
    work = pv.ImageData(dimensions=grid.dimensions, spacing=grid.spacing, origin=grid.origin)
    work.point_data["h"] = filled
    surface = work.contour(isosurfaces=list(np.asarray(values, dtype=np.float64).reshape(-1)), scalars="h")
    if surface.n_points:
        surface = surface.compute_implicit_distance(cage_surface(field.cage))
        surface = surface.clip_scalar(scalars="implicit_distance", value=0.0, invert=True)
        surface = surface.extract_surface(pass_pointid=False, pass_cellid=False, algorithm="dataset_surface")
        h = np.asarray(surface.point_data["h"], dtype=np.float64).copy()
        surface.clear_data()
        surface.point_data["h"] = h
    return surface


def label_planes(field: Any, at: ArrayLike) -> "pv.PolyData":
    """The grid nodes of the three grid planes nearest ``at`` ((3,) float), as points with
    their labels (``point_data["label"]``, float: outside / next to the cage / inside)."""
    import pyvista as pv

    grid = field.grid
    dims = np.asarray(grid.dimensions)
    origin = np.asarray(grid.origin, dtype=np.float64)
    spacing = float(grid.spacing[0])
    label = np.asarray(grid.point_data["label"]).reshape(tuple(dims), order="F")
    at = np.asarray(at, dtype=np.float64)
    points, values = [], []
    for axis in range(3):
        k = int(np.clip(np.rint((at[axis] - origin[axis]) / spacing), 0, dims[axis] - 1))
        index = [slice(None)] * 3
        index[axis] = slice(k, k + 1)
        ijk = np.stack(
            np.meshgrid(*[np.arange(dims[a])[index[a]] for a in range(3)], indexing="ij"),
            axis=-1,
        ).reshape(-1, 3)
        points.append(origin + spacing * ijk)
        values.append(label[tuple(index)].reshape(-1))
    cloud = pv.PolyData(np.concatenate(points))
    cloud.point_data["label"] = np.concatenate(values).astype(np.float64)
    return cloud


def slice_weights(field: Any, points: ArrayLike) -> NDArray[np.float64]:
    """(M, N) float: :func:`weights_up_to_the_cage` at ``points`` (M, 3), reading the rows
    of points that are grid nodes straight from the field's node store.

    The slices lie on grid planes, so most of their points are grid nodes. Where every
    cell around such a node is one the cage does not cut, the field's weights there are
    the node's own stored values (the multilinear blend at a corner), so the row is
    read (``field.node_values``) instead of evaluated: the same numbers to rounding
    (within 1e-14), without the point location and the inside test. The other points
    (on the cage, in cut cells) are evaluated as before. A field that does not say how
    its cells behave (``cell_kinds()`` is None: mean value coordinates) is evaluated
    everywhere.
    """
    from .._typing import CELL_MULTILINEAR

    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    kinds = field.cell_kinds()
    if kinds is None or not len(points):
        return weights_up_to_the_cage(field, points)
    origin, spacing, dims = field.grid_geometry()
    relative = (points - origin) / spacing
    ijk = np.rint(relative).astype(np.int64)
    at_node = np.all(np.abs(relative - ijk) <= NODE_TOLERANCE, axis=1)
    cells = dims - 1
    for corner in np.ndindex(2, 2, 2):
        cell = ijk - np.asarray(corner)
        valid = np.all((cell >= 0) & (cell < cells), axis=1)
        index = cell[:, 0] + cells[0] * (cell[:, 1] + cells[1] * cell[:, 2])
        at_node &= valid & (kinds[np.where(valid, index, 0)] == CELL_MULTILINEAR)
    weights = np.empty((len(points), field.n_vertices))
    if at_node.any():
        nodes = ijk[at_node]
        weights[at_node] = field.node_values(nodes[:, 0] + dims[0] * (nodes[:, 1] + dims[1] * nodes[:, 2]))
    if not at_node.all():
        weights[~at_node] = weights_up_to_the_cage(field, points[~at_node])
    return weights


def contour_lines(
    points: NDArray[np.float64],
    triangles: NDArray[np.int64],
    values: NDArray[np.float64],
    levels: ArrayLike,
) -> "pv.PolyData":
    """The lines where ``values`` (M,) on a triangle surface (``points`` (M, 3),
    ``triangles`` (T, 3) int) equal each of ``levels`` (K,), with no data.

    Only the triangles whose values span a level are contoured: on a slice most
    triangles lie where the selected coordinate is below every level, and contouring
    those is most of the work.
    """
    import pyvista as pv

    levels = np.sort(np.asarray(levels, dtype=np.float64).reshape(-1))
    if not len(triangles) or not levels.size:
        return pv.PolyData()
    corner = values[triangles]
    low, high = corner.min(axis=1), corner.max(axis=1)
    spans = np.searchsorted(levels, high, side="right") > np.searchsorted(levels, low, side="left")
    if not spans.any():
        return pv.PolyData()
    tri = triangles[spans]
    used, local = np.unique(tri, return_inverse=True)
    part = pv.PolyData.from_regular_faces(points[used], local.reshape(-1, 3))  # type: ignore[arg-type]  # (NDArray[int])
    part.point_data["value"] = values[used]
    lines = part.contour(isosurfaces=list(levels), scalars="value")
    lines.clear_data()
    return lines


def _triangles_of(polys: Any) -> NDArray[np.int64]:
    """(T, 3) int: a VTK cell array of triangles and convex quads as triangles."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    offsets = vtk_to_numpy(polys.GetOffsetsArray()).astype(np.int64)
    connectivity = vtk_to_numpy(polys.GetConnectivityArray()).astype(np.int64)
    starts, sizes = offsets[:-1], np.diff(offsets)
    out = []
    for size in np.unique(sizes):
        first = starts[sizes == size]
        for corner in range(1, int(size) - 1):  # a fan from each cell's first corner
            out.append(np.c_[connectivity[first], connectivity[first + corner],
                             connectivity[first + corner + 1]])
    return np.vstack(out) if out else np.empty((0, 3), dtype=np.int64)


def nice_ceiling(value: float) -> float:
    """The smallest of 1, 2, 2.5, 5 times a power of ten at least ``value`` (at most 1)."""
    if not np.isfinite(value) or value >= 1.0:
        return 1.0
    value = max(value, 1e-6)
    power = 10.0 ** np.floor(np.log10(value))
    for step in (1.0, 2.0, 2.5, 5.0, 10.0):
        if step * power >= value * (1 - 1e-12):
            return float(min(step * power, 1.0))
    return 1.0  # pragma: no cover - the loop always returns


def cage_surface(cage: Any) -> "pv.PolyData":
    import pyvista as pv

    return pv.PolyData(
        np.array(cage.vertices, dtype=np.float64),
        np.c_[np.full(len(cage.faces), 3), cage.faces].ravel(),
    )


def weights_up_to_the_cage(field: Any, points: NDArray[np.float64]) -> NDArray[np.float64]:
    """``field.weights(points)``, with the cage's own values where a point sits on it.

    Points made by cutting a slice at the cage lie on it up to rounding; one that
    ``weights`` calls outside gets the barycentric weights of the nearest cage point.
    """
    from .._engine.surface import closest_points

    w = field.weights(points)
    missing = np.flatnonzero(np.isnan(w[:, 0]))
    if missing.size:
        v, f = field.cage.vertices, field.cage.faces
        dist2, bary = closest_points(points[missing], v[f[:, 0]], v[f[:, 1]], v[f[:, 2]])
        nearest = np.argmin(dist2, axis=1)
        rows = np.zeros((missing.size, field.n_vertices))
        tri = f[nearest]
        b = bary[np.arange(missing.size), nearest]
        np.put_along_axis(rows, tri, b, axis=1)
        w[missing] = rows
    return w


def fill_outside(values: NDArray[np.float64], dims: NDArray[np.int64], rings: int = 2) -> NDArray[np.float64]:
    """Values with NaN (outside) nodes next to known ones set to their neighbours' mean.

    Used before contouring the 3D grid so an isosurface reaches the cage instead of
    stopping a cell short; elsewhere outside nodes get -1 (below every isovalue).
    """
    cube = values.reshape(tuple(dims), order="F").copy()
    for _ in range(rings):
        known = ~np.isnan(cube)
        total = np.zeros_like(cube)
        count = np.zeros_like(cube)
        for axis in range(3):
            for shift in (1, -1):
                rolled = np.roll(cube, shift, axis=axis)
                ok = np.roll(known, shift, axis=axis)
                # no wrap-around across the grid's faces
                edge: list[slice | int] = [slice(None)] * 3
                edge[axis] = 0 if shift == 1 else -1
                ok[tuple(edge)] = False
                total += np.where(ok, rolled, 0.0)
                count += ok
        fill = ~known & (count > 0)
        cube[fill] = total[fill] / count[fill]
    cube[np.isnan(cube)] = -1.0
    return cube.ravel(order="F")


#: Cut grid planes each :class:`PlaneCuts` keeps (three a selection; a revisited
#: vertex's planes are read back, not cut again).
PLANE_CACHE = 48


class SliceCutter:
    """The grid planes of one field cut to the inside of its cage, with every
    coordinate at their points, made on demand and kept by (axis, node index).

    What a vertex selection costs (the slices follow the selected vertex, so its three
    planes are new): a grid plane's nodes get their inside/outside side from the field's
    labels; only the nodes of the plane's cells that the cage crosses get their signed
    distance to the cage (``vtkImplicitPolyDataDistance``, as :func:`cut_slices`), the
    others a plain -spacing or +spacing; the cells with an inside corner are clipped at
    distance 0. The coordinates at the cut plane's points are then read, not
    evaluated: a grid node inside or on the cage has its stored row (what
    ``field.weights`` returns there, to rounding); a point the clip made on the cage has
    the cage's boundary values at its nearest cage point (the barycentric weights of
    that point's triangle, among the triangles near the plane); anything else
    (a family without a node store) is evaluated by :func:`weights_up_to_the_cage`.

    Parameters
    ----------
    field : hcvis.CoordinateField (3D)
    """

    def __init__(self, field: Any, *, capacity: int = PLANE_CACHE) -> None:
        from vtkmodules.vtkFiltersCore import vtkImplicitPolyDataDistance

        from ..field import LABEL_OUTSIDE

        self.field = field
        origin, spacing, dims = field.grid_geometry()
        self.origin, self.spacing, self.dims = origin, float(spacing), dims
        label = np.asarray(field.grid.point_data["label"])
        self._label = label
        self._inside = (label != LABEL_OUTSIDE).reshape(tuple(dims), order="F")
        self._inside_ids: NDArray[np.int64] | None = None
        self._inside_ijk: NDArray[np.int64] | None = None
        self._stored = field.cell_kinds() is not None
        self._surface = cage_surface(field.cage)
        self._distance = vtkImplicitPolyDataDistance()
        self._distance.SetInput(self._surface)
        vertices = np.asarray(field.cage.vertices, dtype=np.float64)
        faces = np.asarray(field.cage.faces, dtype=np.int64)
        self._tri = vertices[faces]  # (F, 3, 3)
        self._faces = faces
        self._capacity = int(capacity)
        self._planes: dict[tuple[int, int] | tuple[int, float], tuple[Any, NDArray[np.float64]]] = {}

    def influence(self, index: int) -> tuple[NDArray[np.float64] | None, float]:
        """(origin, top) for vertex ``index``, as :func:`region_of_influence` (the same
        node), with the inside nodes found once per field."""
        from scipy import ndimage

        if self._inside_ids is None:
            from ..field import LABEL_INSIDE

            label = self._label
            ids = np.flatnonzero(label == LABEL_INSIDE)
            dims = self.dims
            self._inside_ids = ids
            self._inside_ijk = np.c_[ids % dims[0], (ids // dims[0]) % dims[1], ids // (dims[0] * dims[1])]
        ids, ijk = self._inside_ids, self._inside_ijk
        assert ijk is not None  # (made above)
        values = np.asarray(self.field.coordinate(index), dtype=np.float64)[ids]
        finite = np.isfinite(values)
        if not finite.any():
            return None, 1.0
        largest = float(values[finite].max())
        top = nice_ceiling(largest)
        in_region = finite & (values >= INFLUENCE_SHARE * largest)
        region_ijk = ijk[in_region]
        low = np.maximum(region_ijk.min(axis=0) - 1, 0)
        high = np.minimum(region_ijk.max(axis=0) + 2, self.dims)
        shape = tuple(int(h - l) for l, h in zip(low, high))
        local = region_ijk - low
        region = np.zeros(shape, dtype=bool)
        region[local[:, 0], local[:, 1], local[:, 2]] = True
        region_values = np.zeros(shape)
        region_values[local[:, 0], local[:, 1], local[:, 2]] = values[in_region]
        depth = ndimage.distance_transform_edt(np.pad(region, 1))[1:-1, 1:-1, 1:-1]
        score = depth + 1e-6 * region_values
        k = np.unravel_index(int(np.argmax(score)), shape)
        origin = self.origin + self.spacing * (np.asarray(k, dtype=np.float64) + low)
        return origin, top

    def plane(self, axis: int, position: float) -> tuple[Any, NDArray[np.float64]]:
        """(surface, weights (M, N)): the plane ``x[axis] == position`` cut to the cage.

        A plane within :data:`NODE_TOLERANCE` of a cell of a grid plane is that grid
        plane (cut as the class docstring says, and kept); another is cut as
        :func:`cut_slices` cuts it and its weights read by :func:`slice_weights`.
        """
        axis = int(axis)
        k = (float(position) - self.origin[axis]) / self.spacing
        node = int(np.rint(k))
        on_grid = abs(k - node) <= NODE_TOLERANCE and 0 <= node < self.dims[axis]
        key = (axis, node) if on_grid else (axis, float(position))
        if key in self._planes:
            self._planes[key] = self._planes.pop(key)  # most recently used last
            return self._planes[key]
        if on_grid:
            result = self._cut(axis, node)
        else:
            surface = _cut_plane(self.field, axis, float(position), self._surface).triangulate()
            points = np.asarray(surface.points, dtype=np.float64)
            result = (surface, slice_weights(self.field, points) if len(points)
                      else np.zeros((0, self.field.n_vertices)))
        self._planes[key] = result
        while len(self._planes) > self._capacity:
            self._planes.pop(next(iter(self._planes)))
        return result

    def slices(self, at: ArrayLike) -> tuple[Any, NDArray[np.float64]]:
        """(surface, weights): the three planes through ``at`` (3,) float, normal to x,
        y and z, as one triangle surface (the planes' points one after the other)."""
        import pyvista as pv

        at = np.asarray(at, dtype=np.float64).reshape(3)
        pieces = [self.plane(axis, at[axis]) for axis in range(3)]
        pieces = [(surface, w) for surface, w in pieces if surface.n_points]
        if not pieces:
            return pv.PolyData(), np.zeros((0, self.field.n_vertices))
        points = np.vstack([np.asarray(surface.points) for surface, _ in pieces])
        faces, offset = [], 0
        for surface, _ in pieces:
            faces.append(np.asarray(surface.regular_faces) + offset)
            offset += surface.n_points
        merged = pv.PolyData.from_regular_faces(points, np.vstack(faces))
        return merged, np.vstack([w for _, w in pieces])

    def _cut(self, axis: int, k: int) -> tuple[Any, NDArray[np.float64]]:
        import pyvista as pv
        from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
        from vtkmodules.vtkCommonCore import vtkDoubleArray
        from vtkmodules.vtkFiltersCore import vtkClipPolyData

        n = self.field.n_vertices
        others = [a for a in range(3) if a != axis]
        index: list[slice | int] = [slice(None)] * 3
        index[axis] = k
        inside = self._inside[tuple(index)]  # (n_u, n_w)
        n_u, n_w = inside.shape
        # cells of the plane with an inside corner, and those the cage crosses
        corners = np.stack([inside[:-1, :-1], inside[1:, :-1], inside[1:, 1:], inside[:-1, 1:]])
        keep = corners.any(axis=0)
        crossed = keep & ~corners.all(axis=0)
        if not keep.any():
            return pv.PolyData(), np.zeros((0, n))
        near = np.zeros((n_u, n_w), dtype=bool)
        for du in (0, 1):
            for dw in (0, 1):
                near[du : n_u - 1 + du, dw : n_w - 1 + dw] |= crossed
        u, w = np.meshgrid(np.arange(n_u), np.arange(n_w), indexing="ij")
        ijk = np.empty((n_u, n_w, 3), dtype=np.int64)
        ijk[..., axis] = k
        ijk[..., others[0]] = u
        ijk[..., others[1]] = w
        points = (self.origin + self.spacing * ijk).reshape(-1, 3)
        distance = np.where(inside, -self.spacing, self.spacing).reshape(-1)
        flat_near = np.flatnonzero(near.reshape(-1))
        if flat_near.size:
            values = vtkDoubleArray()
            self._distance.FunctionValue(numpy_to_vtk(points[flat_near], deep=True), values)
            distance[flat_near] = vtk_to_numpy(values)
        # two triangles a kept cell (plane nodes numbered u * n_w + w); the cells the cage
        # crosses are clipped at distance 0 (VTK), the others kept whole
        def triangles(cells: Any) -> NDArray[np.int64]:
            cu, cw = np.nonzero(cells)
            a, b = cu * n_w + cw, (cu + 1) * n_w + cw
            c, d = b + 1, a + 1
            return np.vstack([np.c_[a, b, c], np.c_[a, c, d]])

        whole = triangles(keep & ~crossed)
        clipped_points = np.empty((0, 3))
        clipped_faces = np.empty((0, 3), dtype=np.int64)
        if crossed.any():
            tri = triangles(crossed)
            used = np.unique(tri)
            renumber = np.full(n_u * n_w, -1, dtype=np.int64)
            renumber[used] = np.arange(used.size)
            small = pv.PolyData.from_regular_faces(points[used], renumber[tri])
            small.point_data.set_scalars(distance[used], "distance")
            clip = vtkClipPolyData()
            clip.SetInputData(small)
            clip.SetValue(0.0)
            clip.InsideOutOn()
            clip.Update()
            out = pv.wrap(clip.GetOutput())
            if out.n_cells:
                out_points = np.asarray(out.points, dtype=np.float64)
                # a clipped point at a plane node is that node
                relative = (out_points[:, others] - self.origin[others]) / self.spacing
                uw = np.rint(relative).astype(np.int64)
                at_node = np.all(np.abs(relative - uw) <= NODE_TOLERANCE, axis=1)
                clipped_points = out_points
                clipped_faces = _triangles_of(out.GetPolys())
                node_of = np.where(at_node, uw[:, 0] * n_w + uw[:, 1], -1)
        # one point a node in use, then the points the clip made
        nodes_used = np.unique(np.concatenate([whole.ravel(), node_of[node_of >= 0]]
                                              if len(clipped_faces) else [whole.ravel()]))
        number = np.full(n_u * n_w, -1, dtype=np.int64)
        number[nodes_used] = np.arange(nodes_used.size)
        faces = [number[whole]]
        all_points = [points[nodes_used]]
        if len(clipped_faces):
            extra = np.flatnonzero(node_of < 0)
            index_of = np.where(node_of >= 0, number[np.maximum(node_of, 0)], 0)
            index_of[extra] = nodes_used.size + np.arange(extra.size)
            faces.append(index_of[clipped_faces])
            all_points.append(clipped_points[extra])
        faces_all = np.vstack(faces)
        if not len(faces_all):
            return pv.PolyData(), np.zeros((0, n))
        cut = pv.PolyData.from_regular_faces(np.vstack(all_points), faces_all)
        return cut, self._weights(np.asarray(cut.points, dtype=np.float64), axis, k)

    def _weights(self, points: NDArray[np.float64], axis: int, k: int) -> NDArray[np.float64]:
        from .._engine.surface import closest_points

        field = self.field
        if not self._stored:
            return weights_up_to_the_cage(field, points)
        relative = (points - self.origin) / self.spacing
        ijk = np.rint(relative).astype(np.int64)
        ijk = np.clip(ijk, 0, self.dims - 1)
        at_node = np.all(np.abs(relative - ijk) <= NODE_TOLERANCE, axis=1)
        at_node &= self._inside[ijk[:, 0], ijk[:, 1], ijk[:, 2]]
        weights = np.empty((len(points), field.n_vertices))
        if at_node.any():
            nodes = ijk[at_node]
            dims = self.dims
            weights[at_node] = field.node_values(nodes[:, 0] + dims[0] * (nodes[:, 1] + dims[1] * nodes[:, 2]))
        rest = np.flatnonzero(~at_node)
        if rest.size:
            weights[rest] = self._on_the_cage(points[rest], axis, self.origin[axis] + self.spacing * k)
        return weights

    def _on_the_cage(self, points: NDArray[np.float64], axis: int, plane: float) -> NDArray[np.float64]:
        """(M, N): the cage's boundary values at the nearest point of its cross-section
        by the plane ``x[axis] == plane`` to each of ``points`` (M, 3) (points the clip
        made on the cage, in that plane).

        The cross-section is the segments where the cage's triangles cross the plane;
        an end of a segment lies on a triangle's edge, so its barycentric weights are
        known, and so are those of any point between its ends. Falls back to the
        nearest point of the whole cage if no triangle crosses the plane.
        """
        from .._engine.surface import closest_points

        tri, faces = self._tri, self._faces
        n = self.field.n_vertices
        side = tri[:, :, axis] - plane  # (F, 3)
        ends: list[tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]] = []
        for first, second in ((0, 1), (1, 2), (2, 0)):
            a, b = side[:, first], side[:, second]
            crosses = (a * b < 0) | ((a == 0) & (b != 0))
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(crosses, a / (a - b), 0.0)
            bary = np.zeros((len(tri), 3))
            bary[:, first] = 1.0 - t
            bary[:, second] = t
            ends.append((crosses, bary, tri[:, first] + t[:, None] * (tri[:, second] - tri[:, first])))
        count = sum(c.astype(np.int64) for c, _, _ in ends)
        crossing = np.flatnonzero(count == 2)
        rows = np.zeros((len(points), n))
        if crossing.size == 0:
            dist2, bary = closest_points(points, tri[:, 0], tri[:, 1], tri[:, 2])
            nearest = np.argmin(dist2, axis=1)
            np.put_along_axis(rows, faces[nearest], bary[np.arange(len(points)), nearest], axis=1)
            return rows
        # the two ends of each crossing triangle's segment, in edge order
        flags = np.stack([c[crossing] for c, _, _ in ends], axis=1)  # (S, 3)
        order = np.argsort(~flags, axis=1, kind="stable")[:, :2]  # the two crossing edges
        bary_all = np.stack([b[crossing] for _, b, _ in ends], axis=1)  # (S, 3, 3)
        point_all = np.stack([p[crossing] for _, _, p in ends], axis=1)  # (S, 3, 3)
        pick = np.arange(crossing.size)[:, None]
        b0, b1 = bary_all[pick, order].transpose(1, 0, 2)
        p0, p1 = point_all[pick, order].transpose(1, 0, 2)
        step = p1 - p0  # (S, 3)
        length2 = np.maximum(np.einsum("ij,ij->i", step, step), 1e-300)
        rel = points[:, None, :] - p0[None]  # (M, S, 3)
        lam = np.clip(np.einsum("msk,sk->ms", rel, step) / length2, 0.0, 1.0)
        gap = rel - lam[..., None] * step[None]
        nearest = np.argmin(np.einsum("msk,msk->ms", gap, gap), axis=1)
        lam_m = lam[np.arange(len(points)), nearest][:, None]
        bary = (1.0 - lam_m) * b0[nearest] + lam_m * b1[nearest]
        np.put_along_axis(rows, faces[crossing[nearest]], bary, axis=1)
        return rows
