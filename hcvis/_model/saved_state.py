"""What a saved scene keeps of a model, both ways, and whether the model still matches it.

* :func:`scene_file_of` -- the :class:`hcvis.io.SceneFile` of a model's state (what
  :meth:`hcvis.model.Model.to_scene_file` hands to :func:`hcvis.io.write_scene`);
* :func:`view_of_scene` -- every view setting a scene file holds, its own keys and the
  ones under ``extra["view"]`` (what :meth:`~hcvis.model.Model.load_scene_file` sets);
* :func:`saved_key` and :func:`same_saved` -- what a scene file keeps, as a key to
  compare with the key of the last save (a model's ``dirty`` flag).

No Qt, no plotting, no model: plain values in, plain values out.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..cage import Cage
from ..view import EXTRA_VIEW_FIELDS, UNSAVED_VIEW_FIELDS, VIEW_FIELDS, ViewSettings, same_setting

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from ..io import SceneFile

__all__ = ["saved_key", "same_saved", "scene_file_of", "view_of_scene"]


def scene_file_of(
    *,
    cage: Cage,
    moved_vertices: NDArray[np.float64] | None,
    mesh: "pv.DataSet | None",
    mesh_path: str | None,
    level: int,
    family: str,
    view: ViewSettings,
    poses: tuple = (),
) -> "SceneFile":
    """The scene file of a state: the cage, a copy of the moved cage, the mesh (by path
    when it has one), level, family and every saved view setting.

    Parameters
    ----------
    cage : Cage
    moved_vertices : (N, dim) float or None
    mesh : pyvista.DataSet or None
    mesh_path : str or None
    level : int
    family : str
    view : ViewSettings
    poses : tuple of hcvis._model.poses.Pose
    """
    from ..io import SceneFile  # files load only when a scene is saved

    return SceneFile(
        cage=cage,
        moved_vertices=None if moved_vertices is None else moved_vertices.copy(),
        mesh=mesh,
        mesh_path=mesh_path,
        level=level,
        family=family,
        selected_vertex=view.selected_vertex,
        cmap=view.cmap,
        isolines=list(view.isolines) if not isinstance(view.isolines, int) else view.isolines,
        show_edges=view.show_edges,
        show_labels=view.show_labels,
        extra={"view": {name: getattr(view, name) for name in EXTRA_VIEW_FIELDS}},
        poses=[{"name": p.name, "time": p.time, "vertices": np.array(p.vertices)} for p in poses],
    )


def view_of_scene(scene: "SceneFile") -> dict[str, Any]:
    """The view settings ``scene`` holds, by :class:`ViewSettings` field name, not checked.

    The scene file's own keys (selected vertex, colour map, isolines, edges, labels) and
    those of :data:`hcvis.view.EXTRA_VIEW_FIELDS` found under ``extra["view"]``; other
    entries there are ignored.
    """
    view = {
        "selected_vertex": scene.selected_vertex,
        "cmap": scene.cmap,
        "isolines": scene.isolines,
        "show_edges": scene.show_edges,
        "show_labels": scene.show_labels,
    }
    extra_view = getattr(scene, "extra", {}).get("view")
    if isinstance(extra_view, dict):
        view.update({k: v for k, v in extra_view.items() if k in EXTRA_VIEW_FIELDS})
    return view


def saved_key(
    *,
    cage: Cage | None,
    moved_vertices: NDArray[np.float64] | None,
    mesh: Any,
    mesh_path: str | None,
    level: int,
    family: str,
    view: ViewSettings,
    poses: tuple = (),
) -> tuple[Any, ...]:
    """What a scene file keeps of a state, to compare with :func:`same_saved`.

    A moved cage with every handle at rest is the rest cage; the mesh is compared by
    identity; view settings that do not make a model dirty
    (:data:`hcvis.view.UNSAVED_VIEW_FIELDS`) are left out.
    """
    moved = moved_vertices
    if moved is not None and cage is not None and np.array_equal(moved, cage.vertices):
        moved = None  # every handle at rest: the same scene
    settings = tuple(getattr(view, name) for name in VIEW_FIELDS if name not in UNSAVED_VIEW_FIELDS)
    kept = tuple((p.name, p.time, p.vertices) for p in poses)
    return (cage, moved, _Same(mesh), mesh_path, level, family, settings, kept)


def same_saved(a: tuple[Any, ...], b: tuple[Any, ...]) -> bool:
    """True if two :func:`saved_key` keys are the same scene (arrays by value, cages by
    equality, meshes by identity, settings as :func:`hcvis.view.same_setting`)."""
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if not (isinstance(x, np.ndarray) and isinstance(y, np.ndarray)
                    and np.array_equal(x, y)):
                return False
        elif isinstance(x, Cage) or isinstance(y, Cage):
            if not (x is y or (isinstance(x, Cage) and isinstance(y, Cage) and x == y)):
                return False
        elif isinstance(x, tuple) and isinstance(y, tuple):
            if not same_saved(x, y):
                return False
        elif isinstance(x, _Same) or isinstance(y, _Same):
            if x != y:
                return False
        elif x is not y and not same_setting(x, y):
            return False
    return True


class _Same:
    """Compares by identity (a mesh is the same mesh, not an equal one)."""

    def __init__(self, obj: Any) -> None:
        self.obj = obj

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Same) and other.obj is self.obj

    __hash__ = None  # type: ignore[assignment]
