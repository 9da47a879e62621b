"""Large fields on disk: VTK's HDF5 image format (``.vtkhdf``), written and read in slabs.

Chosen by measurement against compressed ``.vti`` (docs/3d.md, "Files"): a ``.vti``
needs the whole (n_points, N) array in memory, twice (ours and VTK's), to write it, and
VTK's XML reader reads it whole again; HDF5 writes and reads one slab of grid planes at a
time, and chunks wholly outside the cage are never written (they read back as the
dataset's fill value, NaN), so the file holds about the stored nodes only. ParaView (5.10
and later) and ``pyvista.read`` open it as an image with the arrays ``coordinates``
(N components, NaN outside) and ``label``.

Layout (VTKHDF 2.x ImageData, https://docs.vtk.org VTKHDF specification)::

    /VTKHDF                  attrs Version, Type="ImageData", WholeExtent, Origin,
                             Spacing, Direction
    /VTKHDF/PointData/label        (nz, ny, nx) uint8
    /VTKHDF/PointData/coordinates  (nz, ny, nx, N) float32|float64, chunks (8, 16, 16, N),
                                   fill NaN; values as stored (clipped, uncorrected)
    /VTKHDF/FieldData/cage_vertices (N, 3), cage_faces (F, 3) (3D), level (1,)
    /hcvis                   attrs family, level, format (top-level groups outside
                             /VTKHDF are outside VTK's specification and ignored by it)

Every file read is untrusted: the sizes are checked against the extent, the cage, the
file's size and the memory available before anything is allocated; a file that points
outside itself (external storage, external links, virtual datasets) or holds soft links
(a loop of them hung h5py) is refused before anything is read; the grid is checked
against its cage and level, and the stored rows as a ``.vti``'s are
(:mod:`hcvis._files.field_checks`).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

from .._engine.limits import USABLE_FRACTION, available_bytes
from .._engine.memory import SLAB_PLANES
from ..errors import FileFormatError

if TYPE_CHECKING:  # pragma: no cover
    from typing import Callable

    from numpy.typing import NDArray

    from .._engine.store import NodeStore

__all__ = ["write_field", "read_field", "SLAB_PLANES", "FORMAT"]

#: Written into /hcvis (attribute ``format``).
FORMAT = "hcvis-field-1"
#: h5py filters of the coordinates dataset (chosen by measurement, docs/3d.md "Files").
COMPRESSION: dict[str, Any] = {}
#: Chunk sides: a slab of grid planes (z), and y and x.
_CZ, _CY, _CX = SLAB_PLANES, 16, 16


def _h5py() -> Any:
    import h5py  # a dependency, imported when a .vtkhdf file is written or read

    return h5py


def write_field(path: str, store: "NodeStore", label: np.ndarray, *, family: str, level: int,
                cage_vertices: np.ndarray, cage_faces: np.ndarray | None,
                progress: "Callable[[float, str], None] | None" = None) -> None:
    """Write a field atomically to ``path`` (``.vtkhdf``), one slab of planes at a time.

    Parameters
    ----------
    store : NodeStore
        Its raw stored values are written (the reader recomputes the corrections).
    label : (n_points,) uint8
    """
    from .atomic import atomic_path

    from .._engine.store import FIGURES_KEY

    h5py = _h5py()
    dims3 = tuple(int(d) for d in store.dims) + (1,) * (3 - store.dim)
    nx, ny, nz = dims3
    n = store.n_vertices
    dtype = store.values.dtype
    origin3 = tuple(float(o) for o in store.origin) + (0.0,) * (3 - store.dim)
    vertices3 = np.zeros((n, 3))
    vertices3[:, : store.dim] = cage_vertices
    plane = nx * ny
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as fh:
            root = fh.create_group("VTKHDF")
            root.attrs["Version"] = np.array([2, 2], dtype=np.int64)
            root.attrs.create("Type", np.bytes_("ImageData"),
                              dtype=h5py.string_dtype("ascii", len("ImageData")))
            root.attrs["WholeExtent"] = np.array([0, nx - 1, 0, ny - 1, 0, nz - 1], np.int64)
            root.attrs["Origin"] = np.array(origin3, dtype=np.float64)
            root.attrs["Spacing"] = np.array([store.spacing] * 3, dtype=np.float64)
            root.attrs["Direction"] = np.eye(3).ravel()
            points = root.create_group("PointData")
            points.create_dataset("label", data=np.asarray(label, np.uint8).reshape(nz, ny, nx),
                                  compression="gzip", compression_opts=1, chunks=True)
            chunks = (min(_CZ, nz), min(_CY, ny), min(_CX, nx), n)
            coords = points.create_dataset(
                "coordinates", shape=(nz, ny, nx, n), dtype=dtype, chunks=chunks,
                fillvalue=np.nan, **COMPRESSION,
            )
            fields = root.create_group("FieldData")
            fields.create_dataset("cage_vertices", data=vertices3)
            if cage_faces is not None:
                fields.create_dataset("cage_faces", data=np.asarray(cage_faces, np.int64))
            fields.create_dataset("level", data=np.array([level], np.int64))
            if store.figures is not None:  # the solve's figures before the correction
                fields.create_dataset(FIGURES_KEY, data=store.figures.as_array())
            meta = fh.create_group("hcvis")
            meta.attrs["family"] = family
            meta.attrs["level"] = int(level)
            meta.attrs["format"] = FORMAT
            ids = store.node_ids
            values = store.values
            for z0 in range(0, nz, chunks[0]):
                if progress is not None:
                    progress(z0 / nz, "writing the field")
                z1 = min(nz, z0 + chunks[0])
                lo, hi = np.searchsorted(ids, [z0 * plane, z1 * plane])
                if lo == hi:
                    continue  # nothing stored in these planes: chunks stay unwritten
                local = ids[lo:hi] - z0 * plane
                slab = np.full(((z1 - z0) * plane, n), np.nan, dtype=dtype)
                slab[local] = values[lo:hi]
                slab = slab.reshape(z1 - z0, ny, nx, n)
                # write only the (y, x) chunks that hold stored nodes
                jk = np.unique((local % plane) // nx // chunks[1] * 100003 + (local % nx) // chunks[2])
                for key in jk:
                    cy, cx = int(key // 100003), int(key % 100003)
                    y0, x0 = cy * chunks[1], cx * chunks[2]
                    y1, x1 = min(ny, y0 + chunks[1]), min(nx, x0 + chunks[2])
                    coords[z0:z1, y0:y1, x0:x1] = slab[:, y0:y1, x0:x1]
                del slab
        size = os.path.getsize(tmp)
        if size == 0:
            raise OSError(f"{path}: writing the field produced an empty file")


#: A field file has a dozen objects; walking a crafted one stops here.
_MAX_LINKS = 1000


def _check_self_contained(h5py: Any, fh: Any, path: str) -> None:
    """Refuse an HDF5 file that reads data from elsewhere: external storage (a dataset
    whose bytes are, say, /etc/passwd), external links, virtual datasets, or soft links
    (loops of them). Every object is reached by hard links only."""
    seen = 0
    stack = [("", fh)]
    while stack:
        prefix, group = stack.pop()
        for name in group:
            seen += 1
            if seen > _MAX_LINKS:
                raise FileFormatError(f"{path}: more than {_MAX_LINKS} objects: not an hcvis field")
            where = f"{prefix}/{name}"
            link = group.get(name, getlink=True)
            if isinstance(link, h5py.ExternalLink):
                raise FileFormatError(f"{path}: {where} is an external link (to another file); "
                                      "a field file holds its own data")
            if isinstance(link, h5py.SoftLink):
                raise FileFormatError(f"{path}: {where} is a soft link; a field file holds "
                                      "its data under hard links only")
            item = group[name]
            if isinstance(item, h5py.Group):
                if prefix.count("/") >= 8:
                    raise FileFormatError(f"{path}: groups nested too deeply: not an hcvis field")
                stack.append((where, item))
            elif isinstance(item, h5py.Dataset):
                if item.is_virtual:
                    raise FileFormatError(f"{path}: {where} is a virtual dataset (data in other "
                                          "files); a field file holds its own data")
                if item.id.get_create_plist().get_external_count():
                    raise FileFormatError(f"{path}: {where} keeps its data in an external file; "
                                          "a field file holds its own data")


def read_field(
    path: str, *, dtype: "np.dtype[Any] | type | None" = None
) -> "tuple[str, int, NDArray[np.float64], NDArray[np.int64] | None, NodeStore, NDArray[np.uint8]]":
    """Read a ``.vtkhdf`` field: (family, level, cage_vertices, cage_faces, store, label).

    Raises
    ------
    hcvis.FileFormatError
        For anything that is not a field written by :func:`write_field` (checked before
        allocating for it).
    """
    from .._engine.store import FIGURES_KEY, NodeStore, SolveFigures
    from .._typing import LABEL_BOUNDARY, LABEL_INSIDE, LABEL_OUTSIDE
    from ..cage import Cage
    from ..errors import HcvisInputError
    from .field_checks import STORED_TOLERANCE, check_grid, check_rows

    h5py = _h5py()
    try:
        fh = h5py.File(path, "r")
    except Exception as exc:  # h5py raises OSError and others on garbage
        raise FileFormatError(f"{path}: not a readable HDF5 file ({exc})") from None
    with fh:
        _check_self_contained(h5py, fh, path)
        try:
            root = fh["VTKHDF"]
            meta = fh["hcvis"]
            family = str(meta.attrs["family"])
            level = int(meta.attrs["level"])
            extent = np.asarray(root.attrs["WholeExtent"], dtype=np.int64)
            origin = np.asarray(root.attrs["Origin"], dtype=np.float64)
            spacing = np.asarray(root.attrs["Spacing"], dtype=np.float64)
            label_ds = root["PointData/label"]
            coords = root["PointData/coordinates"]
            vertices3 = np.asarray(root["FieldData/cage_vertices"], dtype=np.float64)
            faces = (np.asarray(root["FieldData/cage_faces"], dtype=np.int64)
                     if "cage_faces" in root["FieldData"] else None)
            kept = (np.asarray(root["FieldData"][FIGURES_KEY], dtype=np.float64)
                    if FIGURES_KEY in root["FieldData"] else None)
        except (KeyError, ValueError, TypeError, OSError) as exc:
            raise FileFormatError(f"{path}: not an hcvis field ({exc})") from None
        if extent.shape != (6,) or np.any(extent[0::2] != 0) or np.any(extent[1::2] < 0):
            raise FileFormatError(f"{path}: bad WholeExtent {extent.tolist()}")
        nx, ny, nz = (int(e) + 1 for e in extent[1::2])
        n_points = nx * ny * nz
        if not (origin.shape == (3,) and spacing.shape == (3,) and np.all(np.isfinite(origin))
                and np.all(spacing > 0) and np.all(np.isfinite(spacing))):
            raise FileFormatError(f"{path}: bad Origin or Spacing")
        if vertices3.ndim != 2 or vertices3.shape[1] != 3:
            raise FileFormatError(f"{path}: cage_vertices has shape {vertices3.shape}")
        n = len(vertices3)
        if label_ds.shape != (nz, ny, nx) or coords.shape != (nz, ny, nx, n):
            raise FileFormatError(
                f"{path}: arrays of shape {label_ds.shape} and {coords.shape} do not match "
                f"the extent {nx} x {ny} x {nz} and {n} cage vertices"
            )
        if coords.dtype not in (np.float32, np.float64) or label_ds.dtype != np.uint8:
            raise FileFormatError(f"{path}: coordinates are {coords.dtype}, label {label_ds.dtype}")
        if nz == 1 and faces is not None:
            raise FileFormatError(f"{path}: a one-plane (2D) grid with cage_faces (a 3D cage)")
        if nz > 1 and faces is None:
            raise FileFormatError(f"{path}: a {nx} x {ny} x {nz} (3D) grid without cage_faces")
        dim = 2 if nz == 1 else 3
        if dim == 2 and np.any(vertices3[:, 2] != 0):
            raise FileFormatError(f"{path}: a 2D field's cage_vertices have z other than 0")
        # the grid its cage and level imply, before the values are looked at
        try:
            cage = Cage(vertices3[:, :dim], faces)
        except (HcvisInputError, ValueError, TypeError) as exc:
            raise FileFormatError(f"{path}: the stored cage is invalid: {exc}") from None
        check_grid(path, cage=cage, level=level, origin=origin, spacing=spacing, dimensions=(nx, ny, nz))
        # sizes: the label first (small), then the stored rows
        have = available_bytes()
        if have is not None and 6 * n_points > USABLE_FRACTION * have:
            raise FileFormatError(f"{path}: a {nx} x {ny} x {nz} grid does not fit in memory")
        label = np.asarray(label_ds).reshape(-1)
        strange = ~np.isin(label, (LABEL_OUTSIDE, LABEL_BOUNDARY, LABEL_INSIDE))
        if strange.any():
            node = int(np.flatnonzero(strange)[0])
            raise FileFormatError(f"{path}: node {node} has label {int(label[node])}: labels are "
                                  "0 (outside), 1 (boundary) or 2 (inside)")
        known = np.flatnonzero(label != LABEL_OUTSIDE)
        itemsize = np.dtype(dtype or coords.dtype).itemsize
        need = NodeStore.bytes_for(n_points, known.size, n, dim, itemsize)
        if have is not None and need > USABLE_FRACTION * have:
            raise FileFormatError(
                f"{path}: its {known.size:,} stored nodes x {n} coordinates need "
                f"{need / 1e9:.1f} GB but {have / 1e9:.1f} GB are available"
            )
        values = np.empty((known.size, n), dtype=dtype or coords.dtype)
        plane = nx * ny
        cz = coords.chunks[0] if coords.chunks else 8
        for z0 in range(0, nz, cz):
            z1 = min(nz, z0 + cz)
            lo, hi = np.searchsorted(known, [z0 * plane, z1 * plane])
            if lo == hi:
                continue
            slab = coords[z0:z1].reshape(-1, n)
            values[lo:hi] = slab[known[lo:hi] - z0 * plane]
            del slab
        if np.isnan(values[:, 0]).any():
            raise FileFormatError(f"{path}: a node labelled inside has no coordinates (NaN)")
        # the raw rows, checked as a .vti's are (junk, inf and 1e300 passed before #24)
        check_rows(path, values, known, cage_vertices=vertices3[:, :dim], family=family,
                   dims=(nx, ny, nz), origin=origin[:dim], spacing=spacing[:dim],
                   tolerance=STORED_TOLERANCE)
    store = NodeStore((nx, ny, nz)[:dim], origin[:dim], float(spacing[0]),
                      vertices3[:, :dim], known, values)
    store.finish()
    if kept is not None and SolveFigures.from_array(kept) is not None:
        store.figures = SolveFigures.from_array(kept)
    return family, level, vertices3[:, :dim], faces, store, label
