"""hcvis: harmonic coordinates for cage-based deformation, in 2D and 3D.

>>> import hcvis
>>> cage = hcvis.Cage([[0, 0], [2, 0], [2, 1], [0, 1]])
>>> field = hcvis.harmonic_field(cage, level=5)
>>> w = field.weights([[0.5, 0.5]])
>>> round(float(w.sum()), 12)  # partition of unity
1.0

The numerical core (this package's top level) needs no display and never imports Qt;
the scene (:mod:`hcvis.scene`) and the window (:mod:`hcvis.window.main`) import lazily.
"""

from __future__ import annotations

from .autocage import CageQuality, CageTooSmallError, cage_quality, make_cage
from .cage import Cage
from .deform import Deformer
from .errors import Cancelled, CageError, FileFormatError, HcvisInputError, ResourceError
from .field import (
    LABEL_BOUNDARY,
    LABEL_INSIDE,
    LABEL_OUTSIDE,
    CoordinateField,
    Diagnostics,
    HarmonicField,
    coordinate_field,
    harmonic_field,
)

__version__ = "0.1.0"

__all__ = [
    "Cage",
    "CageError",
    "CageQuality",
    "CageTooSmallError",
    "Cancelled",
    "CoordinateField",
    "Deformer",
    "Diagnostics",
    "FileFormatError",
    "HarmonicField",
    "HcvisInputError",
    "LABEL_BOUNDARY",
    "LABEL_INSIDE",
    "LABEL_OUTSIDE",
    "ResourceError",
    "cage_quality",
    "coordinate_field",
    "harmonic_field",
    "make_cage",
    "__version__",
]

