"""Scene files: what a saved scene holds (:class:`SceneFile`), read and written as JSON.

A scene file is JSON with ``"format": "hcvis-scene"`` and ``"version": 1``: the cage,
the moved cage, the mesh (a path relative to the scene file, or inline), the level, the
family and view settings; other top-level keys are kept as they are. Every value read is
checked for its type before it is used. Never pickle.
"""

from __future__ import annotations

import contextlib
import math
import os
from dataclasses import dataclass, field as dataclass_field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .atomic import atomic_write_text
from .mesh_io import read_mesh, split_cells
from .point_files import (
    JSON_EXTENSIONS, SCENE_FORMAT, check_extension, dump_json, file_extension, json_faces,
    json_points, load_json, read_text,
)
from .text import check_regular_file, shown_path, shown_value
from ..cage import Cage
from ..errors import CageError, FileFormatError, HcvisInputError
from ..grid import INTERACTIVE_LEVEL

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

SCENE_VERSION = 1


@dataclass
class SceneFile:
    """What a saved scene holds: the cage, the moved cage, the mesh and view settings.

    Attributes
    ----------
    cage : Cage
        The rest cage.
    moved_vertices : (N, dim) float or None
        Current handle positions; ``None`` means the rest cage.
    mesh : pyvista.DataSet or None
        The mesh to deform (read from ``mesh_path`` when that is given).
    mesh_path : str or None
        Where the mesh lives, relative to the scene file's folder (or absolute). When
        ``None`` the mesh (a :class:`pyvista.PolyData`) is stored inline.
    level : int
    family : str
    selected_vertex : int
    cmap : str
    isolines : int or list of float
        A number of isolines, or the isoline values.
    show_edges, show_labels : bool
    extra : dict
        Any other top-level keys of the file (for example the window's ``"view"``
        settings), written back as they are. Must be JSON-serialisable.
    poses : list of dict
        The kept poses, in time order: ``{"name": str, "time": float (seconds, >= 0,
        increasing), "vertices": (N, dim) float}`` (the file's ``"poses"``; none when
        empty).
    """

    cage: Cage
    moved_vertices: NDArray[np.float64] | None = None
    mesh: "pv.DataSet | None" = None
    mesh_path: str | None = None
    level: int = INTERACTIVE_LEVEL
    family: str = "harmonic"
    selected_vertex: int = 0
    cmap: str = "viridis"
    isolines: int | list[float] = 10
    show_edges: bool = True
    show_labels: bool = False
    extra: dict[str, Any] = dataclass_field(default_factory=dict)
    poses: list[dict[str, Any]] = dataclass_field(default_factory=list)


def is_scene_file(path: str | os.PathLike[str]) -> bool:
    """True if ``path`` is a JSON file whose ``"format"`` is ``"hcvis-scene"``."""
    path = os.fspath(path)
    if file_extension(path) not in JSON_EXTENSIONS or not os.path.isfile(path):
        return False
    try:
        data = load_json(path, read_text(path))
    except HcvisInputError:
        return False
    return isinstance(data, dict) and data.get("format") == SCENE_FORMAT


def _inline_mesh(mesh: "pv.DataSet") -> dict[str, Any]:
    import pyvista as pv

    if not isinstance(mesh, pv.PolyData):
        raise HcvisInputError(
            f"a {type(mesh).__name__} mesh cannot be stored inside a scene file: "
            f"save it to a file and give mesh_path"
        )
    out: dict[str, Any] = {"points": np.asarray(mesh.points, dtype=np.float64).tolist()}
    for key, flat in (("verts", mesh.verts), ("lines", mesh.lines), ("faces", mesh.faces)):
        cells = split_cells(np.asarray(flat))
        if cells:
            out[key] = [[int(i) for i in c] for c in cells]
    return out


def _mesh_from_inline(path: str, data: Any) -> "pv.PolyData":
    import pyvista as pv

    if not isinstance(data, dict) or "points" not in data:
        raise FileFormatError(f"{shown_path(path)}: 'mesh' must be an object with 'points' (or 'path')")
    points = json_points(path, data["points"], "mesh points", columns=(2, 3))
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    kwargs: dict[str, NDArray[np.int64]] = {}
    for key in ("verts", "lines", "faces"):
        cells = data.get(key)
        if cells is None:
            continue
        if not isinstance(cells, list) or not all(
            isinstance(c, list) and c and all(isinstance(i, int) and not isinstance(i, bool) for i in c)
            for c in cells
        ):
            raise FileFormatError(f"{shown_path(path)}: mesh {key!r} must be a list of lists of point indices")
        flat = [i for c in cells for i in c]
        if flat and (min(flat) < 0 or max(flat) >= len(points)):
            raise FileFormatError(
                f"{shown_path(path)}: mesh {key!r} refers to a point that does not exist "
                f"(there are {len(points)})"
            )
        kwargs[key] = np.array([x for c in cells for x in (len(c), *c)], dtype=np.int64)
    return pv.PolyData(points, verts=kwargs.get("verts"), lines=kwargs.get("lines"),
                       faces=kwargs.get("faces"))


def write_scene(path: str | os.PathLike[str], scene: SceneFile) -> None:
    """Write ``scene`` as JSON, atomically.

    The mesh is referenced by ``scene.mesh_path`` when that is set (written relative to
    the scene file's folder; the mesh file itself is not written) and stored inline
    otherwise.
    """
    path = os.fspath(path)
    check_extension(path, JSON_EXTENSIONS, "a scene")
    cage = scene.cage
    cage_data: dict[str, Any] = {"vertices": np.asarray(cage.vertices).tolist()}
    if cage.faces is not None:
        cage_data["faces"] = np.asarray(cage.faces).tolist()
    moved = None if scene.moved_vertices is None else cage.moved(scene.moved_vertices).tolist()
    mesh_entry: dict[str, Any] | None = None
    if scene.mesh_path is not None:
        mesh_path = os.fspath(scene.mesh_path)
        if os.path.isabs(mesh_path):
            folder = os.path.dirname(os.path.abspath(path))
            with contextlib.suppress(ValueError):  # another drive on Windows
                mesh_path = os.path.relpath(mesh_path, folder)
        mesh_entry = {"path": mesh_path.replace(os.sep, "/")}
    elif scene.mesh is not None:
        mesh_entry = _inline_mesh(scene.mesh)
    isolines = scene.isolines
    if not isinstance(isolines, (int, np.integer)):
        isolines = [float(v) for v in isolines]
    data = {
        "format": SCENE_FORMAT,
        "version": SCENE_VERSION,
        "cage": cage_data,
        "moved_vertices": moved,
        "mesh": mesh_entry,
        "level": int(scene.level),
        "family": str(scene.family),
        "selected_vertex": int(scene.selected_vertex),
        "cmap": str(scene.cmap),
        "isolines": isolines if isinstance(isolines, list) else int(isolines),
        "show_edges": bool(scene.show_edges),
        "show_labels": bool(scene.show_labels),
        **{k: v for k, v in scene.extra.items() if k not in _SCENE_KEYS},
    }
    if scene.poses:
        data["poses"] = [{"name": str(p["name"]), "time": float(p["time"]),
                          "vertices": cage.moved(p["vertices"]).tolist()} for p in scene.poses]
    atomic_write_text(path, dump_json(data) + "\n")


_SCENE_KEYS = (
    "format", "version", "cage", "moved_vertices", "mesh", "level", "family",
    "selected_vertex", "cmap", "isolines", "show_edges", "show_labels", "poses",
)


def read_scene(path: str | os.PathLike[str]) -> SceneFile:
    """Read a scene file written by :func:`write_scene` (or by hand).

    Raises
    ------
    hcvis.FileFormatError
        The file is not an hcvis scene, a value has the wrong type, the moved cage
        does not match the cage, or the referenced mesh cannot be read.
    hcvis.CageError
        The stored cage is invalid.
    """
    path = os.fspath(path)
    check_extension(path, JSON_EXTENSIONS, "a scene")
    check_regular_file(path)
    data = load_json(path, read_text(path))
    if not isinstance(data, dict) or data.get("format") != SCENE_FORMAT:
        raise FileFormatError(f'{shown_path(path)}: not an hcvis scene file (no "format": "{SCENE_FORMAT}")')
    version = data.get("version")
    if version != SCENE_VERSION:
        raise FileFormatError(
            f"{shown_path(path)}: scene file version {shown_value(version)} is not supported (this hcvis reads "
            f"version {SCENE_VERSION})"
        )
    cage_data = data.get("cage")
    if not isinstance(cage_data, dict) or "vertices" not in cage_data:
        raise FileFormatError(f"{shown_path(path)}: 'cage' must be an object with 'vertices'")
    vertices = json_points(path, cage_data["vertices"], "cage vertices", columns=(2, 3))
    faces = json_faces(path, cage_data["faces"]) if cage_data.get("faces") is not None else None
    try:
        cage = Cage(vertices, faces)
    except CageError as exc:
        raise CageError(f"{shown_path(path)}: {exc}") from None

    moved = None
    if data.get("moved_vertices") is not None:
        moved = json_points(path, data["moved_vertices"], "moved_vertices", columns=(2, 3))
        if moved.shape != cage.vertices.shape:
            raise FileFormatError(
                f"{shown_path(path)}: 'moved_vertices' has {len(moved)} points of dimension "
                f"{moved.shape[1]}, the cage {cage.n_vertices} of dimension {cage.dim}"
            )

    if "view" in data and not isinstance(data["view"], dict):  # was ignored silently (#24)
        raise FileFormatError(f"{shown_path(path)}: 'view' must be an object of view settings, "
                              f"not {shown_value(data['view'])}")
    mesh = None
    mesh_path = None
    mesh_entry = data.get("mesh")
    if isinstance(mesh_entry, dict) and "path" in mesh_entry:
        mesh_path = mesh_entry["path"]
        if not isinstance(mesh_path, str) or not mesh_path:
            raise FileFormatError(f"{shown_path(path)}: mesh 'path' must be a file name")
        if "\x00" in mesh_path or any(0xD800 <= ord(ch) <= 0xDFFF for ch in mesh_path):
            # a NUL or a lone surrogate made os.stat / the encoder raise (#24)
            raise FileFormatError(f"{shown_path(path)}: mesh 'path' {shown_value(mesh_path)} is not "
                                  "a file name (it holds a NUL or a lone surrogate)")
        full = mesh_path if os.path.isabs(mesh_path) else os.path.join(
            os.path.dirname(os.path.abspath(path)), mesh_path
        )
        try:
            mesh = read_mesh(full)
        except FileFormatError as exc:
            raise FileFormatError(f"{shown_path(path)}: its mesh cannot be read: {exc}") from None
    elif mesh_entry is not None:
        mesh = _mesh_from_inline(path, mesh_entry)

    def get(key: str, kind: type | tuple[type, ...], default: Any) -> Any:
        value = data.get(key, default)
        if isinstance(value, bool) and kind is not bool:
            ok = False
        else:
            ok = isinstance(value, kind)
        if not ok:
            raise FileFormatError(f"{shown_path(path)}: {key!r} has the wrong type ({shown_value(value)})")
        return value

    level = get("level", int, INTERACTIVE_LEVEL)
    family = get("family", str, "harmonic")
    selected = get("selected_vertex", int, 0)
    if not 0 <= selected < cage.n_vertices:
        raise FileFormatError(
            f"{shown_path(path)}: 'selected_vertex' is {selected}, the cage has {cage.n_vertices} vertices"
        )
    cmap = get("cmap", str, "viridis")
    isolines = data.get("isolines", 10)
    if isinstance(isolines, bool) or not (
        isinstance(isolines, int)
        or (isinstance(isolines, list) and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in isolines
        ))
    ):
        raise FileFormatError(
            f"{shown_path(path)}: 'isolines' must be a count or a list of values, got {shown_value(isolines)}"
        )
    if isinstance(isolines, list):
        isolines = [float(v) for v in isolines]
    show_edges = get("show_edges", bool, True)
    show_labels = get("show_labels", bool, False)
    extra = {k: v for k, v in data.items() if k not in _SCENE_KEYS}
    poses = _read_poses(path, data.get("poses", []), cage)
    return SceneFile(
        cage=cage,
        moved_vertices=moved,
        mesh=mesh,
        mesh_path=mesh_path,
        level=level,
        family=family,
        selected_vertex=selected,
        cmap=cmap,
        isolines=isolines,
        show_edges=show_edges,
        show_labels=show_labels,
        extra=extra,
        poses=poses,
    )


def _read_poses(path: str, entries: Any, cage: Cage) -> list[dict[str, Any]]:
    """The ``"poses"`` of a scene file, checked: names unique text, times increasing
    numbers >= 0, vertices matching the cage."""
    if not isinstance(entries, list):
        raise FileFormatError(f"{shown_path(path)}: 'poses' must be a list, got {shown_value(entries)}")
    poses: list[dict[str, Any]] = []
    for k, entry in enumerate(entries):
        where = f"{shown_path(path)}: pose {k}"
        if not isinstance(entry, dict) or not {"name", "time", "vertices"} <= set(entry):
            raise FileFormatError(f"{where} must be an object with 'name', 'time' and 'vertices'")
        name, time = entry["name"], entry["time"]
        if not isinstance(name, str) or not name.strip() or any(p["name"] == name for p in poses):
            raise FileFormatError(f"{where}: 'name' must be a text of its own, got {shown_value(name)}")
        if isinstance(time, bool) or not isinstance(time, (int, float)) or not math.isfinite(time) \
                or time < 0 or (poses and time <= poses[-1]["time"]):
            raise FileFormatError(f"{where}: 'time' must be a number of seconds >= 0, after the "
                                  f"pose before, got {shown_value(time)}")
        vertices = json_points(path, entry["vertices"], f"pose {k} vertices", columns=(2, 3))
        if vertices.shape != cage.vertices.shape:
            raise FileFormatError(f"{where} has {len(vertices)} vertices of dimension "
                                  f"{vertices.shape[1]}, the cage {cage.n_vertices} of dimension {cage.dim}")
        poses.append({"name": name, "time": float(time), "vertices": vertices})
    return poses
