"""The model: the one source of truth for what hcvis shows and edits.

A :class:`Model` holds the rest cage, the current (moved) handle positions, the mesh,
the computed coordinate field and its binding to the mesh (a :class:`hcvis.Deformer`),
and the view settings. It is pure: no Qt, no plotting. The scene
(:mod:`hcvis.scene`) and the window subscribe to its events and follow it; widgets
change the model through its methods, never each other's actors.

Events
------
``model.on(name, callback)`` registers ``callback(event)`` for one of

* ``"cage"``  -- the rest cage was replaced (moved vertices are reset, the field is stale);
* ``"mesh"``  -- the mesh was replaced (or removed);
* ``"field"`` -- a field was set, or it became stale;
* ``"moved"`` -- the moved cage changed (a drag step, undo/redo, reset);
* ``"view"``  -- view settings changed (``event.changed`` names them);
* ``"options"`` -- the level or the family the next computation uses changed
  (``event.changed`` names which: ``"level"``, ``"family"``).

``event`` is a :class:`ModelEvent` with ``.type``, ``.model``, ``.changed`` (the view
settings that changed, for ``"view"``; the options, for ``"options"``) and ``.index`` (the vertex that moved, when a
single vertex moved). Callbacks run synchronously, in registration order, on the
thread that changed the model: change the model from the interface thread only
(compute a field elsewhere with :func:`hcvis.coordinate_field`, then hand it to
:meth:`Model.set_field` on the interface thread).

Undo history
------------
The history records the rest cage, the moved cage and the mesh. A drag
(``begin_drag()``, any number of ``move_vertex`` calls, ``end_drag()``) is one step, and
so is anything else between ``begin_step()`` and ``end_step()`` (a polygon drawn click by
click); ``move_vertex`` outside a step, ``set_moved``, ``reset_moved``, ``set_cage`` and
``set_mesh`` are one step each. A change that changes nothing (a handle pressed and let
go where it was) records nothing. Undoing a new cage brings the old one back, with its
field and binding when the model still has them: the field of the cage before a cage
change is kept aside (up to :data:`SPARE_FIELD_BYTES`) even after the new cage's field
is computed, so undo and redo of a cage change keep both fields current.
:meth:`clear_history` forgets every step.

Saved state
-----------
:attr:`Model.dirty` compares what a scene file keeps (cage, moved cage, mesh, level,
family, view settings except the selected vertex) with the state of the last
:meth:`mark_saved`: undoing back to the saved state makes the model clean again.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._model import poses as poses_edit
from ._model.events import EventSource
from ._model.history import History
from ._model.poses import Pose, same_poses
from ._typing import ProgressCallback
from .cage import Cage
from .deform import Deformer
from .errors import CageError, HcvisInputError
from .field import CoordinateField, check_family
from .grid import INTERACTIVE_LEVEL, check_level
from ._model.saved_state import saved_key, same_saved, scene_file_of, view_of_scene
from .view import (  # noqa: F401 (MODES, the checks and ViewSettings: the model's API too)
    EDGES_UP_TO_FACES,
    EXTRA_VIEW_FIELDS,
    MAX_ISOLINES,
    MESH_COLOURINGS,
    MODES,
    UNSAVED_VIEW_FIELDS,
    UP_AXES,
    VIEW_FIELDS,
    ViewSettings,
    check_cmap,
    check_isolines,
    check_isosurfaces,
    check_view_setting,
    same_setting,
)

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from .animation import PoseSequence
    from .io import SceneFile

__all__ = ["EVENTS", "MESH_COLOURINGS", "MODES", "Model", "ModelEvent", "ViewSettings",
           "compute_and_bind"]

#: A field up to this size (bytes) is kept aside when the cage changes, so that undoing
#: the change brings it back without computing it again (the model then holds two).
SPARE_FIELD_BYTES = 4 << 30
#: Names of the events a :class:`Model` emits.
EVENTS = ("cage", "mesh", "field", "moved", "view", "poses", "options")


@dataclass(frozen=True)
class ModelEvent:
    """What a model's callbacks receive.

    Attributes
    ----------
    type : str
        One of :data:`EVENTS`.
    model : Model
    changed : frozenset of str
        For ``"view"``: the names of the view settings that changed; for
        ``"options"``: ``"level"`` and/or ``"family"``.
    index : int or None
        For ``"moved"``: the vertex that moved when exactly one did, else ``None``.
    """

    type: str
    model: "Model"
    changed: frozenset[str] = frozenset()
    index: int | None = None


@dataclass(frozen=True)
class _State:
    """One step of the undo history: what :meth:`Model.undo` puts back."""

    cage: Cage | None
    moved: NDArray[np.float64] | None
    mesh: Any
    mesh_path: str | None
    poses: tuple = ()


class Model(EventSource):
    """Cage, moved cage, mesh, field, binding and view settings, with events and undo.

    Parameters
    ----------
    cage : Cage, optional
    mesh : pyvista.DataSet, optional
    level : int, keyword-only
        Grid level used by :meth:`compute`.
    family : str, keyword-only
        Coordinate family used by :meth:`compute` (one of ``hcvis.field.FAMILIES``).

    Attributes
    ----------
    cage : Cage or None
        The rest cage.
    moved_vertices : (N, dim) float or None
        Current handle positions; ``None`` while the cage is at rest.
    mesh : pyvista.DataSet or None
    mesh_path : str or None
        Where the mesh was read from, if known (kept in saved scenes).
    field : CoordinateField or None
    field_stale : bool
        True when there is no field for the current cage (never computed, or the cage
        changed since); the deformer is then ``None``.
    deformer : hcvis.Deformer or None
        The mesh bound to the field (when both exist and the field is current).
    view : ViewSettings
    dirty : bool
        True when something changed since the model was made or :meth:`mark_saved`.

    Examples
    --------
    >>> import hcvis
    >>> from hcvis.model import Model
    >>> model = Model(hcvis.Cage([[0, 0], [1, 0], [1, 1], [0, 1]]), level=4)
    >>> seen = []
    >>> model.on("moved", lambda event: seen.append(event.index))
    >>> model.move_vertex(2, (1.5, 1.5))
    >>> seen
    [2]
    >>> model.undo(); model.moved_vertices is None
    True
    """

    _event_kind = "model event"

    def __init__(
        self,
        cage: Cage | None = None,
        mesh: "pv.DataSet | None" = None,
        *,
        level: int = INTERACTIVE_LEVEL,
        family: str = "harmonic",
    ) -> None:
        self._init_events(EVENTS)
        self.cage: Cage | None = None
        self.moved_vertices: NDArray[np.float64] | None = None
        self.mesh: "pv.DataSet | None" = None
        self.mesh_path: str | None = None
        self.field: CoordinateField | None = None
        self.field_stale: bool = True
        self.deformer: "Deformer | None" = None
        #: The field (and its binding) of the cage before a cage change, kept aside so
        #: that undoing the change brings it back current (see SPARE_FIELD_BYTES).
        self._spare: "tuple[CoordinateField, Deformer | None] | None" = None
        #: The kept poses, in time order (:mod:`hcvis._model.poses`; the pose list and
        #: timeline of the window, the scene file's ``"poses"``).
        self.poses: tuple[Pose, ...] = ()
        self.view = ViewSettings()
        self._level = _check_level_any(level, None)
        self._family = check_family(family)
        self._history: History[_State] = History()
        self._forced_dirty = False
        self._saved: tuple[Any, ...] = ()
        if cage is not None:
            self.set_cage(cage)
        if mesh is not None:
            self.set_mesh(mesh)
        self.clear_history()
        self.mark_saved()

    # -- events (on, off, disconnect: hcvis._model.events.EventSource) -------------------
    def _emit(self, event: str, *, changed: Sequence[str] = (), index: int | None = None) -> None:
        self._call(event, ModelEvent(event, self, frozenset(changed), index))

    # -- compute options ------------------------------------------------------------
    @property
    def level(self) -> int:
        """Grid level :meth:`compute` uses (2**level cells along the longest side)."""
        return self._level

    @level.setter
    def level(self, level: int) -> None:
        level = _check_level_any(level, self.cage.dim if self.cage is not None else None)
        self._set_options(level=level)

    @property
    def family(self) -> str:
        """Coordinate family :meth:`compute` uses (``"harmonic"`` or ``"mean-value"``)."""
        return self._family

    @family.setter
    def family(self, family: str) -> None:
        self._set_options(family=check_family(family))

    def _set_options(self, *, level: int | None = None, family: str | None = None) -> None:
        """Change the level and/or the family; emits ``"options"`` naming what changed."""
        changed = []
        if level is not None and level != self._level:
            self._level = level
            changed.append("level")
        if family is not None and family != self._family:
            self._family = family
            changed.append("family")
        if changed:
            self._emit("options", changed=changed)

    def mesh_fits(self, dim: int) -> bool:
        """True if the mesh (or no mesh) can be deformed by a ``dim``-D cage."""
        return _fits(dim, self.mesh)

    @property
    def dim(self) -> int | None:
        """2 or 3 (the cage's dimension), ``None`` without a cage."""
        return None if self.cage is None else self.cage.dim

    @property
    def mesh_dim(self) -> int | None:
        """2 for a mesh in the z = 0 plane, 3 for any other, ``None`` for no mesh or no
        points: the rule by which a 2D cage deforms a mesh only when every z is 0."""
        mesh = self.mesh
        if mesh is None or not mesh.n_points:
            return None
        return 2 if not np.any(np.asarray(mesh.points)[:, 2]) else 3

    # -- cage, mesh, field ----------------------------------------------------------
    def set_cage(self, cage: Cage | ArrayLike) -> None:
        """Replace the rest cage (one undo step).

        Resets the moved cage, marks the field stale (the old field is kept in
        :attr:`field` until a new one is set, but the deformer is dropped) and clamps the
        selected vertex. Emits ``"cage"`` and ``"field"`` (and ``"view"`` if the selected
        vertex changed).

        Raises
        ------
        hcvis.CageError
            For an invalid cage (nothing changes).
        hcvis.HcvisInputError
            When the mesh does not fit the cage (a 2D cage needs a flat mesh).
        """
        if not isinstance(cage, Cage):
            cage = Cage(cage)
        _check_fits(cage.dim, self.mesh)
        self._record()
        if self.poses and self.poses[0].vertices.shape != np.shape(cage.vertices):
            self.poses = ()  # kept for another cage: they go with it (undo brings them back)
            self._emit("poses")
        self._replace_cage(cage)

    def _replace_cage(self, cage: Cage | None, moved: NDArray[np.float64] | None = None) -> None:
        """Use ``cage`` (and ``moved``) and tell the listeners; no undo step.

        A field that does not fit ``cage`` is kept aside with its binding, and the one
        kept aside comes back when it fits (undo or redo of a cage change: no "press 5",
        no binding again).
        """
        kept = None
        field = self.field
        if field is not None and field.cage != cage:
            spare, self._spare = self._spare, None
            binding = self.deformer
            if self.field_stale:  # its binding, if any, was kept aside with it before
                binding = spare[1] if spare is not None and spare[0] is field else None
            if field.nbytes <= SPARE_FIELD_BYTES:
                self._spare = (field, binding)
            if spare is not None and spare[0] is not field and spare[0].cage == cage:
                self.field, kept = spare
        self.cage = cage
        self.moved_vertices = moved
        self.field_stale = self.field is None or cage is None or self.field.cage != cage
        self._bind(kept)
        # clamp before anyone hears of the new cage, so no listener sees a selected
        # vertex the cage does not have
        reselect = cage is not None and self.view.selected_vertex >= cage.n_vertices
        if reselect:
            self.view.selected_vertex = 0
        self._emit("cage")
        self._emit("field")
        if reselect:
            self._emit("view", changed=("selected_vertex",))

    def clear(self) -> None:
        """Forget the cage, its moves and the mesh (File > New): one undo step, which
        brings them back (the field too: it is kept aside)."""
        if self.cage is None and self.mesh is None:
            return
        self.begin_step()
        try:
            if self.mesh is not None:
                self.set_mesh(None)
            if self.cage is not None:
                self._record()
                if self.poses:
                    self.poses = ()  # they go with the cage (undo brings them back)
                    self._emit("poses")
                self._replace_cage(None)
        finally:
            self.end_step()

    def clear_history(self) -> None:
        """Forget every undo and redo step (for example after opening a scene)."""
        self._history.clear()

    def set_mesh(self, mesh: "pv.DataSet | None", *, path: str | None = None) -> None:
        """Replace the mesh (``None`` removes it) and bind it to the field if current.

        Parameters
        ----------
        mesh : pyvista.DataSet or None
            2D meshes lie in the z = 0 plane.
        path : str, keyword-only, optional
            Where the mesh came from (kept in saved scenes as ``mesh_path``).
        """
        if mesh is not None and not hasattr(mesh, "points"):
            raise HcvisInputError(
                f"a mesh must be a pyvista dataset with points, got {type(mesh).__name__}"
            )
        if self.cage is not None:
            _check_fits(self.cage.dim, mesh)
        self._record()
        self.mesh = mesh
        self.mesh_path = path
        # a mesh of many faces is shown without its edges (they would hide its colours
        # and shading); key 4 shows them
        edges_off = (mesh is not None and self.view.show_edges
                     and int(getattr(mesh, "n_cells", 0)) > EDGES_UP_TO_FACES)
        if edges_off:
            self.view.show_edges = False
        self._bind()
        self._emit("mesh")
        if edges_off:
            self._emit("view", changed=("show_edges",))

    def set_field(self, field: CoordinateField, *, deformer: "Deformer | None" = None) -> None:
        """Use ``field`` (computed elsewhere or loaded from a file).

        Without a cage the model adopts the field's cage. A field for a different cage
        than the model's is kept but marked stale. The model's level and family follow
        the field's. Emits ``"field"`` (and ``"cage"`` when the cage was adopted).

        Parameters
        ----------
        field : CoordinateField
        deformer : hcvis.Deformer, keyword-only, optional
            The mesh already bound to ``field`` (in a worker thread): used when it is
            this field's binding of the model's current mesh, else the mesh is bound here.
        """
        if not isinstance(field, CoordinateField):
            raise HcvisInputError(
                f"set_field needs a CoordinateField, got {type(field).__name__}"
            )
        options = {"level": field.level, "family": field.family or self._family}
        options = {name: value for name, value in options.items() if value != getattr(self, name)}
        self._level = field.level
        self._family = field.family or self._family
        self.field = field
        if self.cage is None:
            self.set_cage(field.cage)  # emits "cage" and "field", binds the mesh
        else:
            self.field_stale = field.cage != self.cage
            if (
                deformer is not None and not self.field_stale and self.mesh is not None
                and deformer.field is field and getattr(deformer, "mesh", None) is self.mesh
            ):
                self.deformer = deformer
            else:
                self._bind()
            self._emit("field")
        if options:  # after the field: listeners see the model whole
            self._emit("options", changed=tuple(options))

    def compute(self, progress: ProgressCallback | None = None) -> CoordinateField:
        """Compute the field of the current cage at :attr:`level` and use it.

        Runs on the calling thread and emits ``"field"`` there. To compute off the
        interface thread, call ``hcvis.coordinate_field(model.cage, family=model.family,
        level=model.level, progress=...)`` in the worker and :meth:`set_field` with the
        result on the interface thread.

        Parameters
        ----------
        progress : callable, optional
            ``progress(fraction, stage)``; may raise :class:`hcvis.Cancelled`, which
            leaves the model unchanged.

        Returns
        -------
        CoordinateField
        """
        from .field import coordinate_field

        if self.cage is None:
            raise HcvisInputError("there is no cage to compute coordinates for")
        field = coordinate_field(
            self.cage, family=self.family, level=self.level, progress=progress
        )
        self.set_field(field)
        return field

    def _bind(self, kept: "Deformer | None" = None) -> None:
        """(Re)bind the mesh to the field when both exist and the field is current
        (``kept``: a binding made before, used when it is this field's of this mesh)."""
        self.deformer = None
        if self.mesh is None or self.field is None or self.field_stale:
            return
        if kept is not None and kept.field is self.field and getattr(kept, "mesh", None) is self.mesh:
            self.deformer = kept
            return
        self.deformer = Deformer(self.field, self.mesh)

    # -- moving the cage ------------------------------------------------------------
    @property
    def current_vertices(self) -> NDArray[np.float64] | None:
        """(N, dim) float: the moved cage, or the rest cage's vertices while at rest."""
        if self.moved_vertices is not None:
            return self.moved_vertices
        return None if self.cage is None else self.cage.vertices

    @property
    def is_moved(self) -> bool:
        """True when some handle is away from its rest position."""
        return self.moved_vertices is not None and not np.array_equal(
            self.moved_vertices, self._require_cage().vertices
        )

    def move_vertex(self, index: int, position: ArrayLike) -> None:
        """Move handle ``index`` to ``position`` ((dim,) float). Emits ``"moved"``."""
        cage = self._require_cage()
        index = self._check_vertex(index)
        try:
            p = np.asarray(position, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise CageError(f"position of vertex {index} is not numbers: {exc}") from None
        if p.shape[0] == 3 and cage.dim == 2:
            p = p[:2]  # a picked point in the z = 0 plane
        if p.shape != (cage.dim,) or not np.isfinite(p).all():
            raise CageError(
                f"position of vertex {index} must be {cage.dim} finite numbers, got {p.tolist()}"
            )
        before = self.moved_vertices
        current = cage.vertices if before is None else before
        if np.array_equal(current[index], p):
            return  # pressed and let go where it was: no edit
        moved = current.copy()
        moved[index] = p
        self._record()
        self.moved_vertices = moved
        self._emit("moved", index=index)

    def set_moved(self, vertices: ArrayLike | None) -> None:
        """Set every handle at once ((N, dim) float, or ``None`` for the rest cage)."""
        cage = self._require_cage()
        moved = None if vertices is None else cage.moved(vertices)
        if _same_positions(moved, self.moved_vertices):
            return
        self._record()
        self.moved_vertices = moved
        self._emit("moved")

    def reset_moved(self) -> None:
        """Put every handle back at its rest position (one undo step)."""
        if self.moved_vertices is None:
            return
        self.set_moved(None)

    # -- poses (the pose list and the timeline) ---------------------------------------
    def keep_pose(self, name: str | None = None, *, time: float | None = None) -> int:
        """Keep the current cage (moved or at rest) as a pose; one undo step.

        Parameters
        ----------
        name : str, optional
            Default ``"pose K"``; names are unique.
        time : float, keyword-only, optional
            Seconds on the timeline (default one second after the last pose, 0 for the
            first); two poses cannot share a time.

        Returns
        -------
        int
            The new pose's index (poses are kept in time order). Emits ``"poses"``.
        """
        cage = self._require_cage()
        current = cage.vertices if self.moved_vertices is None else self.moved_vertices
        poses, index = poses_edit.added(self.poses, current, name=name, time=time)
        self._set_poses(poses)
        return index

    def go_to_pose(self, index: int) -> None:
        """Move the cage to pose ``index`` (one undo step, as :meth:`set_moved`)."""
        pose = self.poses[poses_edit.check_index(self.poses, index)]
        self.set_moved(pose.vertices)

    def rename_pose(self, index: int, name: str) -> None:
        """Rename pose ``index`` (one undo step; emits ``"poses"``)."""
        self._set_poses(poses_edit.renamed(self.poses, index, name))

    def set_pose_time(self, index: int, time: float) -> None:
        """Move pose ``index`` to ``time`` seconds (one undo step; the order follows)."""
        self._set_poses(poses_edit.retimed(self.poses, index, time))

    def delete_pose(self, index: int) -> None:
        """Forget pose ``index`` (one undo step; emits ``"poses"``)."""
        self._set_poses(poses_edit.removed(self.poses, index))

    def _set_poses(self, poses: "tuple[Pose, ...]") -> None:
        if poses_edit.same_poses(poses, self.poses):
            return
        self._record()
        self.poses = poses
        self._emit("poses")

    def pose_sequence(self, interpolation: str = "linear") -> "PoseSequence":
        """The kept poses as a :class:`hcvis.animation.PoseSequence` (their times).

        Raises
        ------
        hcvis.HcvisInputError
            With no pose kept.
        """
        from .animation import PoseSequence

        if not self.poses:
            raise HcvisInputError("no pose is kept: keep the current cage as a pose first")
        return PoseSequence.make(self._require_cage(), [p.vertices for p in self.poses],
                                 times=[p.time for p in self.poses], interpolation=interpolation)

    def show_time(self, time: float, interpolation: str = "linear") -> None:
        """Move the cage to the poses' interpolated cage at ``time`` seconds (a timeline
        scrub; wrap a scrub in :meth:`begin_step`/:meth:`end_step` for one undo step)."""
        self.set_moved(self.pose_sequence(interpolation).cages_at([float(time)])[0])

    def begin_step(self) -> None:
        """Start one undo step: the changes until :meth:`end_step` are undone together."""
        self._history.begin_step()

    def end_step(self) -> None:
        """End the step started by :meth:`begin_step` (no-op outside a step)."""
        self._history.end_step()

    def begin_drag(self) -> None:
        """Start a drag: the moves until :meth:`end_drag` make one undo step."""
        self._require_cage()
        self.begin_step()

    def end_drag(self) -> None:
        """End a drag (one undo step if the cage moved during it)."""
        self.end_step()

    @property
    def dragging(self) -> bool:
        """True between :meth:`begin_step` (or :meth:`begin_drag`) and its end."""
        return self._history.in_step

    def _snapshot(self) -> _State:
        moved = None if self.moved_vertices is None else self.moved_vertices.copy()
        return _State(self.cage, moved, self.mesh, self.mesh_path, self.poses)

    def _record(self) -> None:
        """Put the state before a change on the undo list (once per step)."""
        self._history.record(self._snapshot)

    def _restore(self, state: _State) -> None:
        """Go to ``state`` and tell the listeners what changed."""
        moved = None if state.moved is None else state.moved.copy()
        if not same_poses(state.poses, self.poses):
            self.poses = state.poses
            self._emit("poses")
        if state.cage is not self.cage:
            if state.mesh is not self.mesh:
                self.mesh, self.mesh_path = state.mesh, state.mesh_path
                self._replace_cage(state.cage, moved)  # binds the mesh
                self._emit("mesh")
            else:
                self._replace_cage(state.cage, moved)
            return
        if state.mesh is not self.mesh:
            self.mesh, self.mesh_path = state.mesh, state.mesh_path
            self._bind()
            self._emit("mesh")
        if not _same_positions(moved, self.moved_vertices):
            self.moved_vertices = moved
            self._emit("moved")

    @property
    def can_undo(self) -> bool:
        return self._history.can_undo

    @property
    def can_redo(self) -> bool:
        return self._history.can_redo

    def undo(self) -> None:
        """Go back one step of the history (no-op if there is none)."""
        state = self._history.undo(self._snapshot)
        if state is not None:
            self._restore(state)

    def redo(self) -> None:
        """Go forward one step (no-op if there is none)."""
        state = self._history.redo(self._snapshot)
        if state is not None:
            self._restore(state)

    # -- view -----------------------------------------------------------------------
    def select_vertex(self, index: int) -> None:
        """Show vertex ``index``'s coordinate (and highlight its handle)."""
        self.set_view(selected_vertex=index)

    def set_view(self, **changes: Any) -> None:
        """Change view settings (names of :class:`ViewSettings` fields).

        Values are checked first; nothing changes if one is invalid. Emits one
        ``"view"`` event naming the settings whose value actually changed.

        Raises
        ------
        hcvis.HcvisInputError
            For an unknown setting or a bad value (the message says which and why).
        """
        checked = {name: self._check_view(name, value) for name, value in changes.items()}
        changed = []
        for name, value in checked.items():
            if not same_setting(getattr(self.view, name), value):
                setattr(self.view, name, value)
                changed.append(name)
        if changed:
            self._emit("view", changed=changed)

    def _check_view(self, name: str, value: Any) -> Any:
        if name == "selected_vertex":
            return self._check_vertex(value)
        return check_view_setting(name, value)

    def _check_vertex(self, index: Any) -> int:
        cage = self._require_cage()
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
            raise HcvisInputError(f"a cage vertex is a whole number, got {index!r}")
        if not 0 <= int(index) < cage.n_vertices:
            raise HcvisInputError(
                f"cage vertex {int(index)} does not exist: the cage has vertices "
                f"0 to {cage.n_vertices - 1}"
            )
        return int(index)

    def _require_cage(self) -> Cage:
        if self.cage is None:
            raise HcvisInputError("the model has no cage yet")
        return self.cage

    # -- results --------------------------------------------------------------------
    def rest_points(self) -> NDArray[np.float64] | None:
        """(M, dim) float: the mesh's points at rest, ``None`` without a mesh."""
        if self.mesh is None:
            return None
        points = np.asarray(self.mesh.points, dtype=np.float64)
        dim = self.dim or points.shape[1]
        return points[:, :dim]

    def deformed_points(
        self, *, out: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64] | None:
        """(M, dim) float: the mesh's points for the current cage.

        The rest points while the cage is at rest or there is no current field
        (nothing can follow the cage then); ``None`` without a mesh. With ``out``, a
        writable (M, dim) float64 array, they are written there (and it is returned):
        a painter passes the points array it draws, which saves a copy per drag step.
        """
        if self.mesh is None:
            return None
        if self.moved_vertices is None or self.deformer is None:
            rest = self.rest_points()
            if out is None or rest is None:
                return rest
            np.copyto(out, rest)
            return out
        return np.asarray(self.deformer.deform(self.moved_vertices, out=out))

    def deformed_mesh(self) -> "pv.DataSet | None":
        """A copy of the mesh at its points for the current cage (what File > Export
        writes), ``None`` without a mesh.

        Made by :meth:`hcvis.Deformer.deformed_mesh` (the same as ``hcvis deform``) when
        the mesh is bound to a current field; otherwise a copy of the mesh at rest.
        """
        if self.mesh is None:
            return None
        if self.deformer is None:
            return self.mesh.copy(deep=True)
        current = self.current_vertices
        assert current is not None  # (a deformer has a cage)
        return self.deformer.deformed_mesh(current)

    # -- files ----------------------------------------------------------------------
    def mark_saved(self) -> None:
        """Record that the current state was saved (``dirty`` becomes False)."""
        self._forced_dirty = False
        self._saved = self._saved_key()

    @property
    def dirty(self) -> bool:
        """True when what a scene file keeps differs from the last :meth:`mark_saved`;
        never without a cage (a scene file needs one: there is nothing to save)."""
        if self.cage is None:
            return False
        return self._forced_dirty or not same_saved(self._saved_key(), self._saved)

    @dirty.setter
    def dirty(self, value: bool) -> None:
        if value:
            self._forced_dirty = True
        else:
            self.mark_saved()

    def _saved_key(self) -> tuple[Any, ...]:
        return saved_key(cage=self.cage, moved_vertices=self.moved_vertices, mesh=self.mesh,
                         mesh_path=self.mesh_path, level=self._level, family=self._family,
                         view=self.view, poses=self.poses)

    def to_scene_file(self) -> "SceneFile":
        """A :class:`hcvis.io.SceneFile` of the current state (for ``write_scene``)."""
        return scene_file_of(cage=self._require_cage(), moved_vertices=self.moved_vertices,
                             mesh=self.mesh, mesh_path=self.mesh_path, level=self.level,
                             family=self.family, view=self.view, poses=self.poses)

    @classmethod
    def from_scene_file(cls, scene: "SceneFile") -> "Model":
        """A model holding what ``scene`` (from ``hcvis.io.read_scene``) describes.

        The field is not computed: call :meth:`compute` (or set a field).
        """
        model = cls()
        model.load_scene_file(scene)
        return model

    def load_scene_file(self, scene: "SceneFile") -> None:
        """Make this model hold what ``scene`` describes: cage, moved cage, mesh, level,
        family, the kept poses and every view setting (``extra["view"]`` included); no
        field yet.

        The one path from a scene file to a model (``hcvis gui scene.json``, File > Open
        and dropped files alike). The view settings are checked first, so a scene file
        with a bad setting changes nothing. Opening is not an undoable step, and the
        model is not dirty afterwards.

        Raises
        ------
        hcvis.HcvisInputError
            If a view setting of the file is invalid.
        """
        view = view_of_scene(scene)
        for name, value in view.items():
            if name != "selected_vertex":
                self._check_view(name, value)
        _check_fits(scene.cage.dim, scene.mesh)
        if not _fits(scene.cage.dim, self.mesh):
            self.set_mesh(None)  # the old mesh does not fit the new cage
        self.set_cage(scene.cage)
        self.level = scene.level
        self.family = scene.family
        self.set_mesh(scene.mesh, path=scene.mesh_path)
        if scene.moved_vertices is not None:
            self.set_moved(scene.moved_vertices)
        kept: tuple[Pose, ...] = ()
        for entry in getattr(scene, "poses", ()):
            kept, _ = poses_edit.added(kept, self._require_cage().moved(entry["vertices"]),
                                       name=entry["name"], time=entry["time"])
        self._set_poses(kept)
        self.set_view(**view)
        self.clear_history()
        self.mark_saved()

    def __repr__(self) -> str:
        parts = [repr(self.cage)]
        if self.mesh is not None:
            parts.append(f"mesh of {self.mesh.n_points} points")
        if self.field is not None:
            parts.append(f"{self.field.family} field level {self.field.level}"
                         + (" (stale)" if self.field_stale else ""))
        if self.moved_vertices is not None:
            parts.append("moved")
        return f"Model({', '.join(parts)})"


# -- helpers ----------------------------------------------------------------------------
#: The share of a compute's progress bar that the field takes (binding the mesh the rest).
FIELD_SHARE = 0.9


def compute_and_bind(
    cage: Cage,
    *,
    family: str,
    level: int,
    mesh: "pv.DataSet | None" = None,
    progress: ProgressCallback | None = None,
) -> "tuple[CoordinateField, Deformer | None]":
    """Compute ``cage``'s field and bind ``mesh`` to it, reporting one progress bar.

    What the window's compute worker and ``hcvis serve`` run off the interface thread;
    hand the result to :meth:`Model.set_field` (``deformer=``) on the interface thread.
    The field takes the first :data:`FIELD_SHARE` of the bar, the binding the rest; the
    outside-points warning is left to the caller (``deformer.outside``).

    Parameters
    ----------
    cage : hcvis.Cage
    family : str, keyword-only
    level : int, keyword-only
    mesh : pyvista.DataSet, keyword-only, optional
    progress : callable, keyword-only, optional
        ``progress(fraction, stage)``; may raise :class:`hcvis.Cancelled`.

    Returns
    -------
    (field, deformer) : (hcvis.CoordinateField, hcvis.Deformer or None)
    """
    from .field import coordinate_field

    report = progress or (lambda fraction, stage: None)
    share = FIELD_SHARE if mesh is not None else 1.0
    field = coordinate_field(
        cage, family=family, level=level,
        progress=lambda fraction, stage: report(share * fraction, stage),
    )
    deformer = None
    if mesh is not None:
        report(share, "binding the mesh")
        # no warning: the caller says how many points are outside (and no change of the
        # warning filters, which are not thread-safe: this runs in the window's worker)
        deformer = Deformer(
            field, mesh, warn=False,
            progress=lambda fraction, stage: report(share + (1 - share) * fraction, stage),
        )
    report(1.0, "done")
    return field, deformer


def _check_fits(dim: int, mesh: Any) -> None:
    """Raise HcvisInputError when ``mesh`` cannot be deformed by a ``dim``-D cage."""
    if dim != 2 or mesh is None or not getattr(mesh, "n_points", 0):
        return
    z = np.asarray(mesh.points, dtype=np.float64)[:, 2]
    if np.abs(z).max() > 0:
        raise HcvisInputError(
            "the cage is 2D but the mesh is not flat (its z runs from "
            f"{z.min():.4g} to {z.max():.4g}): use a 2D mesh, or a 3D cage for this mesh"
        )


def _fits(dim: int, mesh: Any) -> bool:
    try:
        _check_fits(dim, mesh)
    except HcvisInputError:
        return False
    return True


def _same_positions(a: NDArray[np.float64] | None, b: NDArray[np.float64] | None) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return np.array_equal(a, b)


def _check_level_any(level: int, dim: int | None) -> int:
    return check_level(level, dim if dim is not None else 2)
