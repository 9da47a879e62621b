"""A field file read and checked: what :meth:`hcvis.CoordinateField.load` reads.

A ``.vti``: VTK reads the image once its header was checked against the file
(:mod:`hcvis._files.vtkguard`); then the field data (family, level, the cage) and the
arrays are checked against each other and against the grid a field of that cage and
level has (:func:`hcvis._files.field_checks.check_loaded_field`), before any field is
made. A ``.vtkhdf`` (harmonic fields): :func:`hcvis._files.field_file.read_field`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

import numpy as np
from numpy.typing import NDArray

from ..cage import Cage
from ..errors import FileFormatError, HcvisInputError
from ..grid import make_grid
from .field_checks import check_loaded_field
from .text import shown_path, shown_value
from .vtkguard import read_vtk_file

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from .._engine.store import NodeStore

__all__ = ["read_vti_field", "read_vtkhdf_field", "stored_value"]


def read_vti_field(
    path: str, *, green_faces: Callable[[Cage], tuple[int, NDArray[np.float64]]]
) -> tuple["pv.ImageData", str, Cage, int]:
    """(grid, family, cage, level) of the field file ``path`` (``.vti``), checked.

    ``green_faces(cage)`` gives a Green field's face count and face vectors (its face
    coordinates are checked with them). Raises :class:`hcvis.FileFormatError` for a
    file that is not a field hcvis wrote, or one whose values were changed.
    """
    import pyvista as pv

    # its header checked against the file before VTK reads it, VTK's output silenced
    grid = read_vtk_file(path, ".vti")
    path = shown_path(path)
    if not isinstance(grid, pv.ImageData):
        raise FileFormatError(f"{path}: not a VTK image (.vti) but {type(grid).__name__}")
    for key in ("family", "level", "cage_vertices"):
        if key not in grid.field_data:
            raise FileFormatError(f"{path}: not an hcvis field (no {key!r} in field data)")
    for key in ("coordinates", "label"):
        if key not in grid.point_data:
            raise FileFormatError(f"{path}: not an hcvis field (no {key!r} point array)")
    family = stored_value(path, grid, "family", str)
    faces = grid.field_data["cage_faces"] if "cage_faces" in grid.field_data else None
    try:
        cage = Cage(np.asarray(grid.field_data["cage_vertices"]), faces)
    except (HcvisInputError, ValueError, TypeError) as exc:
        raise FileFormatError(f"{path}: the stored cage is invalid: {exc}") from None
    level = stored_value(path, grid, "level", int)
    coords = grid.point_data["coordinates"]
    if coords.ndim != 2 or coords.shape[1] != cage.n_vertices:
        raise FileFormatError(
            f"{path}: 'coordinates' has shape {coords.shape}, expected "
            f"(n_points, {cage.n_vertices})"
        )
    face_coordinates = face_vectors = None
    if family == "green":  # phi alone does not reproduce: the face terms come along
        if "face_coordinates" not in grid.point_data:
            raise FileFormatError(
                f"{path}: not an hcvis Green field (no 'face_coordinates' point array)"
            )
        face_coordinates = grid.point_data["face_coordinates"]
        n_faces, face_vectors = green_faces(cage)
        if face_coordinates.ndim != 2 or face_coordinates.shape[1] != n_faces:
            raise FileFormatError(
                f"{path}: 'face_coordinates' has shape {face_coordinates.shape}, "
                f"expected (n_points, {n_faces})"
            )
    check_loaded_field(
        path, cage=cage, level=level, family=family, origin=grid.origin,
        spacing=grid.spacing, dimensions=grid.dimensions, coordinates=coords,
        labels=grid.point_data["label"], face_coordinates=face_coordinates,
        face_vectors=face_vectors,
    )
    return grid, family, cage, level


def read_vtkhdf_field(path: str) -> tuple["pv.ImageData", Cage, int, "NodeStore"]:
    """(grid with its labels, cage, level, node store) of a harmonic ``.vtkhdf`` field."""
    import pyvista as pv

    from .field_file import read_field

    family, level, vertices, faces, store, label = read_field(path)
    if family != "harmonic":
        raise FileFormatError(f"{path}: holds a {family!r} field; .vtkhdf holds harmonic ones")
    try:
        cage = Cage(vertices, faces)
    except HcvisInputError as exc:
        raise FileFormatError(f"{path}: the stored cage is invalid: {exc}") from None
    # read_field checked the grid against the cage and level (check_grid: #24, it
    # said "(69, 66, 1) ... expected (69, 66, 1)" for a moved origin)
    dims3 = tuple(int(d) for d in store.dims) + (1,) * (3 - store.dim)
    expected = make_grid(cage, level)
    grid = pv.ImageData(dimensions=dims3, origin=expected.origin, spacing=expected.spacing)
    grid.point_data["label"] = label
    return grid, cage, level, store


def stored_value(path: str, grid: "pv.ImageData", key: str, kind: type) -> Any:
    """The one value of field-data array ``key``, as ``kind``; FileFormatError if it is
    empty or not of that kind (a level of 'abc')."""
    values = np.asarray(grid.field_data[key]).ravel()
    if values.size != 1:
        raise FileFormatError(f"{path}: not an hcvis field ({key!r} holds {values.size} values)")
    value = values[0]
    if kind is int:
        if isinstance(value, (str, bytes, np.str_, np.bytes_)) or not float(value).is_integer():
            raise FileFormatError(
                f"{path}: not an hcvis field ({key!r} is {shown_value(value.item() if hasattr(value, 'item') else value)}, not a whole number)"
            )
        return int(value)
    return str(value)


