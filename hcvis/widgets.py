"""Interaction on a plotter: the window's three modes, and the tools they switch.

Everything here works on any :class:`pyvista.BasePlotter` that has an interactor
(the window's ``QtInteractor`` or an off-screen ``pv.Plotter``), so the window and the
tests drive the same code. Nothing here imports Qt. The tools change the
:class:`hcvis.model.Model` through its methods; the scene follows the model's events.

This module is the facade of the interaction tools, each in its own file:

* :mod:`hcvis.interaction.picking` -- :func:`display_to_world` turns a display position into the
  world point on a plane by casting the ray through that pixel: exact at any zoom, pan
  and projection, which the seed's picking was not; :func:`world_to_display` back.
* :mod:`hcvis.interaction.drawing` -- :class:`DrawingTool`: left clicks add vertices to a polygon
  being drawn (a cage or a mesh). The polygon closes between its last and first vertex;
  edges that cross another edge are drawn red and the reason is kept in
  :attr:`DrawingTool.problem`.
* :mod:`hcvis.interaction.handles` -- :class:`HandleSet`: one sphere widget per cage vertex;
  dragging one moves the model's vertex on every mouse move (one undo step per drag)
  and selects it.
* :mod:`hcvis.interaction.messages` -- warnings shown as one-line status messages.

Here: :class:`Tools` switches between the three modes of the window (keys 1, 2, 3),
and :func:`block_vtk_keys` keeps VTK's own key bindings away from the view.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ._checks.polygon import crossing_edges
from .interaction.drawing import CROSSING_COLOR, DRAFT_COLOR, DrawingTool, polygon_problem, subdivided_polygon
from .interaction.handles import DRAGGED_HANDLE_COLOR, HANDLE_COLOR, SELECTED_HANDLE_COLOR, HandleSet
from .interaction.messages import MessageCallback, plain_message, warnings_to_messages
from .interaction.picking import display_to_world, world_to_display

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from .model import Model, ModelEvent

__all__ = [
    "CROSSING_COLOR",
    "DRAFT_COLOR",
    "DRAGGED_HANDLE_COLOR",
    "HANDLE_COLOR",
    "MODES",
    "SELECTED_HANDLE_COLOR",
    "DrawingTool",
    "HandleSet",
    "MessageCallback",
    "Tools",
    "block_vtk_keys",
    "crossing_edges",
    "display_to_world",
    "plain_message",
    "polygon_problem",
    "subdivided_polygon",
    "warnings_to_messages",
    "world_to_display",
]

#: The window's interaction modes, in the order of keys 1, 2, 3.
MODES = ("mesh", "cage", "handles")


class Tools:
    """The window's three interaction modes on one plotter.

    * ``"mesh"`` (key 1): left clicks place mesh vertices;
    * ``"cage"`` (key 2): left clicks place cage vertices;
    * ``"handles"`` (key 3): drag the cage's sphere handles.

    In 2D the camera looks down the z axis with a parallel projection; the left
    button pans (when it does not draw or grab a handle), the middle button pans and
    the wheel or right button zooms. In 3D the left button rotates.

    Parameters
    ----------
    plotter : pyvista.BasePlotter
    model : hcvis.model.Model
    on_message : callable, keyword-only, optional
        ``on_message(text)`` receives one-line status messages.
    """

    def __init__(
        self,
        plotter: "pv.BasePlotter",
        model: "Model",
        *,
        on_message: MessageCallback | None = None,
        mesh_subdivisions: int = 8,
    ) -> None:
        self.plotter = plotter
        self.model = model
        self.on_message = on_message or (lambda text: None)
        self.drawing = DrawingTool(
            plotter, model, on_message=self.on_message, mesh_subdivisions=mesh_subdivisions
        )
        self.handles = HandleSet(plotter, model)
        self.mode = "handles"
        self._style_dim: int | None = None
        model.on("cage", self._on_cage)
        model.on("mesh", self._on_cage)
        self.apply_style()
        self.set_mode("handles")

    def close(self) -> None:
        self.model.disconnect(self)
        self.drawing.close()
        self.handles.close()

    @property
    def errors(self) -> list[BaseException]:
        """Exceptions raised inside mouse callbacks (logged, kept for tests)."""
        return [*self.drawing.errors, *self.handles.errors]

    def set_mode(self, mode: str) -> None:
        """Switch to ``mode`` (one of :data:`MODES`)."""
        if mode not in MODES:
            raise ValueError(f"unknown mode {mode!r}: choose one of {', '.join(MODES)}")
        if mode in ("mesh", "cage") and self.model.dim == 3:
            what = "a mesh" if mode == "mesh" else "a cage"
            self.mode = "handles"
            self.drawing.stop()
            self.handles.set_enabled(True)
            self.on_message(
                f"cannot draw {what} on a 3D cage (drawing is 2D only): open a file "
                "with File > Open; still dragging handles"
            )
            self.plotter.render()
            return
        self.mode = mode
        if mode == "handles":
            dropped = self.drawing.stop()  # its message says why: keep it
            self.handles.set_enabled(True)
            if not dropped and self.model.cage is None:  # no handles to drag yet
                if self.model.mesh is None:
                    self.on_message("no cage yet: press 2 and click to draw one, or File > Open")
                elif self.model.mesh_dim == 3:
                    self.on_message("no cage yet: Cage > Make cage around mesh... makes one")
                else:
                    self.on_message("no cage yet: press 2 and click to draw one around the "
                                    "mesh, or Cage > Make cage around mesh...")
            elif not dropped:
                self.on_message("drag a handle to deform; a handle's press shows its coordinate")
        else:
            self.handles.set_enabled(False)
            self.drawing.start(mode)
            what = "cage" if mode == "cage" else "mesh"
            self.on_message(
                f"click to place {what} vertices (the polygon closes itself); "
                "Backspace removes the last one, 3 ends drawing"
            )
        self.plotter.render()

    def apply_style(self) -> None:
        """Pick the camera style for the model's dimension (2D: pan/zoom only); without a
        cage, for the mesh's (a 3D mesh alone rotates)."""
        dim = self.model.dim or self.model.mesh_dim or 2
        if dim == self._style_dim:
            return
        self._style_dim = dim
        if dim == 2:
            self.plotter.enable_custom_trackball_style(  # type: ignore[call-arg]  # (pyvista's decorator)
                left="pan", shift_left="pan", control_left="pan",
                middle="pan", shift_middle="pan", control_middle="pan",
                right="dolly", shift_right="dolly", control_right="dolly",
            )
        else:
            self.plotter.enable_trackball_style()  # type: ignore[call-arg]  # (pyvista's decorator)

    def _on_cage(self, event: "ModelEvent") -> None:
        self.apply_style()


def block_vtk_keys(interactor: Any) -> list[int]:
    """Keep key presses on ``interactor`` from VTK's and pyvista's own key bindings.

    VTK's default keys act on the view behind the model's back ("3" stereo, "w"
    wireframe, "s" surface, "e" and "q" quit, "i" switches a widget off, pyvista's "v"
    tilts a 2D view): an observer of the highest priority aborts every key event before
    them. The window's keys are Qt actions, which never go through VTK.

    Returns
    -------
    list of int: the observer tags.
    """
    tags: list[int] = []

    def swallow(obj: Any, _event: str) -> None:
        for tag in tags:
            command = obj.GetCommand(tag)
            if command is not None:
                command.SetAbortFlag(1)

    for event in ("KeyPressEvent", "KeyReleaseEvent", "CharEvent"):
        tags.append(interactor.AddObserver(event, swallow, 100.0))
    return tags
