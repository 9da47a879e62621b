"""Green coordinates' accuracy, the figures of docs/families.md: rest-cage reproduction
|f(eta) - eta| / size at random inside points and next to edges and vertices, and how far
a shear or a stretch of the cage is from being followed (tests/test_green.py's points).
Run: ``python3 benchmarks/green_accuracy.py`` (no timings)."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import numpy as np, hcvis
from hcvis.green import green_coordinates, green_deform
from test_green import inside_2d, inside_3d, _near_2d, HORSESHOE  # noqa: E402
from shapes import horseshoe, star, icosphere, dented_cube, l_prism
for name, v in [("square horseshoe", HORSESHOE), ("round horseshoe", horseshoe()), ("star", star(16))]:
    c = hcvis.Cage(v); p = inside_2d(v, 400, seed=1); phi, psi = green_coordinates(c, p)
    print(name, "inside", np.abs(green_deform(c, phi, psi, v) - p).max() / np.ptp(v, axis=0).max())
v = HORSESHOE * 0.77 + 0.13; c = hcvis.Cage(v)
for d in (1e-4, 1e-6, 1e-7, 1e-12):
    p = _near_2d(v, d * 2.31); phi, psi = green_coordinates(c, p)
    print("2D near", d, np.abs(green_deform(c, phi, psi, v) - p).max() / 2.31)
for name, c in [("icosphere", icosphere(2)), ("dented", dented_cube()), ("l_prism", l_prism())]:
    p = inside_3d(c, 300, seed=2); phi, psi = green_coordinates(c, p)
    print(name, "inside", np.abs(green_deform(c, phi, psi, c.vertices) - p).max() / np.ptp(c.vertices, axis=0).max())
v = horseshoe(); c = hcvis.Cage(v); p = inside_2d(v, 300, seed=4); phi, psi = green_coordinates(c, p)
shear = np.array([[1.0, 0.6], [0.0, 1.0]])
print("shear error", np.abs(green_deform(c, phi, psi, v @ shear.T) - p @ shear.T).max(), "size", np.ptp(v, axis=0).max())
c = dented_cube(); p = inside_3d(c, 200, seed=6); phi, psi = green_coordinates(c, p)
st = np.diag([1.8, 1.0, 0.6]); print("3D stretch error", np.abs(green_deform(c, phi, psi, c.vertices @ st.T) - p @ st.T).max())
from test_green import _near_3d
for d in (1e-2, 1e-4, 1e-5, 1e-6, 1e-7, 1e-12):
    worst = {}
    for c in (icosphere(2), dented_cube(), l_prism()):
        size = np.ptp(c.vertices, axis=0).max()
        for kind, p in _near_3d(c, d * size).items():
            phi, psi = green_coordinates(c, p)
            e = np.abs(green_deform(c, phi, psi, c.vertices) - p).max() / size
            worst[kind] = max(worst.get(kind, 0.0), e)
    print("3D near", d, ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
