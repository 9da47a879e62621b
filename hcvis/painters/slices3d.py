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
    "cage_surface",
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
    to the inside of the field's cage, merged into one triangle surface with no data."""
    import pyvista as pv

    grid = field.grid
    origin = np.asarray(grid.origin, dtype=np.float64)
    spacing = float(grid.spacing[0])
    dims = np.asarray(grid.dimensions)
    surface_of_cage = cage_surface(field.cage)
    at = np.asarray(at, dtype=np.float64)
    pieces = []
    for axis in range(3):
        others = [a for a in range(3) if a != axis]
        n_u, n_w = int(dims[others[0]]), int(dims[others[1]])
        size = [1, 1, 1]
        size[others[0]], size[others[1]] = n_u, n_w
        plane_origin = origin.copy()
        plane_origin[axis] = at[axis]
        plane = pv.ImageData(dimensions=size, spacing=(spacing,) * 3, origin=plane_origin)
        surface = plane.extract_surface(pass_pointid=False, pass_cellid=False, algorithm="dataset_surface").triangulate()
        surface = surface.compute_implicit_distance(surface_of_cage)
        cut = surface.clip_scalar(scalars="implicit_distance", value=0.0, invert=True)
        cut = cut.extract_surface(pass_pointid=False, pass_cellid=False, algorithm="dataset_surface")
        cut.clear_data()
        if cut.n_points:
            pieces.append(cut)
    if not pieces:
        return pv.PolyData()
    merged = pieces[0].merge(pieces[1:]) if len(pieces) > 1 else pieces[0]
    merged = merged.extract_surface(
        pass_pointid=False, pass_cellid=False, algorithm="dataset_surface"
    ).triangulate()
    merged.clear_data()
    return merged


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
                edge = [slice(None)] * 3
                edge[axis] = 0 if shift == 1 else -1
                ok[tuple(edge)] = False
                total += np.where(ok, rolled, 0.0)
                count += ok
        fill = ~known & (count > 0)
        cube[fill] = total[fill] / count[fill]
    cube[np.isnan(cube)] = -1.0
    return cube.ravel(order="F")
