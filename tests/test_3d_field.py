"""Harmonic coordinates of 3D cages through the public API (hcvis.harmonic_field).

What DESIGN.md promises, checked on a tetrahedron (exact: barycentric coordinates), an
icosphere and two concave cages (an L-shaped prism with round coordinates, so grid
nodes lie on its faces, edges and vertices, and a cube with a dent in general
position): interpolation at the cage, partition of unity, linear reproduction and
[0, 1] bounds at random interior points and at points within one cell of the cage,
second-order convergence, and the solver choices agreeing with each other.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import hcvis
from hcvis import Cage
from hcvis._engine.amg import BlockVCycle
from hcvis._engine.solvers3d import (
    block_pcg,
    choose_method,
    estimate_solve_bytes,
    solve_spd_3d,
)

from shapes import TET_F, TET_V, dented_cube, icosphere, inside_points, l_prism, near_cage

#: The README's figure for partition of unity, linear reproduction and the exact cases
#: (about 1e-13, rounding); measured at most 5e-16 on these unit-sized cages.
TOL = 1e-13


def check_coordinates(field, points, *, tol=TOL) -> None:
    w = field.weights(points)
    keep = ~np.isnan(w[:, 0])
    w, p = w[keep], points[keep]
    assert len(w) > 0
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=tol, rtol=0)
    np.testing.assert_allclose(w @ field.cage.vertices, p, atol=tol, rtol=0)
    assert w.min() >= -1e-12 and w.max() <= 1 + 1e-12


@pytest.mark.parametrize("level", [3, 4, 5])
def test_tetrahedron_gives_barycentric_coordinates(level):
    cage = Cage(TET_V, TET_F)
    field = hcvis.harmonic_field(cage, level=level)
    p = np.random.default_rng(level).dirichlet([1, 1, 1, 1], size=500) @ TET_V
    bary = np.c_[1 - p.sum(axis=1), p]
    np.testing.assert_allclose(field.weights(p), bary, atol=TOL, rtol=0)
    # and at every grid node inside or on it
    values = np.asarray(field.grid.point_data["coordinates"])
    known = ~np.isnan(values[:, 0])
    nodes = np.asarray(field.grid.points)[known]
    np.testing.assert_allclose(values[known], np.c_[1 - nodes.sum(axis=1), nodes], atol=TOL)


@pytest.mark.parametrize(
    "make_cage, level",
    [(icosphere, 4), (l_prism, 4), (l_prism, 5), (dented_cube, 4)],
    ids=["icosphere-4", "l-prism-4", "l-prism-5", "dented-cube-4"],
)
def test_partition_of_unity_linear_reproduction_and_bounds(make_cage, level):
    cage = make_cage()
    field = hcvis.harmonic_field(cage, level=level)
    check_coordinates(field, inside_points(cage, 400))
    check_coordinates(field, near_cage(cage, field.spacing, 300, with_vertices=True))
    d = field.diagnostics()
    assert d.partition_of_unity_error <= TOL and d.linear_reproduction_error <= TOL
    assert d.min_coordinate >= -1e-12 and d.max_coordinate <= 1 + 1e-12


def test_coordinates_interpolate_the_cage():
    cage = l_prism()
    field = hcvis.harmonic_field(cage, level=4)
    np.testing.assert_allclose(field.weights(cage.vertices), np.eye(cage.n_vertices), atol=TOL)
    # on a face: the barycentric coordinates of its triangle
    rng = np.random.default_rng(5)
    face = cage.faces[rng.integers(0, len(cage.faces), 50)]
    bary = rng.dirichlet([1, 1, 1], size=50)
    pts = np.einsum("kd,kdj->kj", bary, cage.vertices[face])
    expected = np.zeros((50, cage.n_vertices))
    np.put_along_axis(expected, face, bary, axis=1)
    np.testing.assert_allclose(field.weights(pts), expected, atol=TOL)


def test_outside_points_get_nan_rows():
    field = hcvis.harmonic_field(icosphere(1), level=3)
    w = field.weights([[2.0, 0, 0], [0, 0, 0], [0, 0.999, 0.5]])
    assert np.isnan(w[0]).all() and not np.isnan(w[1]).any()


def test_interior_locality_in_the_l_prism():
    # the far end of one arm barely feels the far end of the other
    cage = l_prism()
    field = hcvis.harmonic_field(cage, level=5)
    w = field.weights([[1.9, 0.5, 0.5], [0.5, 1.9, 0.5]])
    far_x = [1, 2, 7, 8]  # vertices at x = 2
    far_y = [4, 5, 10, 11]  # vertices at y = 2
    assert w[1, far_x].sum() < 0.05 and w[0, far_y].sum() < 0.05


def test_second_order_convergence():
    """Errors against a finer reference fall by about 4 per level (measured: see docs/3d.md)."""
    cage = icosphere(1)
    pts = inside_points(cage, 200, seed=7)
    pts = pts[np.linalg.norm(pts, axis=1) < 0.7]
    reference = hcvis.harmonic_field(cage, level=5).weights(pts)
    errors = [
        np.abs(hcvis.harmonic_field(cage, level=level).weights(pts) - reference).max()
        for level in (3, 4)
    ]
    # second order: e(3) = 16 e, e(4) = 4 e against the exact solution; against the
    # level-5 reference (its own error e) that reads 15 e and 3 e, an order of 2.3
    order = np.log2(errors[0] / errors[1])
    assert order > 1.6, f"errors {errors}: observed order {order:.2f}"


def test_field_round_trips_through_a_vti_file(tmp_path):
    cage = l_prism()
    field = hcvis.harmonic_field(cage, level=3)
    path = tmp_path / "f.vti"
    field.save(path)
    loaded = hcvis.CoordinateField.load(path)
    assert loaded.cage == cage and loaded.dim == 3
    p = inside_points(cage, 50)
    np.testing.assert_allclose(loaded.weights(p), field.weights(p), atol=1e-14)


# ----------------------------------------------------------------------------------
# the solvers
# ----------------------------------------------------------------------------------


def lattice_system(cage: Cage, level: int):
    from hcvis._engine.lattice import rasterize_cage, assemble
    from hcvis.field import make_grid

    grid = make_grid(cage, level)
    ras, _, _, dims = rasterize_cage(cage, grid)
    _, A, B, _ = assemble(cage, ras, dims)
    return A, B.toarray()  # assemble gives the right-hand sides sparse


def test_the_3d_solve_matches_an_independent_dense_solve():
    from reference import dense_solution

    cage = l_prism()
    unknown, expected = dense_solution(cage, 4)
    assert len(unknown) > 500
    field = hcvis.harmonic_field(cage, level=4, precision="float64")
    np.testing.assert_allclose(field.node_values(unknown), expected, rtol=0, atol=1e-13)


def test_multigrid_cg_matches_the_direct_solve():
    A, B = lattice_system(icosphere(1), 5)
    direct = solve_spd_3d(A, B, method="cholmod" if choose_method(1) == "cholmod" else "superlu")
    amg = solve_spd_3d(A, B, method="amg", rtol=1e-10)
    residual = np.linalg.norm(A @ amg - B, axis=0) / np.linalg.norm(B, axis=0)
    assert residual.max() <= 1e-10
    np.testing.assert_allclose(amg, direct, atol=1e-9)
    assert np.abs(amg.sum(axis=1) - 1).max() < 1e-8


def test_block_pcg_is_a_real_solver():
    # CG with the V-cycle preconditioner converges in few iterations; with an identity
    # "preconditioner" it needs many more (the V-cycle is doing the work)
    A, B = lattice_system(icosphere(1), 5)
    vcycle = BlockVCycle(A)
    assert vcycle.n_red > 0  # the lattice matrix is bipartite: red-black smoothing
    b = B[vcycle.perm, :4].astype(np.float32)
    A32 = vcycle.fine_matrix32
    x, iterations = block_pcg(A32, b, vcycle, rtol=1e-4)
    plain, plain_iterations = block_pcg(A32, b, lambda r: r.copy(), rtol=1e-4)
    assert iterations < 10 and plain_iterations > 2 * iterations
    x64 = np.empty((A.shape[0], 4))
    x64[vcycle.perm] = x
    res = np.linalg.norm(A @ x64 - B[:, :4], axis=0) / np.linalg.norm(B[:, :4], axis=0)
    assert res.max() < 1e-3


def test_solver_chooses_by_size_and_refuses_what_cannot_fit(monkeypatch):
    assert choose_method(10_000) in ("cholmod", "superlu")
    assert choose_method(2_000_000) == "amg"
    assert estimate_solve_bytes(1_000_000, 162, 7_000_000, "amg") > 8 * 1_000_000 * 162
    from hcvis._engine import solvers3d as _solvers3d

    monkeypatch.setattr(_solvers3d, "available_bytes", lambda: 10_000_000)
    A = sp.identity(200_000, format="csr")
    with pytest.raises(hcvis.ResourceError, match=r"needs about .* GB of memory but only 0\.0 GB"):
        solve_spd_3d(A, np.ones((200_000, 50)))


def test_a_progress_callback_can_cancel_the_multigrid_solve():
    A, B = lattice_system(icosphere(1), 5)
    stages = []

    def progress(fraction, stage):
        stages.append(stage)
        if stage.startswith("solved"):
            raise hcvis.Cancelled()

    with pytest.raises(hcvis.Cancelled):
        solve_spd_3d(A, B, method="amg", progress=progress)
    assert any(s.startswith("multigrid ready") for s in stages)
    assert sum(s.startswith("solved") for s in stages) == 1


