"""3D at scale, checked small: the lean float32 store and its float64 row correction,
the sparsified store, column-block solves into the store, the memory refusal (with
cgroup and address-space limits simulated), and .vtkhdf files (ParaView's reader opens
them; hostile ones are refused).

The big levels themselves are in benchmarks/bench_3d.py.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import pyvista as pv

import hcvis
from hcvis import Cage

from shapes import dented_cube, icosphere, inside_points, near_cage

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def assert_identities(w: np.ndarray, points: np.ndarray, cage: Cage, *, tol: float = 1e-12):
    keep = ~np.isnan(w[:, 0])
    assert keep.sum() > 0
    w, points = w[keep], points[keep]
    assert np.abs(w.sum(axis=1) - 1).max() <= tol
    assert np.abs(w @ cage.vertices - points).max() <= tol
    assert w.min() >= -1e-7


@pytest.fixture(scope="module")
def dented_fields():
    cage = dented_cube()
    return (hcvis.harmonic_field(cage, level=5),
            hcvis.harmonic_field(cage, level=5, precision="float64"))


# -- the lean store ---------------------------------------------------------------
def test_3d_fields_store_only_the_nodes_inside_and_on_the_cage_in_float32(dented_fields):
    field, field64 = dented_fields
    store = field.store
    label = np.asarray(field.grid.point_data["label"])
    assert store.dtype == np.float32 and field64.store.dtype == np.float64
    np.testing.assert_array_equal(store.node_ids, np.flatnonzero(label != hcvis.LABEL_OUTSIDE))
    assert store.n_stored < 0.6 * store.n_points
    dense_bytes = 8 * store.n_points * store.n_vertices
    assert store.nbytes < 0.35 * dense_bytes


def test_float32_rows_keep_partition_of_unity_and_linear_reproduction_to_1e12(dented_fields):
    field, _ = dented_fields
    cage = field.cage
    pts = np.r_[inside_points(cage, 400), near_cage(cage, field.spacing, 300)]
    assert_identities(field.weights(pts), pts, cage)
    # node rows (what the Deformer binds with), and the whole grid
    label = np.asarray(field.grid.point_data["label"])
    ids = np.flatnonzero(label != hcvis.LABEL_OUTSIDE)
    rows = field.node_values(ids)
    assert_identities(rows, field.store.positions(ids), cage)
    assert np.isnan(field.node_values(np.flatnonzero(label == hcvis.LABEL_OUTSIDE)[:5])).all()
    d = field.diagnostics()
    assert d.partition_of_unity_error <= 1e-12 and d.linear_reproduction_error <= 1e-12
    assert d.min_coordinate >= -1e-7
    # raw float32 rows do not hold the identities to 1e-12: the correction is doing it
    raw = field.store.values.astype(np.float64)
    assert np.abs(raw.sum(axis=1) - 1).max() > 1e-9


def test_the_row_correction_keeps_the_multigrid_solves_zeros_non_negative(monkeypatch):
    # The float32 multigrid solve leaves a residual of about 1e-6 in every row; a
    # least-norm correction spread it over all weights and pushed the zero weights of the
    # dented cube's shadowed vertices to -2.5e-8 here (-1.3e-6 on a character cage at
    # level 8). Each weight now changes in proportion to itself: zeros stay zero.
    import hcvis._engine.solvers3d as solvers3d

    monkeypatch.setattr(solvers3d, "DIRECT_MAX_UNKNOWNS", 0)
    cage = dented_cube()
    field = hcvis.harmonic_field(cage, level=5)
    store = field.store
    assert store.dtype == np.float32
    assert (store.values == 0).any()  # shadowed weights the solve undershot, clipped
    label = np.asarray(field.grid.point_data["label"])
    ids = np.flatnonzero(label != hcvis.LABEL_OUTSIDE)
    rows = field.node_values(ids)
    assert_identities(rows, store.positions(ids), cage)
    assert field.diagnostics().min_coordinate >= 0.0
    # every row here spans the space, so each got the change in proportion to its weights
    assert store.weighted.all() and rows.min() >= 0.0
    column = store.column(int(np.argmin(store.values.min(axis=0))))
    np.testing.assert_array_equal(column[ids], rows[:, int(np.argmin(store.values.min(axis=0)))])


def test_float32_costs_little_against_a_float64_solve(dented_fields):
    field, field64 = dented_fields
    pts = inside_points(field.cage, 500)
    difference = np.abs(field.weights(pts) - field64.weights(pts)).max()
    # float32 rounding of coordinates <= 1 (6e-8), propagated through interpolation
    assert difference < 2e-7
    np.testing.assert_allclose(field.coordinate(3), field64.coordinate(3), atol=2e-7)


def test_the_deformer_binds_a_float32_field_to_1e12():
    cage = icosphere(1)
    field = hcvis.harmonic_field(cage, level=4)
    pts = np.r_[inside_points(cage, 300), near_cage(cage, field.spacing, 200)]
    d = hcvis.Deformer(field, pts)
    w = d.weights()
    inside = d.inside
    assert_identities(w[inside], pts[inside], cage)
    moved = cage.vertices * 1.5 + [0.2, 0, 0]  # an affine map is reproduced exactly
    np.testing.assert_allclose(d.deform(moved)[inside], pts[inside] * 1.5 + [0.2, 0, 0],
                               atol=1e-12)


def test_a_sparsified_store_drops_small_weights_and_keeps_the_identities(dented_fields):
    field, _ = dented_fields
    store = field.store
    sparse = store.sparsified(1e-3)
    nnz = sparse.values.nnz
    assert nnz < 0.8 * store.n_stored * store.n_vertices
    ids = store.node_ids[::7]
    rows = sparse.rows(ids)
    assert_identities(rows, store.positions(ids), field.cage)
    assert np.abs(rows - store.rows(ids)).max() < 0.05


# -- column blocks ------------------------------------------------------------------
def lattice_system(cage: Cage, level: int):
    from hcvis._engine.lattice import rasterize_cage, assemble
    from hcvis.field import make_grid

    grid = make_grid(cage, level)
    ras, _, _, dims = rasterize_cage(cage, grid)
    _, A, B, _ = assemble(cage, ras, dims)
    return A, B


def test_blocks_solved_straight_into_the_store_equal_the_whole_solve():
    from hcvis._engine.solvers3d import solve_spd_3d

    A, B = lattice_system(icosphere(1), 4)
    whole = solve_spd_3d(A, B)
    rows = np.random.default_rng(0).permutation(A.shape[0] + 5)[: A.shape[0]]
    out = np.full((A.shape[0] + 5, B.shape[1]), np.nan)
    solve_spd_3d(A, B, out=out, out_rows=rows, block=5)
    np.testing.assert_allclose(out[rows], whole, atol=1e-12, rtol=0)
    # the multigrid path in blocks of 3, float64 (refined to 1e-12) and float32 (1e-6)
    amg64 = solve_spd_3d(A, B, method="amg", block=3)
    np.testing.assert_allclose(amg64, whole, atol=1e-10)
    amg32 = solve_spd_3d(A, B, method="amg", block=3, out=np.empty(whole.shape, np.float32))
    B = B.toarray()
    res = np.linalg.norm(A @ amg32.astype(np.float64) - B, axis=0) / np.linalg.norm(B, axis=0)
    assert res.max() <= 4e-6
    assert np.abs(amg32 - whole).max() < 1e-4



def test_the_assembled_matrix_is_released_before_the_multigrid_blocks_are_solved(monkeypatch):
    """Level 8 holds 0.7 GB of assembled matrix and 0.7 GB of float64 copy that a
    float32 solve does not need: neither is alive while the blocks are solved."""
    import gc
    import weakref

    from hcvis._engine import lattice as _lattice, solvers3d as _solvers3d

    monkeypatch.setattr(_solvers3d, "DIRECT_MAX_UNKNOWNS", 0)  # multigrid at level 4
    assembled = []
    real_assemble = _lattice.assemble

    def assemble(*args):
        unknown, A, B, near = real_assemble(*args)
        assembled.append(weakref.ref(A))
        return unknown, A, B, near

    monkeypatch.setattr(_lattice, "assemble", assemble)
    alive_while_solving = []

    def progress(fraction, stage):
        if stage.startswith("multigrid ready"):
            gc.collect()
            alive_while_solving.append(assembled[0]() is not None)

    cage = icosphere(1)
    field = hcvis.harmonic_field(cage, level=4, progress=progress)
    assert alive_while_solving == [False]
    points = inside_points(cage, 300)
    assert_identities(field.weights(points), points, cage)


def test_a_float32_hierarchy_keeps_no_float64_matrix_and_solves_the_same_bits():
    from hcvis._engine.solvers3d import BlockSolver

    A, B = lattice_system(icosphere(1), 4)
    lean = BlockSolver(A, method="amg", keep_float64=False)
    full = BlockSolver(A, method="amg")
    assert lean.vcycle.A is None and full.vcycle.A is not None
    x = lean.solve(B, 0, 7, dtype=np.float32)
    assert np.array_equal(x, full.solve(B, 0, 7, dtype=np.float32))
    Bd = B[:, :7].toarray()
    res = np.linalg.norm(A @ x.astype(np.float64) - Bd, axis=0) / np.linalg.norm(Bd, axis=0)
    assert res.max() <= 4e-6  # RTOL32 = 1e-6, the true residual accepted up to 4 times it
    with pytest.raises(ValueError, match="float32 blocks only"):
        lean.solve(B, 0, 2, dtype=np.float64)


@pytest.mark.parametrize("slab", [5, 1 << 20])
def test_cut_cells_and_cell_kinds_made_a_slab_at_a_time_are_those_of_every_corner(
        monkeypatch, dented_fields, slab):
    """The cell kinds a binding reads come a slab of planes at a time (no (n_cells, 3)
    index arrays); slabs of 5 cells (one plane each) give what all corners of every
    cell, indexed at once, give."""
    from hcvis._engine import lattice as _lattice
    from hcvis._typing import CELL_MULTILINEAR, CELL_OTHER, CELL_OUTSIDE

    monkeypatch.setattr(_lattice, "CELLS_PER_SLAB", slab)
    from hcvis import examples

    horseshoe = hcvis.harmonic_field(examples.load("horseshoe").cage, level=5)
    for field in (dented_fields[0], horseshoe):
        lattice = field._lattice
        lattice._cut = lattice._cell_kinds = None
        kinds = lattice.cell_kinds()
        cell_dims = lattice.dims - 1
        cells = np.arange(int(np.prod(cell_dims)))
        lower = np.stack(np.unravel_index(cells, tuple(cell_dims), order="F"), axis=1) @ lattice.strides
        corners = lower[:, None] + lattice._corner_offsets() @ lattice.strides
        known = lattice.store.known[corners]
        strict = lattice._ras.inside[corners]
        straddles = known.any(axis=1) & ~strict.all(axis=1)
        assert np.all(lattice.cut[straddles])
        expected = np.where(known[:, 0], CELL_MULTILINEAR, CELL_OUTSIDE)
        expected[lattice.cut] = CELL_OTHER
        np.testing.assert_array_equal(kinds, expected)
        assert (kinds == CELL_MULTILINEAR).any() and (kinds == CELL_OTHER).any()

# -- memory -------------------------------------------------------------------------
def test_available_memory_honours_a_cgroup_limit(tmp_path, monkeypatch):
    from hcvis._engine import limits as _limits

    (tmp_path / "self_cgroup").write_text("0::/user.slice/job\n")
    group = tmp_path / "cg" / "user.slice" / "job"
    group.mkdir(parents=True)
    (group / "memory.max").write_text("800000000\n")
    (group / "memory.current").write_text("300000000\n")
    (tmp_path / "cg" / "user.slice" / "memory.max").write_text("max\n")
    monkeypatch.setattr(_limits, "SELF_CGROUP", str(tmp_path / "self_cgroup"))
    monkeypatch.setattr(_limits, "CGROUP_ROOT", str(tmp_path / "cg"))
    assert _limits._cgroup_headroom() == 500_000_000
    assert _limits.available_bytes() <= 500_000_000
    with pytest.raises(hcvis.ResourceError, match=r"only 0\.5 GB are available: use level \d or lower"):
        hcvis.harmonic_field(icosphere(2), level=8)


def test_a_cube_at_level_8_is_refused_before_labelling_naming_a_level_that_fits(monkeypatch):
    from hcvis._engine import memory as _memory, lattice as _lattice

    cube = pv.Cube().triangulate().clean()
    cage = Cage(cube.points, cube.regular_faces)
    have = 2_000_000_000
    monkeypatch.setattr(_memory, "available_bytes", lambda: have)
    called = []
    monkeypatch.setattr(_lattice, "rasterize_cage", lambda *a: called.append(a))
    with pytest.raises(hcvis.ResourceError) as info:
        hcvis.harmonic_field(cage, level=8)
    assert not called  # refused before the grid was labelled
    message = str(info.value)
    fits = int(message.split("use level ")[1].split()[0])
    assert "store" in message and "solver" in message
    assert _memory.plan_field(cage, fits, available=have).peak <= 0.9 * have
    assert _memory.plan_field(cage, fits + 1, available=have).peak > 0.9 * have


def test_the_estimate_counts_the_unknowns_before_labelling():
    from hcvis._engine import memory as _memory

    cage = dented_cube()
    plan = _memory.plan_field(cage, 5)
    field = hcvis.harmonic_field(cage, level=5)
    label = np.asarray(field.grid.point_data["label"])
    actual = int(np.count_nonzero(label != hcvis.LABEL_OUTSIDE))
    assert 0.9 * actual < plan.n_unknowns < 1.25 * actual
    assert plan.store >= field.store.nbytes * 0.9
    # a .vti output counts the whole grid array; .vtkhdf a slab
    assert _memory.plan_field(cage, 5, output="f.vti").write > 0
    big = _memory.plan_field(icosphere(2), 8, output="f.vti")
    assert big.write > _memory.plan_field(icosphere(2), 8, output="f.vtkhdf").write


def test_mean_value_fields_are_checked_against_the_memory_available(monkeypatch):
    from hcvis._engine import memory as _memory
    from hcvis.mean_value import mean_value_field

    monkeypatch.setattr(_memory, "available_bytes", lambda: 20_000_000)
    with pytest.raises(hcvis.ResourceError, match="use level"):
        mean_value_field(icosphere(1), level=6)
    mean_value_field(icosphere(1), level=3)


def _limited(code: str, address_space: int) -> subprocess.CompletedProcess:
    """Run ``code`` in a child whose address space is its start size + ``address_space``."""
    wrapper = (
        "import resource, sys\n"
        "size = int([l.split()[1] for l in open('/proc/self/status') if l.startswith('VmSize:')][0]) * 1024\n"
        f"import hcvis, numpy, scipy.sparse, pyvista\n"
        "size = int([l.split()[1] for l in open('/proc/self/status') if l.startswith('VmSize:')][0]) * 1024\n"
        f"resource.setrlimit(resource.RLIMIT_AS, (size + {address_space}, resource.RLIM_INFINITY))\n"
        + code
    )
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-c", wrapper], capture_output=True, text=True,
                          cwd=ROOT, timeout=300, env=env)


def test_an_address_space_limit_refuses_a_level_before_it_starts():
    out = _limited(
        "import pyvista as pv\n"
        "s = pv.Icosphere(nsub=2)\n"
        "cage = hcvis.Cage(s.points, s.regular_faces)\n"
        "try:\n"
        "    hcvis.harmonic_field(cage, level=7)\n"
        "except hcvis.ResourceError as e:\n"
        "    print('refused:', e)\n",
        400_000_000,
    )
    assert out.returncode == 0, out.stderr
    assert "refused: level 7 needs about" in out.stdout
    assert "use level" in out.stdout and "MemoryError" not in out.stderr


def test_the_command_line_refuses_a_level_that_cannot_fit_with_exit_status_2(tmp_path):
    s = pv.Icosphere(nsub=2)
    s.save(tmp_path / "ball.vtp")
    out = _limited(
        "from hcvis.cli import main\n"
        f"sys.exit(main(['compute', {str(tmp_path / 'ball.vtp')!r}, '--level', '8', "
        f"'-o', {str(tmp_path / 'f.vtkhdf')!r}]))\n",
        400_000_000,
    )
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "level 8 needs about" in lines[0] and "use level" in lines[0]
    assert not (tmp_path / "f.vtkhdf").exists()


# -- files --------------------------------------------------------------------------
def test_a_vtkhdf_field_round_trips_exactly_and_opens_in_vtk(tmp_path, dented_fields):
    field, _ = dented_fields
    path = tmp_path / "f.vtkhdf"
    field.save(path)
    loaded = hcvis.HarmonicField.load(path)
    assert loaded.cage == field.cage and loaded.level == field.level
    assert loaded.store.dtype == np.float32
    np.testing.assert_array_equal(loaded.store.node_ids, field.store.node_ids)
    np.testing.assert_array_equal(loaded.store.values, field.store.values)
    pts = np.r_[inside_points(field.cage, 200), near_cage(field.cage, field.spacing, 100)]
    np.testing.assert_array_equal(loaded.weights(pts), field.weights(pts))
    # VTK's own reader (what ParaView uses) sees the image and its arrays
    image = pv.read(str(path))
    assert isinstance(image, pv.ImageData)
    assert tuple(image.dimensions) == tuple(field.grid.dimensions)
    np.testing.assert_allclose(image.origin, field.grid.origin)
    np.testing.assert_array_equal(image.point_data["label"], field.grid.point_data["label"])
    coords = np.asarray(image.point_data["coordinates"])
    assert coords.shape == (field.store.n_points, field.n_vertices)
    ids = field.store.node_ids
    np.testing.assert_array_equal(coords[ids], field.store.values)
    outside = np.ones(field.store.n_points, bool)
    outside[ids] = False
    assert np.isnan(coords[outside]).all()


def test_a_large_field_saved_as_vti_is_a_float32_image_that_loads_back(tmp_path, dented_fields):
    field, _ = dented_fields
    field.save(tmp_path / "f.vti")
    loaded = hcvis.CoordinateField.load(tmp_path / "f.vti")
    np.testing.assert_array_equal(loaded.store.values, field.store.values)
    assert pv.read(str(tmp_path / "f.vti")).point_data["coordinates"].dtype == np.float32


def test_hostile_vtkhdf_files_are_refused(tmp_path, dented_fields):
    import h5py

    field, _ = dented_fields
    good = tmp_path / "good.vtkhdf"
    field.save(good)
    raw = good.read_bytes()
    (tmp_path / "cut.vtkhdf").write_bytes(raw[: len(raw) // 3])
    (tmp_path / "junk.vtkhdf").write_bytes(b"not hdf5 at all" * 10)
    for name in ("cut.vtkhdf", "junk.vtkhdf"):
        with pytest.raises(hcvis.FileFormatError):
            hcvis.HarmonicField.load(tmp_path / name)
    # a grid that does not match its cage and level
    other = tmp_path / "level.vtkhdf"
    other.write_bytes(raw)
    with h5py.File(other, "r+") as fh:
        fh["hcvis"].attrs["level"] = 6
    with pytest.raises(hcvis.FileFormatError, match="but a level-6 field of its cage has"):
        hcvis.HarmonicField.load(other)
    # an extent that claims far more nodes than the arrays hold
    huge = tmp_path / "extent.vtkhdf"
    huge.write_bytes(raw)
    with h5py.File(huge, "r+") as fh:
        fh["VTKHDF"].attrs["WholeExtent"] = np.array([0, 99999, 0, 99999, 0, 99999])
    with pytest.raises(hcvis.FileFormatError):
        hcvis.HarmonicField.load(huge)


def test_compute_deform_and_render_work_from_a_vtkhdf_file(tmp_path):
    from hcvis.cli import main

    s = pv.Icosphere(nsub=1)
    s.save(tmp_path / "ball.vtp")
    mesh = pv.Sphere(radius=0.6, theta_resolution=12, phi_resolution=12)
    mesh.save(tmp_path / "mesh.vtp")
    np.savetxt(tmp_path / "moved.csv", np.asarray(s.points) * [1.4, 1, 1], delimiter=",")
    assert main(["compute", str(tmp_path / "ball.vtp"), "--level", "4", "-q",
                 "-o", str(tmp_path / "f.vtkhdf")]) == 0
    assert main(["deform", str(tmp_path / "ball.vtp"), str(tmp_path / "mesh.vtp"),
                 "--moved", str(tmp_path / "moved.csv"), "--field", str(tmp_path / "f.vtkhdf"),
                 "-q", "-o", str(tmp_path / "out.vtp")]) == 0
    out = pv.read(str(tmp_path / "out.vtp"))
    np.testing.assert_allclose(out.points, np.asarray(mesh.points) * [1.4, 1, 1], atol=1e-9)
    env = dict(os.environ, VTK_DEFAULT_OPENGL_WINDOW="vtkEGLRenderWindow")
    env.pop("DISPLAY", None)
    done = subprocess.run([sys.executable, "-m", "hcvis", "render", str(tmp_path / "f.vtkhdf"),
                           "-q", "-o", str(tmp_path / "f.png")],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "f.png").stat().st_size > 1000
