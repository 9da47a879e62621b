"""The 3D camera: a front view by the model's up axis, placed so the model fills the frame.

:func:`front_view` points a renderer's camera at points from the front (the view-up and
the camera's side from :data:`FRONT_VIEWS`), perspective, at the distance where every
point projects inside :data:`FRAME_FILL` of the frame, leaving a share of the frame's
width free on the right for the colour bar (:data:`COLOUR_BAR_SHARE`). The 3D painter's
``reset_camera`` (key R, and every off-screen picture) uses it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import HcvisInputError
from ..view import DEFAULT_UP, UP_AXES

__all__ = ["COLOUR_BAR_SHARE", "FRAME_FILL", "FRONT_VIEWS", "front_view"]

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


def front_view(
    renderer: Any,
    points: ArrayLike,
    *,
    up: str = DEFAULT_UP,
    fill: float = FRAME_FILL,
    right_share: float = 0.0,
) -> None:
    """Point ``renderer``'s camera at ``points`` from the front, filling the frame.

    Parameters
    ----------
    renderer : pyvista.Renderer
    points : (M, 3) float
        What must be in view (the cage, the mesh).
    up : str, keyword-only
        A key of :data:`FRONT_VIEWS`: the view-up vector and the side the camera is on.
    fill : float, keyword-only
        The share of the frame's height (or of its usable width) the points span.
    right_share : float, keyword-only
        The share of the frame's width, on the right, kept free (for the colour bar).

    The camera (perspective, its view angle unchanged) looks at the centre of the
    points' box, placed on the points' nearest side so that every point projects inside
    the frame: for a point at (x, y) across the view and z towards the camera from that
    centre, the distance d must satisfy |x| <= (d - z) t_x and |y| <= (d - z) t_y,
    where t are the tangents of the half view angles times ``fill``. The picture is
    shifted left (``vtkCamera.SetWindowCenter``) into the free part of the frame.
    """
    if up not in UP_AXES:
        raise HcvisInputError(f"the up axis is one of {', '.join(UP_AXES)}, got {up!r}")
    view_up, towards = (np.array(v, dtype=np.float64) for v in FRONT_VIEWS[up])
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
    usable = 1.0 - right_share
    tan_h = tan_v * usable * width / height
    extent = max(float(np.linalg.norm(upper - lower)), 1e-12)
    distance = float(np.max(np.maximum(z + np.abs(x) / tan_h, z + np.abs(y) / tan_v)))
    distance = max(distance, float(z.max()) + 1e-3 * extent)
    camera.focal_point = tuple(centre)
    camera.position = tuple(centre + distance * towards)
    camera.up = tuple(view_up)
    # the focal point appears at the centre of the part of the frame left free
    camera.SetWindowCenter(right_share, 0.0)
    renderer.ResetCameraClippingRange()
