"""What a deformation did to a mesh: how far each point moved, how each face's area and
angles changed.

Pure numpy on point arrays and polygon connectivity, so the numerical core, the command
line and the scene share one definition:

* ``displacement`` (per point, a vector): posed position minus rest position; its length
  is what a colour map shows.
* ``area_ratio`` (per face): posed area / rest area, 1 where the face kept its size,
  below 1 where it shrank. Polygons are measured by a fan from their first corner.
* ``angle_distortion`` (per face, degrees): the largest change of one of the face's
  corner angles, 0 for a face that was only moved, rotated or scaled (a similarity).

Faces of zero rest area get NaN ratios (nothing to compare with), not ``inf``.

>>> import numpy as np
>>> rest = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
>>> posed = rest * [2, 1, 1]                  # stretch x by 2
>>> faces = [np.array([[0, 1, 2]])]
>>> float(area_ratio(rest, posed, faces)[0])
2.0
>>> round(float(angle_distortion(rest, posed, faces)[0]), 3)  # 45 deg -> atan(1/2)
18.435
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = [
    "DistortionSummary",
    "add_distortion_arrays",
    "angle_distortion",
    "area_ratio",
    "as_points3",
    "face_groups",
    "summarize",
]

def face_groups(mesh: "pv.DataSet") -> tuple[NDArray[np.int64], list[NDArray[np.int64]]]:
    """The polygon faces of a mesh, grouped by corner count.

    Returns
    -------
    cell_ids : (F,) int64
        The mesh's cell index of each face, in the order of the groups below.
    groups : list of (F_k, k) int64
        Point indices of the faces with k corners (k >= 3), one array per k.

    Only polygon cells count: a :class:`pyvista.PolyData`'s ``polys`` (its cells are
    its vertices, lines, polys and strips in that order, so polys start after the
    vertices and lines). Other datasets have no faces here.
    """
    import pyvista as pv

    if not isinstance(mesh, pv.PolyData) or mesh.GetNumberOfPolys() == 0:
        return np.zeros(0, dtype=np.int64), []
    polys = mesh.GetPolys()
    from vtkmodules.util.numpy_support import vtk_to_numpy

    offsets = vtk_to_numpy(polys.GetOffsetsArray()).astype(np.int64)
    connectivity = vtk_to_numpy(polys.GetConnectivityArray()).astype(np.int64)
    sizes = np.diff(offsets)
    first_poly = mesh.n_verts + mesh.n_lines
    cell_ids, groups = [], []
    for k in np.unique(sizes):
        if k < 3:
            continue
        which = np.flatnonzero(sizes == k)
        groups.append(connectivity[offsets[which][:, None] + np.arange(k)])
        cell_ids.append(first_poly + which)
    ids = np.concatenate(cell_ids) if cell_ids else np.zeros(0, dtype=np.int64)
    return ids, groups


def _fan_areas(points: NDArray[np.float64], faces: NDArray[np.int64]) -> NDArray[np.float64]:
    """(F,) area of each polygon (F, k), as the sum of its fan triangles from corner 0."""
    p = points[faces]  # (F, k, 3)
    area = np.zeros(len(faces))
    for j in range(1, faces.shape[1] - 1):
        cross = np.cross(p[:, j] - p[:, 0], p[:, j + 1] - p[:, 0])
        area += 0.5 * np.sqrt(np.einsum("ij,ij->i", cross, cross))
    return area


def _corner_angles(points: NDArray[np.float64], faces: NDArray[np.int64]) -> NDArray[np.float64]:
    """(F, k) interior angle at each corner of each polygon (F, k), radians."""
    p = points[faces]
    before = np.roll(p, 1, axis=1) - p
    after = np.roll(p, -1, axis=1) - p
    cross = np.cross(before, after)
    sine = np.sqrt(np.einsum("fki,fki->fk", cross, cross))
    cosine = np.einsum("fki,fki->fk", before, after)
    return np.arctan2(sine, cosine)


def as_points3(points: ArrayLike) -> NDArray[np.float64]:
    """(M, 3) float64: ``points`` (M, 2) or (M, 3), a 2D set put in the plane z = 0."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] not in (2, 3):
        raise ValueError(f"points must have shape (M, 2) or (M, 3), got {p.shape}")
    if p.shape[1] == 2:
        p = np.column_stack([p, np.zeros(len(p))])
    return p


def area_ratio(
    rest_points: ArrayLike, posed_points: ArrayLike, groups: Sequence[NDArray[np.int64]]
) -> NDArray[np.float64]:
    """(F,) float: posed area / rest area of each face (NaN where the rest area is 0).

    Parameters
    ----------
    rest_points, posed_points : (M, 2) or (M, 3) float
    groups : list of (F_k, k) int
        Faces grouped by corner count (:func:`face_groups`).
    """
    rest, posed = as_points3(rest_points), as_points3(posed_points)
    parts = []
    for faces in groups:
        a0, a1 = _fan_areas(rest, faces), _fan_areas(posed, faces)
        with np.errstate(divide="ignore", invalid="ignore"):
            parts.append(np.where(a0 > 0, a1 / np.where(a0 > 0, a0, 1.0), np.nan))
    return np.concatenate(parts) if parts else np.zeros(0)


def angle_distortion(
    rest_points: ArrayLike, posed_points: ArrayLike, groups: Sequence[NDArray[np.int64]]
) -> NDArray[np.float64]:
    """(F,) float, degrees: the largest change of a corner angle of each face.

    0 for a face the deformation only translated, rotated or scaled uniformly. NaN for
    faces of zero rest area (their angles are not defined).
    """
    rest, posed = as_points3(rest_points), as_points3(posed_points)
    parts = []
    for faces in groups:
        change = np.abs(_corner_angles(posed, faces) - _corner_angles(rest, faces)).max(axis=1)
        degenerate = _fan_areas(rest, faces) == 0
        parts.append(np.where(degenerate, np.nan, np.degrees(change)))
    return np.concatenate(parts) if parts else np.zeros(0)


@dataclass(frozen=True)
class DistortionSummary:
    """What a deformation did, in a few numbers (NaN where the mesh has no faces)."""

    max_displacement: float
    mean_displacement: float
    min_area_ratio: float
    max_area_ratio: float
    max_angle_distortion: float
    mean_angle_distortion: float

    def line(self) -> str:
        """One line for a command's output, e.g. ``displacement max 0.12 (mean 0.03)``."""
        text = (
            f"displacement max {self.max_displacement:.4g} (mean {self.mean_displacement:.4g})"
        )
        if np.isfinite(self.min_area_ratio):
            text += (
                f"; face area x{self.min_area_ratio:.3g} to x{self.max_area_ratio:.3g}"
                f"; angles change up to {self.max_angle_distortion:.3g} deg"
                f" (mean {self.mean_angle_distortion:.3g} deg)"
            )
        return text


def _stats(values: NDArray[np.float64], how: Callable[[NDArray[np.float64]], Any]) -> float:
    finite = values[np.isfinite(values)]
    return float(how(finite)) if finite.size else float("nan")


def summarize(
    displacement: ArrayLike, area_ratios: ArrayLike, angle_changes: ArrayLike
) -> DistortionSummary:
    """Summarise the three arrays (NaN entries are left out)."""
    d = np.asarray(displacement, dtype=np.float64)
    length = np.sqrt(np.einsum("ij,ij->i", d, d)) if d.size else np.zeros(0)
    ratio = np.asarray(area_ratios, dtype=np.float64)
    angle = np.asarray(angle_changes, dtype=np.float64)
    return DistortionSummary(
        max_displacement=_stats(length, np.max),
        mean_displacement=_stats(length, np.mean),
        min_area_ratio=_stats(ratio, np.min),
        max_area_ratio=_stats(ratio, np.max),
        max_angle_distortion=_stats(angle, np.max),
        mean_angle_distortion=_stats(angle, np.mean),
    )


def add_distortion_arrays(
    posed: "pv.DataSet", rest_points: ArrayLike
) -> DistortionSummary:
    """Put ``displacement``, ``area_ratio`` and ``angle_distortion`` on a posed mesh.

    Parameters
    ----------
    posed : pyvista.DataSet
        The posed mesh (changed in place). Its points are compared with ``rest_points``.
    rest_points : (M, 3) float
        The same points before the deformation, in the same order.

    Returns
    -------
    DistortionSummary

    ``area_ratio`` and ``angle_distortion`` are cell arrays, NaN on cells that are not
    polygons (vertices, lines); they are set only when the mesh has polygon faces.
    """
    rest = as_points3(rest_points)
    points = np.asarray(posed.points, dtype=np.float64)
    displacement = points - rest
    if posed.n_points == 0:  # (pyvista refuses empty arrays): nothing moved
        return summarize(displacement, np.zeros(0), np.zeros(0))
    posed.point_data["displacement"] = displacement
    cell_ids, groups = face_groups(posed)
    ratio = np.zeros(0)
    angle = np.zeros(0)
    if cell_ids.size:
        ratio_faces = area_ratio(rest, points, groups)
        angle_faces = angle_distortion(rest, points, groups)
        ratio = np.full(posed.n_cells, np.nan)
        angle = np.full(posed.n_cells, np.nan)
        ratio[cell_ids] = ratio_faces
        angle[cell_ids] = angle_faces
        posed.cell_data["area_ratio"] = ratio
        posed.cell_data["angle_distortion"] = angle
    return summarize(displacement, ratio, angle)
