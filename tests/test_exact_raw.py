"""Exact cases checked on the RAW solve, and the discretisation against its own formula.

The store's row correction (``NodeStore.finish``) forces any positive row of a triangle or
tetrahedron cage onto barycentric coordinates, so those cases prove nothing after it
(issue 19: they passed with the whole solve replaced by random positive numbers). Here
the stored rows are read as the solve wrote them (``store.values``: clipped at 0, not
corrected), and cases where the correction has freedom are added: a rectangle (4
vertices, 3 constraints), whose harmonic coordinates are bilinear, which the 5-point
ghost-value scheme reproduces exactly (x y is harmonic and linear along every grid line),
and a box (8 vertices, 4 constraints). A box cage's faces are triangles, on which the
boundary values are linear, not bilinear: its harmonic coordinates are not trilinear
(measured: 0.75 against trilinear 0.7656 at a face node), so the box's raw rows are
checked for what the scheme does give exactly, partition of unity and linear
reproduction, and against the independent solve below.

The last tests compare hcvis's solve with :mod:`ghost_reference`: the same equations
assembled from the ghost-value formula with no code of hcvis's engine, on cages with
arm crossings on every face.
"""

from __future__ import annotations

import itertools
import os

import numpy as np
import pytest

import hcvis

from ghost_reference import ghost_value_solution
from shapes import TET_F, TET_V, dented_cube

DATA = os.path.join(os.path.dirname(__file__), "data")


def reference_cage(name: str) -> hcvis.Cage:
    """The cage of ``tests/data/reference_NAME.npz`` (scripts/make_reference.py's)."""
    with np.load(os.path.join(DATA, f"reference_{name}.npz")) as data:
        return hcvis.Cage(data["vertices"], data["faces"] if "faces" in data else None)

#: A float64 direct solve of these small systems: measured at most 2e-15 from the exact
#: values on every case below (the issue's random-rows mutant is off by > 1e-2).
RAW_TOL = 1e-12


def raw_rows(field):
    """(node positions (K, d), raw stored rows (K, N) float64) of a harmonic field."""
    store = field.store
    assert store.dtype == np.float64
    return store.positions(store.node_ids), np.asarray(store.values, dtype=np.float64)


def barycentric(points, simplex):
    simplex = np.asarray(simplex, dtype=float)
    m = (simplex[1:] - simplex[0]).T
    lam = np.linalg.solve(m, (points - simplex[0]).T).T
    return np.column_stack([1 - lam.sum(axis=1), lam])


def multilinear(points, lower, upper):
    """Bilinear coordinates of an axis-aligned rectangle (vertices x fastest)."""
    t = (points - lower) / (upper - lower)
    dim = points.shape[1]
    columns = []
    for corner in itertools.product((0, 1), repeat=dim):
        corner = corner[::-1]  # x fastest
        w = np.ones(len(points))
        for a in range(dim):
            w = w * (t[:, a] if corner[a] else 1 - t[:, a])
        columns.append(w)
    return np.column_stack(columns)


def box_cage(lower, upper):
    """An axis-aligned box as an 8-vertex triangle cage (vertices x fastest)."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    v = np.array([[(upper if c[a] else lower)[a] for a in range(3)]
                  for c in ((x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1))])
    faces = [[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
             [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]]
    return hcvis.Cage(v, faces)


# -- simplices: the raw rows, which the correction cannot mend -------------------------
@pytest.mark.parametrize("level", [3, 5, 7])
def test_triangle_raw_solve_is_barycentric(level):
    triangle = np.array([[0.1, -0.2], [1.3, 0.15], [0.4, 0.9]])
    field = hcvis.harmonic_field(hcvis.Cage(triangle), level=level)
    pos, raw = raw_rows(field)
    np.testing.assert_allclose(raw, barycentric(pos, triangle), atol=RAW_TOL, rtol=0)


@pytest.mark.parametrize("level", [3, 5])
def test_tetrahedron_raw_solve_is_barycentric(level):
    field = hcvis.harmonic_field(hcvis.Cage(TET_V, TET_F), level=level, precision="float64")
    pos, raw = raw_rows(field)
    np.testing.assert_allclose(raw, barycentric(pos, TET_V), atol=RAW_TOL, rtol=0)


# -- where the correction has freedom: rectangle and box ----------------------------------
@pytest.mark.parametrize("lower, upper, level", [
    ((0.0, 0.0), (2.0, 1.0), 5),               # round: nodes on the edges and vertices
    ((0.0137, -0.2071), (1.3119, 0.6531), 5),  # arms cross every edge
    ((0.0137, -0.2071), (1.3119, 0.6531), 7),
])
def test_rectangle_raw_solve_and_weights_are_bilinear(lower, upper, level):
    lower, upper = np.asarray(lower), np.asarray(upper)
    corners = [(lower[0], lower[1]), (upper[0], lower[1]), (upper[0], upper[1]),
               (lower[0], upper[1])]
    field = hcvis.harmonic_field(hcvis.Cage(corners), level=level)
    pos, raw = raw_rows(field)
    # vertex order of the cage: (0,0) (1,0) (1,1) (0,1); multilinear's: (0,0) (1,0) (0,1) (1,1)
    expected = multilinear(pos, lower, upper)[:, [0, 1, 3, 2]]
    np.testing.assert_allclose(raw, expected, atol=RAW_TOL, rtol=0)
    p = np.random.default_rng(level).uniform(lower, upper, (2000, 2))
    np.testing.assert_allclose(field.weights(p), multilinear(p, lower, upper)[:, [0, 1, 3, 2]],
                               atol=RAW_TOL, rtol=0)


@pytest.mark.parametrize("lower, upper, level", [
    ((0.0, 0.0, 0.0), (2.0, 1.0, 1.0), 4),
    ((0.0137, -0.2071, 0.1129), (1.3119, 0.6531, 0.9377), 4),
    ((0.0137, -0.2071, 0.1129), (1.3119, 0.6531, 0.9377), 5),
])
def test_box_raw_solve_reproduces_linear_functions(lower, upper, level):
    cage = box_cage(lower, upper)
    field = hcvis.harmonic_field(cage, level=level, precision="float64")
    pos, raw = raw_rows(field)
    np.testing.assert_allclose(raw.sum(axis=1), 1.0, atol=RAW_TOL, rtol=0)
    np.testing.assert_allclose(raw @ cage.vertices, pos, atol=RAW_TOL, rtol=0)
    assert raw.min() >= 0 and raw.max() <= 1
    d = field.diagnostics()
    assert d.raw_partition_of_unity_error < RAW_TOL and d.correction < RAW_TOL
    # the float32 store (the 3D default): its rows within float32 rounding of the same
    field32 = hcvis.harmonic_field(cage, level=level)
    np.testing.assert_allclose(field32.store.values, raw, atol=2e-6, rtol=0)


# -- the discretisation against its formula, assembled independently ---------------------
def slit_polygon():
    """A polygon with a slit 0.3 cells wide at level 5, so arms between two inside nodes
    cross the cage twice (DESIGN.md's first pitfall). Its lowest and highest x and its
    lowest y are at three vertices, so no vertex is a grid node (the grid's lower corner
    is one, and so is every point 2**level cells from it along the longest side)."""
    w = 0.3 * (1.31 / 32)
    return np.array([[0.013, 0.071], [0.712, 0.031], [1.317, 0.083], [1.291, 1.012], [0.671 + w, 1.004],
                     [0.671 + w, 0.331], [0.671, 0.331], [0.671, 1.003], [0.027, 0.991]])


@pytest.mark.parametrize("name, make, level", [
    ("polygon", lambda: reference_cage("2d"), 6),
    ("slit", lambda: hcvis.Cage(slit_polygon()), 5),
    ("polyhedron", lambda: reference_cage("3d"), 4),
    ("dented-cube", dented_cube, 4),
])
def test_the_solve_matches_the_ghost_value_formula_assembled_independently(name, make, level):
    cage = make()
    ids, expected = ghost_value_solution(cage, level)
    field = hcvis.harmonic_field(cage, level=level, precision="float64")
    store = field.store
    # the same inside nodes, none on the cage
    assert store.n_stored == len(ids)
    rows = store.row_of[ids]
    assert np.all(rows >= 0)
    # many arms cross the cage (theta < 1), so the formula's ghost term is exercised
    from hcvis._engine.lattice import rasterize_cage

    ras = rasterize_cage(cage, field.grid)[0]
    assert ras.arm_node.size > 100
    np.testing.assert_allclose(store.values[rows], expected, atol=1e-12, rtol=0)
