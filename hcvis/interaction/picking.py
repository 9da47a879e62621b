"""Screen to world and back, exact at any zoom, pan and projection (no Qt).

:func:`display_to_world` turns a display position (VTK pixels, y up) into a world
point on the plane ``z = plane_z`` by casting the ray through that pixel (near and far
clipping planes, through the renderer's current camera) and intersecting it with the
plane, which the seed's picking (broken when zoomed) did not; :func:`ray_plane` does the
same for any plane (a dragged handle's), :func:`world_to_display` the way back.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "display_to_world",
    "display_to_world_point",
    "interactor_of",
    "ray_plane",
    "viewport_height",
    "world_to_display",
]


def interactor_of(plotter: Any) -> Any:
    """The VTK interactor of ``plotter`` (what takes the clicks and drags).

    Raises ``RuntimeError`` for a plotter without one (``pyvista.Plotter(off_screen=True)``
    made with no interactor): handles and drawing need a plotter that takes events.
    """
    iren = getattr(plotter, "iren", None)
    if iren is None:
        raise RuntimeError("this plotter takes no mouse events (it has no interactor): "
                           "handles and drawing need an interactive plotter")
    return iren.interactor


def display_to_world(
    renderer: Any, x: float, y: float, *, plane_z: float = 0.0
) -> NDArray[np.float64] | None:
    """The world point on the plane ``z = plane_z`` seen at display position (x, y).

    Parameters
    ----------
    renderer : vtkRenderer (a ``pyvista.Renderer``)
    x, y : float
        Display coordinates in VTK pixels (origin at the bottom left, y up), as given
        by ``interactor.GetEventPosition()``.
    plane_z : float, keyword-only

    Returns
    -------
    (3,) float, or ``None`` when the view ray is parallel to the plane.
    """
    near = display_to_world_point(renderer, x, y, 0.0)
    far = display_to_world_point(renderer, x, y, 1.0)
    direction = far - near
    if abs(direction[2]) <= 1e-12 * max(1.0, float(np.abs(direction).max())):
        return None
    t = (plane_z - near[2]) / direction[2]
    point = near + t * direction
    point[2] = plane_z
    return point


def display_to_world_point(renderer: Any, x: float, y: float, depth: float) -> NDArray[np.float64]:
    renderer.SetDisplayPoint(float(x), float(y), float(depth))
    renderer.DisplayToWorld()
    hx, hy, hz, hw = renderer.GetWorldPoint()
    return np.array([hx, hy, hz], dtype=np.float64) / hw


def world_to_display(renderer: Any, point: ArrayLike) -> NDArray[np.float64]:
    """(2,) float: display position (VTK pixels, y up) of a world point.

    Parameters
    ----------
    renderer : vtkRenderer
    point : (2,) or (3,) float
        A 2D point is taken at z = 0.
    """
    p = np.zeros(3)
    q = np.asarray(point, dtype=np.float64).reshape(-1)
    p[: q.size] = q
    renderer.SetWorldPoint(p[0], p[1], p[2], 1.0)
    renderer.WorldToDisplay()
    dx, dy, _ = renderer.GetDisplayPoint()
    return np.array([dx, dy], dtype=np.float64)


def viewport_height(renderer: Any) -> float:
    height = renderer.GetSize()[1]
    if height <= 0:
        window = renderer.GetRenderWindow()
        size = window.GetSize() if window is not None else (0, 0)
        viewport = renderer.GetViewport()
        height = size[1] * (viewport[3] - viewport[1])
    return float(max(height, 1))


def ray_plane(
    renderer: Any, x: float, y: float, point: NDArray[np.float64], normal: NDArray[np.float64]
) -> NDArray[np.float64] | None:
    """(3,) float: where the view ray through display (x, y) meets a plane, or None."""
    near = display_to_world_point(renderer, x, y, 0.0)
    far = display_to_world_point(renderer, x, y, 1.0)
    direction = far - near
    denom = float(np.dot(direction, normal))
    if abs(denom) <= 1e-12 * max(1.0, float(np.linalg.norm(direction))):
        return None
    t = float(np.dot(point - near, normal)) / denom
    return near + t * direction
