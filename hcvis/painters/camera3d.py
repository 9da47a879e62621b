"""The 3D camera: a viewpoint by the model's up axis, placed so the model fills the frame.

:func:`view_direction` turns a viewpoint of :data:`hcvis.view.VIEWPOINTS` (front, back,
left, right, top, bottom, three-quarter; the front from :data:`FRONT_VIEWS`) and an
azimuth and elevation into the camera's direction and view-up; :func:`frame_view` points
a renderer's camera at points from that direction, perspective, at the distance where
every point projects inside :data:`FRAME_FILL` of the part of the frame left free by the
colour bars (a share of its width on the right, :data:`COLOUR_BAR_SHARE`, and on the
left). :func:`front_view` is the front. The 3D painter's ``reset_camera`` (key R, and
every off-screen picture) uses them.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import HcvisInputError
from ..view import DEFAULT_UP, UP_AXES, VIEWPOINTS

__all__ = [
    "COLOUR_BAR_SHARE", "FRAME_FILL", "FRONT_VIEWS", "THREE_QUARTER", "frame_view",
    "front_view", "turned_towards", "view_direction",
]

#: The camera's view-up vector and the direction from the model towards the camera, by
#: the model's up axis (one entry for each of :data:`hcvis.view.UP_AXES`). "y" is the OBJ/glTF convention (the viewer on +Z, +X to the
#: right); "z" is the Z-up convention (Blender's front view: the viewer on -Y, +X to the
#: right); "x" puts the viewer on +Z with +X up.
FRONT_VIEWS = {
    "x": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "y": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    "z": ((0.0, 0.0, 1.0), (0.0, -1.0, 0.0)),
}
#: The share of the frame (its height, or its width beside the colour bar) the model's
#: picture spans after ``Scene3D.reset_camera``.
FRAME_FILL = 0.92
#: The share of the frame's width, on the right, kept for the colour bar.
COLOUR_BAR_SHARE = 0.14
#: (azimuth, elevation) in degrees of the "three-quarter" viewpoint from the front.
THREE_QUARTER = (45.0, 30.0)


def view_direction(
    up: str = DEFAULT_UP, viewpoint: str = "front", *, azimuth: float = 0.0,
    elevation: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """(towards, view_up), (3,) float unit vectors each: the direction from the model to
    the camera and the camera's up, for ``viewpoint`` (one of
    :data:`hcvis.view.VIEWPOINTS`) with the model's ``up`` axis, then turned by
    ``azimuth`` degrees about the view-up (positive: the camera goes right) and raised
    by ``elevation`` degrees (positive: from above), as ParaView's camera Azimuth and
    Elevation.

    From the front (:data:`FRONT_VIEWS`; "right" = the front's right, r = up x towards):
    back -towards; right r, left -r (view-up: up); top: up, with the front at the
    bottom of the picture (view-up -towards); bottom: -up (view-up towards);
    three-quarter: the front turned and raised by :data:`THREE_QUARTER`.
    """
    if up not in UP_AXES:
        raise HcvisInputError(f"the up axis is one of {', '.join(UP_AXES)}, got {up!r}")
    if viewpoint not in VIEWPOINTS:
        raise HcvisInputError(f"the viewpoint is one of {', '.join(VIEWPOINTS)}, got {viewpoint!r}")
    view_up, towards = (np.array(v, dtype=np.float64) for v in FRONT_VIEWS[up])
    right = np.cross(view_up, towards)
    towards, view_up = {
        "front": (towards, view_up),
        "back": (-towards, view_up),
        "right": (right, view_up),
        "left": (-right, view_up),
        "top": (view_up, -towards),
        "bottom": (-view_up, towards),
        "three-quarter": (towards, view_up),
    }[viewpoint]
    turns = [(azimuth, elevation)]
    if viewpoint == "three-quarter":
        turns.insert(0, THREE_QUARTER)
    for turn, rise in turns:
        a, e = np.radians(turn), np.radians(rise)
        side = np.cross(view_up, towards)
        towards = np.cos(a) * towards + np.sin(a) * side
        towards, view_up = (np.cos(e) * towards + np.sin(e) * view_up,
                            np.cos(e) * view_up - np.sin(e) * towards)
    return towards / np.linalg.norm(towards), view_up / np.linalg.norm(view_up)


def turned_towards(
    towards: np.ndarray, target: np.ndarray, up_axis: str = DEFAULT_UP,
    *, least: float = 1e-6,
) -> np.ndarray | None:
    """``towards`` (3,) turned about the model's up axis until it points at ``target``
    (3,), a direction from the model's centre, keeping its height along the up axis;
    None when ``target`` lies along the up axis (within ``least`` of its length) or
    ``towards`` does (a view from straight above or below has no side to turn to)."""
    up = np.array(FRONT_VIEWS[up_axis][0], dtype=np.float64)
    towards = np.asarray(towards, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    flat_target = target - (target @ up) * up
    flat_towards = towards - (towards @ up) * up
    length = float(np.linalg.norm(flat_target))
    across = float(np.linalg.norm(flat_towards))
    if length <= least * max(float(np.linalg.norm(target)), 1e-300) or across <= 1e-6:
        return None
    turned = across * flat_target / length + (towards @ up) * up
    return turned / np.linalg.norm(turned)


def front_view(
    renderer: Any,
    points: ArrayLike,
    *,
    up: str = DEFAULT_UP,
    fill: float = FRAME_FILL,
    right_share: float = 0.0,
) -> None:
    """Point ``renderer``'s camera at ``points`` from the front, filling the frame
    (:func:`frame_view` from the front of :data:`FRONT_VIEWS`)."""
    towards, view_up = view_direction(up, "front")
    frame_view(renderer, points, towards=towards, view_up=view_up, fill=fill,
               right_share=right_share)


def frame_view(
    renderer: Any,
    points: ArrayLike,
    *,
    towards: ArrayLike,
    view_up: ArrayLike,
    fill: float = FRAME_FILL,
    right_share: float = 0.0,
    left_share: float = 0.0,
) -> None:
    """Point ``renderer``'s camera at ``points`` from ``towards``, filling the frame.

    Parameters
    ----------
    renderer : pyvista.Renderer
    points : (M, 3) float
        What must be in view (the cage, the mesh).
    towards, view_up : (3,) float, keyword-only
        The direction from the points to the camera, and the camera's up (orthogonal
        to it; :func:`view_direction`).
    fill : float, keyword-only
        The share of the frame's height (or of its usable width) the points span.
    right_share, left_share : float, keyword-only
        The shares of the frame's width, on the right and on the left, kept free (for
        the colour bars).

    The camera (perspective, its view angle unchanged) looks at the centre of the
    points' box, placed on the points' nearest side so that every point projects inside
    the frame: for a point at (x, y) across the view and z towards the camera from that
    centre, the distance d must satisfy |x| <= (d - z) t_x and |y| <= (d - z) t_y,
    where t are the tangents of the half view angles times ``fill``. The picture is
    shifted (``vtkCamera.SetWindowCenter``) into the free part of the frame.
    """
    towards = np.asarray(towards, dtype=np.float64)
    view_up = np.asarray(view_up, dtype=np.float64)
    right = np.cross(view_up, towards)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    camera = renderer.camera
    camera.parallel_projection = False
    lower, upper = pts.min(axis=0), pts.max(axis=0)
    centre = 0.5 * (lower + upper)
    rel = pts - centre
    x, y, z = rel @ right, rel @ view_up, rel @ towards
    width, height = (max(int(s), 1) for s in renderer.GetSize())
    tan_v = np.tan(np.radians(camera.view_angle) / 2.0) * fill
    usable = max(1.0 - right_share - left_share, 0.05)
    tan_h = tan_v * usable * width / height
    extent = max(float(np.linalg.norm(upper - lower)), 1e-12)
    distance = float(np.max(np.maximum(z + np.abs(x) / tan_h, z + np.abs(y) / tan_v)))
    distance = max(distance, float(z.max()) + 1e-3 * extent)
    camera.focal_point = tuple(centre)
    camera.position = tuple(centre + distance * towards)
    camera.up = tuple(view_up)
    # the focal point appears at the centre of the part of the frame left free
    camera.SetWindowCenter(right_share - left_share, 0.0)
    renderer.ResetCameraClippingRange()
