"""What a view shows and how it is checked: :class:`ViewSettings` and its values.

The model (:mod:`hcvis.model`) holds one ``ViewSettings``; :func:`check_view_setting`
checks a value of any setting but ``selected_vertex``'s range (which needs the cage).
Scene files keep every setting: the original ones by their own keys, the others
(:data:`EXTRA_VIEW_FIELDS`) under ``extra["view"]``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import HcvisInputError

__all__ = [
    "ViewSettings",
    "MODES",
    "UP_AXES",
    "DEFAULT_UP",
    "VIEWPOINTS",
    "EDGES_UP_TO_FACES",
    "MESH_COLOURINGS",
    "VIEW_FIELDS",
    "EXTRA_VIEW_FIELDS",
    "MAX_ISOLINES",
    "check_view_setting",
    "check_angle",
    "check_cmap",
    "check_isolines",
    "check_isosurfaces",
    "parse_levels",
    "same_setting",
]

#: What the colour map shows: one coordinate, the dominant vertex, or the
#: partition-of-unity error |sum_i h_i - 1|.
MODES = ("coordinate", "dominant", "pou-error")
#: The up axes a 3D model may have (``ViewSettings.up``).
UP_AXES = ("x", "y", "z")
#: The up axis when nothing says otherwise: +Y, the OBJ/glTF convention.
DEFAULT_UP = "y"
#: A mesh with more faces than this is shown without its edges when it is opened
#: (``ViewSettings.show_edges`` turned off; a scene file's own setting wins).
EDGES_UP_TO_FACES = 5000
#: Where a 3D camera looks from (``ViewSettings.viewpoint``), named from the front view
#: by the model's up axis as Blender's numpad names them: "right" is the camera on the
#: right of the front view (numpad 3), "top" above with the front at the bottom of the
#: picture (numpad 7); "three-quarter" is the front turned 45 degrees to the right and
#: raised 30 degrees (between the front, the right and the top).
VIEWPOINTS = ("front", "back", "left", "right", "top", "bottom", "three-quarter")
#: What the mesh may be coloured by (``ViewSettings.mesh_colouring``): nothing, or one
#: of the figures of :mod:`hcvis.distortion`.
MESH_COLOURINGS = ("none", "displacement", "area_ratio", "angle_distortion")


@dataclass
class ViewSettings:
    """How the scene draws the model.

    Attributes
    ----------
    selected_vertex : int
        The cage vertex whose coordinate field is shown (and whose handle is highlighted).
    cmap : str
        A colour map name known to matplotlib (``"viridis"``, ``"coolwarm"``, ...).
    isolines : int or list of float
        ``n`` evenly spaced isoline values strictly between 0 and 1
        (``k / (n + 1)``), or the values themselves; 0 or ``[]`` for none.
    show_edges : bool
        Draw the mesh's edges (and its cells' outlines).
    show_labels : bool
        Draw the grid nodes coloured by label (outside / boundary / inside).
    show_mesh, show_cage, show_field : bool
        Layers that can be hidden.
    mode : str
        One of :data:`MODES`.
    deform_field : bool
        When the cage has moved, draw the field (colour map and isolines) carried
        along by it, as the mesh is; False draws it on the rest cage.
    show_vertex_numbers : bool
        Write each cage vertex's index beside it.
    up : str
        3D: the model's up axis, one of :data:`UP_AXES` (``"y"``, the OBJ/glTF
        convention, by default): the camera looks from the front with it pointing up.
    isosurfaces : int or list of float
        3D: ``n`` isosurfaces of the selected coordinate spread evenly over its colour
        range, or their values (strictly between 0 and 1), shown instead of the slices;
        0 or ``[]`` for the slices.
    mesh_colouring : str
        One of :data:`MESH_COLOURINGS`: colour the mesh by how far each point moved, or
        by each face's area ratio or angle change (:mod:`hcvis.painters.mesh_colouring`);
        ``"none"`` for its plain colour.
    viewpoint : str
        3D: where the camera looks from, one of :data:`VIEWPOINTS` (``"front"``).
    azimuth, elevation : float
        3D: degrees the camera is then turned about the view's up direction (positive:
        towards the right) and raised (positive: from above; -90 to 90), as ParaView's
        camera Azimuth and Elevation.
    turn_to_selected : bool
        3D: selecting a vertex turns the camera about the model's up axis to the side
        where that vertex is (its height above the model kept), so the vertex and its
        field face the viewer.
    """

    selected_vertex: int = 0
    cmap: str = "viridis"
    isolines: int | list[float] = 10
    show_edges: bool = True
    show_labels: bool = False
    show_mesh: bool = True
    mode: str = "coordinate"
    show_cage: bool = True
    show_field: bool = True
    deform_field: bool = True
    show_vertex_numbers: bool = False
    up: str = DEFAULT_UP
    isosurfaces: int | list[float] = 0
    mesh_colouring: str = "none"
    viewpoint: str = "front"
    azimuth: float = 0.0
    elevation: float = 0.0
    turn_to_selected: bool = True

    def isoline_values(self) -> NDArray[np.float64]:
        """(K,) float: the isoline values this setting stands for."""
        if isinstance(self.isolines, (int, np.integer)):
            n = int(self.isolines)
            return np.arange(1, n + 1, dtype=np.float64) / (n + 1)
        return np.asarray(self.isolines, dtype=np.float64).reshape(-1)


VIEW_FIELDS = tuple(f.name for f in dataclasses.fields(ViewSettings))
# view settings that do not make a model dirty (what is looked at, not what is made)
UNSAVED_VIEW_FIELDS = ("selected_vertex",)
# view settings a scene file keeps under "extra" -> "view" (the others have their own keys)
EXTRA_VIEW_FIELDS = (
    "mode", "show_mesh", "show_cage", "show_field", "deform_field", "show_vertex_numbers",
    "up", "isosurfaces", "mesh_colouring", "viewpoint", "azimuth", "elevation",
    "turn_to_selected",
)
BOOL_VIEW_FIELDS = (
    "show_edges", "show_labels", "show_mesh", "show_cage", "show_field", "deform_field",
    "show_vertex_numbers", "turn_to_selected",
)


def check_view_setting(name: str, value: Any) -> Any:
    """``value`` checked (and normalised) for the view setting ``name``.

    Raises
    ------
    hcvis.HcvisInputError
        For an unknown setting or a bad value (the message says which and why).
    """
    if name not in VIEW_FIELDS:
        raise HcvisInputError(
            f"unknown view setting {name!r}: choose from {', '.join(VIEW_FIELDS)}"
        )
    if name == "selected_vertex":  # the model checks it against its cage
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise HcvisInputError(f"a cage vertex is a whole number, got {value!r}")
        return int(value)
    if name == "cmap":
        return check_cmap(value)
    if name == "isolines":
        return check_isolines(value)
    if name == "isosurfaces":
        return check_isosurfaces(value)
    if name == "up":
        if value not in UP_AXES:
            raise HcvisInputError(f"the up axis is one of x, y, z, got {value!r}")
        return value
    if name == "viewpoint":
        if value not in VIEWPOINTS:
            raise HcvisInputError(
                f"unknown viewpoint {value!r}: choose one of {', '.join(VIEWPOINTS)}"
            )
        return value
    if name in ("azimuth", "elevation"):
        return check_angle(name, value)
    if name == "mesh_colouring":
        if value not in MESH_COLOURINGS:
            raise HcvisInputError(
                f"unknown mesh colouring {value!r}: choose one of {', '.join(MESH_COLOURINGS)}"
            )
        return value
    if name == "mode":
        if value not in MODES:
            raise HcvisInputError(f"unknown view mode {value!r}: choose one of {', '.join(MODES)}")
        return value
    if name in BOOL_VIEW_FIELDS:
        if not isinstance(value, (bool, np.bool_)):
            raise HcvisInputError(f"view setting {name} must be True or False, got {value!r}")
        return bool(value)
    return value  # pragma: no cover - every field is handled above


def check_angle(name: str, value: Any) -> float:
    """``value`` as degrees for ``name`` (``"azimuth"``: any, brought to (-180, 180];
    ``"elevation"``: -90 to 90)."""
    if isinstance(value, (bool, np.bool_)):
        raise HcvisInputError(f"the {name} is a number of degrees, got {value!r}")
    try:
        degrees = float(value)
    except (TypeError, ValueError):
        raise HcvisInputError(f"the {name} is a number of degrees, got {value!r}") from None
    if not np.isfinite(degrees):
        raise HcvisInputError(f"the {name} is a finite number of degrees, got {value!r}")
    if name == "elevation":
        if not -90.0 <= degrees <= 90.0:
            raise HcvisInputError(f"the elevation is -90 to 90 degrees, got {degrees:g}")
        return degrees
    turned = (degrees + 180.0) % 360.0 - 180.0  # [-180, 180)
    return 180.0 if turned == -180.0 else turned + 0.0


def same_setting(a: Any, b: Any) -> bool:
    if isinstance(a, list) or isinstance(b, list):
        return isinstance(a, list) and isinstance(b, list) and a == b
    return bool(a == b) and type(a) is type(b)


def check_cmap(name: Any) -> str:
    """Return ``name`` if it is a colour map matplotlib knows, else raise.

    Raises
    ------
    hcvis.HcvisInputError
        Naming a few valid choices.
    """
    import matplotlib

    if not isinstance(name, str) or name not in matplotlib.colormaps:
        raise HcvisInputError(
            f"unknown colour map {name!r}: try viridis, plasma, magma, coolwarm, "
            f"turbo, gray (any matplotlib colour map name)"
        )
    return name


def parse_levels(text: str, *, what: str = "isolines") -> int | list[float]:
    """``"10"`` -> 10, ``"0.2, 0.5"`` -> [0.2, 0.5] (a count or values, as typed)."""
    text = str(text).strip()
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return [float(part) for part in text.replace(";", ",").split(",") if part.strip()]
    except ValueError:
        raise HcvisInputError(
            f"{what} must be a count (10) or values separated by commas (0.1,0.5), "
            f"got {text!r}"
        ) from None


def check_isosurfaces(value: Any) -> int | list[float]:
    """Return a valid ``isosurfaces`` setting: a count 0 to 100, or values in (0, 1)."""
    if isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)):
        if not 0 <= int(value) <= 100:
            raise HcvisInputError(f"the number of isosurfaces must be 0 to 100, got {value}")
        return int(value)
    try:
        setting = check_isolines(value)
    except HcvisInputError:
        raise HcvisInputError(f"isosurfaces are a count or a list of values, got {value!r}") from None
    bad = [v for v in setting if not 0.0 < v < 1.0]  # type: ignore[union-attr]
    if bad:
        raise HcvisInputError(f"an isosurface value lies strictly between 0 and 1, got {bad[0]:g}")
    return setting


#: Most isolines drawn (a count, or a list of values): each is a contour pass.
MAX_ISOLINES = 1000


def check_isolines(value: Any) -> int | list[float]:
    """Return a valid ``isolines`` setting: an int >= 0, or a list of finite floats."""
    if isinstance(value, (bool, np.bool_)):
        raise HcvisInputError(f"isolines must be a count or a list of values, got {value!r}")
    if isinstance(value, (int, np.integer)):
        if not 0 <= int(value) <= MAX_ISOLINES:
            raise HcvisInputError(
                f"the number of isolines must be 0 to {MAX_ISOLINES}, got {value}"
            )
        return int(value)
    if hasattr(value, "__len__") and len(value) > MAX_ISOLINES:
        raise HcvisInputError(
            f"at most {MAX_ISOLINES} isoline values, got {len(value)}"
        )
    try:
        values = [float(v) for v in value]
    except (TypeError, ValueError, OverflowError):
        raise HcvisInputError(
            f"isolines must be a count or a list of values, got {_short(value)}"
        ) from None
    if len(values) > MAX_ISOLINES:
        raise HcvisInputError(f"at most {MAX_ISOLINES} isoline values, got {len(values)}")
    if not all(np.isfinite(values)):
        raise HcvisInputError(f"isoline values must be finite numbers, got {_short(values)}")
    return values

def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
