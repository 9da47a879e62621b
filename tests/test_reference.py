"""hcvis against an independent reference: a conforming finite-element solve.

``tests/data/reference_*.npz`` were made by ``scripts/make_reference.py`` (its header has
the command): quadratic (P2) finite elements on Triangle / TetGen meshes graded towards
the cage's vertices (2D) or edges (3D), assembled by scikit-fem; no code of hcvis. Each
holds the cage, 120 points strictly inside it (at least 0.02 (2D) / 0.03 (3D) from the
boundary), the reference weights there and ``reference_error``, the largest difference
at the points between that mesh and a coarser one (an upper estimate of the reference's
own error). The cages have no edge or face parallel to a grid axis, so arms cross the
cage everywhere:

* ``2d``: a non-convex 10-gon with a notch whose reflex vertex has an interior angle of
  304 degrees. The harmonic coordinates there behave like r^(pi/omega) = r^0.59, and
  that singularity limits a grid method's order everywhere (pollution): measured order
  about 1, not 2, against the reference (README, "Convergence").
* ``2d_convex``: an irregular convex heptagon: second order.
* ``3d``: a cube's 8 corners moved and turned, 12 triangles: second order.

The figures below are hcvis's largest errors over all points and coordinates, measured
with this checkout (19 December); a test allows 1.5 times that plus the reference's own
error, so a change of the discretisation that makes hcvis less accurate fails.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

import hcvis

DATA = os.path.join(os.path.dirname(__file__), "data")

#: Largest error at each level, measured (see the module docstring).
MEASURED_MAX_ERROR = {
    "2d": {4: 1.037e-01, 5: 4.924e-02, 6: 1.954e-02, 7: 4.088e-03, 8: 3.427e-03},
    "2d_convex": {4: 4.451e-03, 5: 1.520e-03, 6: 2.677e-04, 7: 8.558e-05, 8: 2.475e-05},
    "3d": {3: 2.136e-02, 4: 5.800e-03, 5: 1.652e-03, 6: 4.753e-04},
}
#: Observed order of the RMS error over the levels above (a least-squares slope of
#: log2(rms) against the level), measured: 2d 1.32 (levels 5-8), 2d_convex 1.97,
#: 3d 1.96; the tests ask for 0.25 less (2d: 0.3 less).
LEAST_ORDER = {"2d": 1.0, "2d_convex": 1.7, "3d": 1.7}
MARGIN = 1.5


def reference(name: str):
    with np.load(os.path.join(DATA, f"reference_{name}.npz")) as data:
        return {key: data[key] for key in data.files}


def errors(name: str, level: int) -> np.ndarray:
    """(M, N) |hcvis - reference| at the reference's points."""
    ref = reference(name)
    cage = hcvis.Cage(ref["vertices"], ref.get("faces"))
    field = hcvis.harmonic_field(cage, level=level)
    w = field.weights(ref["points"])
    assert not np.isnan(w).any()
    return np.abs(w - ref["weights"])


def test_the_references_are_sound():
    """The stored values are coordinates, and their own error is far below hcvis's."""
    for name in MEASURED_MAX_ERROR:
        ref = reference(name)
        w, p = ref["weights"], ref["points"]
        assert w.shape == (120, len(ref["vertices"]))
        np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-12)
        np.testing.assert_allclose(w @ ref["vertices"], p, atol=1e-12)
        assert w.min() > -1e-9 and w.max() < 1 + 1e-9
        finest = min(MEASURED_MAX_ERROR[name].values())
        assert ref["reference_error"] < finest / 4, name


@pytest.mark.parametrize("name, level", [
    (name, level) for name, levels in MEASURED_MAX_ERROR.items() for level in levels
])
def test_hcvis_is_as_accurate_as_measured(name, level):
    bound = MARGIN * MEASURED_MAX_ERROR[name][level] + reference(name)["reference_error"]
    assert errors(name, level).max() <= bound


@pytest.mark.parametrize("name", list(MEASURED_MAX_ERROR))
def test_the_observed_convergence_order(name):
    levels = sorted(MEASURED_MAX_ERROR[name])
    if name == "2d":
        levels = levels[1:]  # level 4 does not resolve the notch yet
    rms = [np.sqrt((errors(name, level) ** 2).mean()) for level in levels]
    slope = -np.polyfit(levels, np.log2(rms), 1)[0]
    assert slope >= LEAST_ORDER[name], (name, slope, rms)
