"""The window's actions as data: one table makes the menus, the toolbar, the keys and F1.

As napari's ``_app_model/actions``: every command of the window is one :class:`Action`
(id, title, the part of the window it acts on and the method it calls there, its key,
where it sits in the menus and the toolbar, the view setting it toggles, and when it is
enabled). :class:`hcvis.window.menus.Menus` builds the ``QAction`` objects, menus,
toolbar and check marks, and :func:`key_help` the Help > Keys list, from :data:`ACTIONS`
alone; adding a command is adding a row. An action's enablement and check mark are read
off a :class:`WindowState` (what the model, the tools and the computation are doing),
made by :func:`window_state`. Nothing here imports Qt.

The keys keep the seed's meaning: 1, 2, 3 the modes (mesh, cage, handles), 4 edges,
5 compute, 6 the grid nodes by label.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..field import FAMILIES
from ..view import UP_AXES

if TYPE_CHECKING:  # pragma: no cover
    from ..model import Model
    from ..view import ViewSettings

__all__ = [
    "Action",
    "MenuPlace",
    "WindowState",
    "ACTIONS",
    "GROUPS",
    "TARGETS",
    "MENUS",
    "CMAPS",
    "VIEW_MODES",
    "MESH_COLOURING_CHOICES",
    "VIEWPOINT_CHOICES",
    "MOUSE_HELP",
    "key_help",
    "window_state",
]

#: Colour maps offered in View > Colour map (any matplotlib name works in a scene file).
CMAPS = ("viridis", "plasma", "magma", "cividis", "coolwarm", "turbo", "gray")
#: View > Colour by: (view mode, title).
VIEW_MODES = (
    ("coordinate", "Selected vertex's coordinate"),
    ("dominant", "Dominant vertex"),
    ("pou-error", "Partition-of-unity error"),
)
#: View > Colour mesh by: (ViewSettings.mesh_colouring, title).
MESH_COLOURING_CHOICES = (
    ("none", "Its own colour"),
    ("displacement", "Displacement"),
    ("area_ratio", "Face area ratio"),
    ("angle_distortion", "Angle change"),
)
#: View > Viewpoint (3D): (ViewSettings.viewpoint, title, key). The keys are Blender's
#: numpad: 1 front, 3 right, 7 top, with Ctrl the opposite side; 9 the three-quarter view.
VIEWPOINT_CHOICES = (
    ("front", "&Front", "Num+1"),
    ("back", "&Back", "Ctrl+Num+1"),
    ("right", "&Right", "Num+3"),
    ("left", "&Left", "Ctrl+Num+3"),
    ("top", "&Top", "Num+7"),
    ("bottom", "B&ottom", "Ctrl+Num+7"),
    ("three-quarter", "Three-&quarter", "Num+9"),
)
#: The last row of Help > Keys: what the mouse does.
MOUSE_HELP = ("Mouse", "left: draw, drag a handle or pan; middle: pan; wheel or right: zoom")


@dataclass(frozen=True)
class MenuPlace:
    """Where an action sits in a menu: the menu's path (see :data:`MENUS`) and its
    section there (sections are separated by a line, in increasing order)."""

    menu: str
    section: int = 0


#: The parts of the window an action can act on (:attr:`Action.target`): the main
#: window (modes, view, edit commands, dialogs), its file commands
#: (:class:`hcvis.window.files.FileCommands`), its computation
#: (:class:`hcvis.window.compute.Computation`) and its pose list
#: (:class:`hcvis.window.poses.PosePanel`).
TARGETS = ("window", "files", "compute", "poses")

#: What each exclusive group's check mark shows: the :class:`WindowState` value that
#: equals the checked action's last argument (``"view.cmap"`` is ``state.view.cmap``).
GROUPS = {
    "mode": "mode",
    "view_mode": "view.mode",
    "cmap": "view.cmap",
    "mesh_colouring": "view.mesh_colouring",
    "up": "view.up",
    "family": "family",
}


@dataclass(frozen=True)
class WindowState:
    """What the actions' enablement and check marks depend on, at one moment.

    Made by :func:`window_state`; :meth:`hcvis.window.menus.Menus.sync` reads it. The
    boolean attributes and properties are what :attr:`Action.enabled` may name.

    Attributes
    ----------
    dim : int or None
        The cage's dimension (2 or 3), ``None`` without a cage.
    has_mesh, can_undo, can_redo, moved, computing, field_current, has_poses : bool
        A mesh is open; there is a step to undo, to redo; the cage is moved; a field
        is being computed; the field is the current cage's; a pose is kept.
    mode : str
        The interaction mode (one of :data:`hcvis.widgets.MODES`).
    family : str
        The coordinate family the next computation uses.
    view : hcvis.view.ViewSettings
    """

    dim: int | None
    has_mesh: bool
    can_undo: bool
    can_redo: bool
    moved: bool
    computing: bool
    field_current: bool
    mode: str
    family: str
    view: "ViewSettings"
    has_poses: bool = False

    @property
    def has_cage(self) -> bool:
        return self.dim is not None

    @property
    def is_2d(self) -> bool:
        """A 2D cage is open."""
        return self.dim == 2

    @property
    def is_3d(self) -> bool:
        """A 3D cage is open."""
        return self.dim == 3

    def value(self, path: str) -> Any:
        """The value at a dotted ``path`` (``"family"``, ``"view.up"``)."""
        value: Any = self
        for name in path.split("."):
            value = getattr(value, name)
        return value


def window_state(model: "Model", *, mode: str, computing: bool) -> WindowState:
    """The :class:`WindowState` of ``model`` with the tools in ``mode``."""
    return WindowState(
        dim=model.dim,
        has_mesh=model.mesh is not None,
        can_undo=model.can_undo,
        can_redo=model.can_redo,
        moved=model.moved_vertices is not None,
        computing=computing,
        field_current=model.field is not None and not model.field_stale,
        mode=mode,
        family=model.family,
        view=model.view,
        has_poses=bool(getattr(model, "poses", ())),
    )


@dataclass(frozen=True)
class Action:
    """One command of the window.

    Attributes
    ----------
    id : str
        Its name (``MainWindow.actions_by_name[id]``).
    title : str
        Menu text (``&`` marks the mnemonic).
    callback : str or None
        The method of the ``target`` it calls, with ``args``. A ``toggles`` action
        without a callback calls ``set_view_choice(toggles, checked)`` of its target;
        one with a callback calls it with ``checked``. An action of a ``group`` calls
        it when it becomes checked.
    target : str
        The part of the window the callback belongs to: one of :data:`TARGETS`.
    args : tuple
        Positional arguments of the callback.
    shortcut : str or None
        Its key (a ``QKeySequence`` string); window-wide.
    tip : str or None
        Status and tool tip.
    help : str or None
        Its line in Help > Keys (the tip, or the title, when not given). Listed only
        when the action has a key.
    menus : tuple of MenuPlace
        The menus it appears in (none: a key only).
    toolbar : (int, str) or None
        (section, text) in the toolbar.
    toggles : str or None
        The :class:`hcvis.model.ViewSettings` field whose value the check mark shows.
    group : str or None
        An exclusive group (one checked at a time), a key of :data:`GROUPS`.
    enabled : str or None
        The boolean of :class:`WindowState` that enables it (``"can_undo"``);
        ``None``: always enabled.
    """

    id: str
    title: str
    callback: str | None = None
    args: tuple = ()
    target: str = "window"
    shortcut: str | None = None
    tip: str | None = None
    help: str | None = None
    menus: tuple[MenuPlace, ...] = ()
    toolbar: tuple[int, str] | None = None
    toggles: str | None = None
    group: str | None = None
    enabled: str | None = None

    @property
    def checkable(self) -> bool:
        return self.toggles is not None or self.group is not None


def _in(menu: str, section: int = 0) -> tuple[MenuPlace, ...]:
    return (MenuPlace(menu, section),)


#: The menu bar: (path, title, section in the parent menu), parents before children.
#: A submenu sits in its parent's section at the place of its first action.
MENUS: tuple[tuple[str, str, int], ...] = (
    ("File", "&File", 0),
    ("Edit", "&Edit", 0),
    ("Cage", "C&age", 0),
    ("View", "&View", 0),
    ("View/Layers", "&Layers", 0),
    ("View/Colour by", "Colour &by", 0),
    ("View/Colour map", "Colour &map", 0),
    ("View/Colour mesh by", "Colour mes&h by", 0),
    ("View/Up axis", "&Up axis (3D)", 0),
    ("View/Viewpoint", "View&point (3D)", 0),
    ("Compute", "&Compute", 0),
    ("Compute/Family", "Coordinate &family", 1),
    ("Help", "&Help", 0),
)

#: Every command of the window, in menu order.
ACTIONS: tuple[Action, ...] = (
    # -- File
    Action("new_scene", "&New", "new_scene", target="files", shortcut="Ctrl+N",
           tip="An empty scene (Ctrl+Z brings the old one back)", help="a new, empty scene",
           menus=_in("File")),
    Action("open_cage", "Open &cage...", "ask_open_cage", target="files", tip="Open a cage file",
           menus=_in("File")),
    Action("open_mesh", "Open &mesh...", "ask_open_mesh", target="files", tip="Open a mesh file",
           menus=_in("File")),
    Action("open_posed", "Open &posed cage...", "ask_open_posed", target="files",
           tip="Pose the cage as a file's vertices (the same vertices, in the same order)",
           menus=_in("File"), enabled="has_cage"),
    Action("open_scene", "&Open scene...", "ask_open_scene", target="files", shortcut="Ctrl+O",
           tip="Open a scene", help="open a scene", menus=_in("File"), toolbar=(0, "Open")),
    Action("save_scene", "&Save scene", "save_scene", target="files", shortcut="Ctrl+S",
           tip="Save the scene", help="save the scene", menus=_in("File", 1),
           toolbar=(0, "Save"), enabled="has_cage"),
    Action("save_scene_as", "Save scene &as...", "ask_save_scene_as", target="files",
           shortcut="Ctrl+Shift+S", help="save the scene in a new file", menus=_in("File", 1),
           enabled="has_cage"),
    Action("export_field", "Export &field (.vti)...", "ask_export_field", target="files",
           menus=_in("File", 2), enabled="field_current"),
    Action("export_mesh", "Export &deformed mesh...", "ask_export_mesh", target="files",
           menus=_in("File", 2), enabled="has_mesh"),
    Action("export_animation", "Export &animation...", "ask_export_animation", target="poses",
           help="the kept poses as a .glb, movie, .pvd or frames (as hcvis animate)",
           menus=_in("File", 2), enabled="has_poses"),
    Action("screenshot", "Save scree&nshot...", "ask_screenshot", target="files",
           menus=_in("File", 2)),
    Action("quit", "&Quit", "close", shortcut="Ctrl+Q", help="quit", menus=_in("File", 3)),
    # -- Edit
    Action("undo", "&Undo", "model_undo", shortcut="Ctrl+Z", tip="Undo",
           help="undo (a whole drag is one step)", menus=_in("Edit"), toolbar=(3, "Undo"),
           enabled="can_undo"),
    Action("redo", "&Redo", "model_redo", shortcut="Ctrl+Shift+Z", tip="Redo", help="redo",
           menus=_in("Edit"), toolbar=(3, "Redo"), enabled="can_redo"),
    Action("reset_cage", "Reset &cage", "reset_cage", tip="Put every handle back",
           menus=_in("Edit"), toolbar=(3, "Reset cage"), enabled="moved"),
    Action("keep_pose", "&Keep pose", "keep_pose", target="poses", shortcut="Ctrl+K",
           tip="Keep the cage as a named pose (the Poses panel)",
           help="keep the cage as a pose (Poses panel: go back, rename, timeline, play)",
           menus=_in("Edit"), enabled="has_cage"),
    Action("remove_last", "Remove last drawn &vertex", "tools_remove_last",
           shortcut="Backspace", help="remove the last vertex drawn", menus=_in("Edit", 1)),
    Action("discard_drawing", "&Discard drawing", "discard_drawing", menus=_in("Edit", 1)),
    Action("mode_mesh", "Place &mesh vertices", "set_mode", ("mesh",), shortcut="1",
           tip="Place mesh vertices",
           help="place mesh vertices: left clicks, the polygon closes itself",
           menus=_in("Edit", 2), toolbar=(1, "1 Mesh"), group="mode"),
    Action("mode_cage", "Place &cage vertices", "set_mode", ("cage",), shortcut="2",
           tip="Place cage vertices",
           help="place cage vertices: a new cage; crossing edges turn red",
           menus=_in("Edit", 2), toolbar=(1, "2 Cage"), group="mode"),
    Action("mode_handles", "&Drag handles", "set_mode", ("handles",), shortcut="3",
           tip="Drag handles",
           help="drag cage handles: pressing one shows its vertex's coordinate",
           menus=_in("Edit", 2), toolbar=(1, "3 Handles"), group="mode"),
    # -- Cage
    Action("make_cage", "&Make cage around mesh...", "ask_make_cage",
           tip="Make a cage around the mesh: choose its vertex count and see it first",
           menus=_in("Cage")),
    # -- View
    Action("show_field", "&Field", menus=_in("View/Layers"), toggles="show_field"),
    Action("show_mesh", "&Mesh", menus=_in("View/Layers"), toggles="show_mesh"),
    Action("show_cage", "&Cage", menus=_in("View/Layers"), toggles="show_cage"),
    Action("edges", "Mesh and cage &edges", "toggle_edges", shortcut="4", tip="Show edges",
           help="show or hide mesh and cage edges", menus=_in("View/Layers"),
           toolbar=(4, "4 Edges"), toggles="show_edges"),
    Action("labels", "&Grid nodes by label", "toggle_labels", shortcut="6",
           tip="Show the grid nodes by label",
           help="show or hide the grid nodes, coloured by label", menus=_in("View/Layers"),
           toolbar=(4, "6 Grid"), toggles="show_labels"),
    *(
        Action(f"view_{mode}", title, "set_view_choice", ("mode", mode),
               menus=_in("View/Colour by"), group="view_mode")
        for mode, title in VIEW_MODES
    ),
    *(
        Action(f"cmap_{cmap}", cmap, "set_view_choice", ("cmap", cmap),
               menus=_in("View/Colour map"), group="cmap")
        for cmap in CMAPS
    ),
    *(
        Action(f"mesh_colouring_{kind}", title, "set_view_choice", ("mesh_colouring", kind),
               tip="Colour the mesh by what the moved cage did to it",
               menus=_in("View/Colour mesh by"), group="mesh_colouring")
        for kind, title in MESH_COLOURING_CHOICES
    ),
    Action("isolines", "&Isolines...", "ask_isolines", menus=_in("View")),
    Action("isosurfaces", "Iso&surfaces (3D)...", "ask_isosurfaces",
           tip="Isosurfaces of the selected coordinate instead of the slices",
           menus=_in("View"), enabled="is_3d"),
    *(
        Action(f"up_{axis}", f"+{axis.upper()} up", "set_view_choice", ("up", axis),
               tip=f"The model's up axis is +{axis.upper()}: look from the front with it up",
               menus=_in("View/Up axis"), group="up", enabled="is_3d")
        for axis in UP_AXES
    ),
    *(
        Action(f"viewpoint_{name}", title, "set_viewpoint", (name,), shortcut=key,
               help=f"look from the {name} (3D; the keypad, as Blender's)",
               menus=_in("View/Viewpoint"), enabled="is_3d")  # no group: again re-frames
        for name, title, key in VIEWPOINT_CHOICES
    ),
    Action("turn_to_selected", "&Turn to the selected vertex", menus=_in("View/Viewpoint", 1),
           tip="Selecting a vertex turns the camera to its side (3D)",
           toggles="turn_to_selected", enabled="is_3d"),
    Action("vertex_numbers", "Vertex &numbers", shortcut="N",
           help="show or hide the cage vertices' numbers", menus=_in("View/Layers"),
           toggles="show_vertex_numbers"),
    Action("select_vertex", "&Select vertex by number...", "ask_vertex_number", shortcut="G",
           help="select a cage vertex by its number", menus=_in("View", 1)),
    Action("previous_vertex", "&Previous vertex", "step_vertex", (-1,), shortcut="[",
           help="previous cage vertex", menus=_in("View", 1)),
    Action("next_vertex", "&Next vertex", "step_vertex", (1,), shortcut="]",
           help="next cage vertex", menus=_in("View", 1)),
    Action("reset_view", "&Reset view", "frame_view", shortcut="R", help="reset the view",
           menus=_in("View", 2)),
    # -- Compute
    Action("compute", "&Compute", "start", target="compute", shortcut="5", tip="Compute the field",
           help="compute the coordinates of the current cage", menus=_in("Compute"),
           toolbar=(2, "5 Compute")),
    Action("cancel", "C&ancel", "escape", shortcut="Esc",
           tip="Cancel the computation, or the drawing",
           help="cancel the computation, or the drawing (back to before it)",
           menus=_in("Compute")),
    Action("level", "Grid &level...", "ask_level", target="compute", menus=_in("Compute", 1)),
    *(
        Action(f"family_{family}", family, "set_family", (family,), target="compute",
               menus=_in("Compute/Family"), group="family")
        for family in FAMILIES
    ),
    Action("compare", "Compare &families side by side", "open_comparison",
           tip="Harmonic beside mean value coordinates",
           menus=(MenuPlace("View", 3), MenuPlace("Compute/Family", 1)),
           enabled="has_cage"),
    Action("compare_green", "Compare harmonic and &Green", "open_comparison",
           (("harmonic", "green"),), tip="Harmonic beside Green coordinates",
           menus=(MenuPlace("View", 3), MenuPlace("Compute/Family", 1)),
           enabled="has_cage"),
    Action("compare_three", "Compare all &three families", "open_comparison",
           (("harmonic", "mean-value", "green"),),
           tip="Harmonic, mean value and Green coordinates side by side",
           menus=(MenuPlace("View", 3), MenuPlace("Compute/Family", 1)),
           enabled="has_cage"),
    # -- Help
    Action("keys", "&Keys", "show_keys", shortcut="F1", help="this list", menus=_in("Help")),
    Action("about", "&About hcvis", "show_about", menus=_in("Help")),
)


def key_help(actions: tuple[Action, ...] = ACTIONS) -> tuple[tuple[str, str], ...]:
    """Help > Keys: (key, what it does) for every action with a key: the seed's number
    keys first, then the others in menu order, then the mouse."""
    keyed = [a for a in actions if a.shortcut]
    keyed.sort(key=lambda a: (0, a.shortcut) if a.shortcut.isdigit() else (1, ""))
    return (*((a.shortcut or "", a.help or a.tip or a.title.replace("&", "")) for a in keyed),
            MOUSE_HELP)
