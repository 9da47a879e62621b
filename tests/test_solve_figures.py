"""The diagnostics report the solve, not the correction (issue 19, item 1).

The store's row correction (``NodeStore.finish``) makes partition of unity and linear
reproduction hold to rounding whatever the solve wrote, so ``diagnostics()`` also reports
the rows as the solve wrote them (``raw_*``), the largest change the correction made
(``correction``) and the solve's largest relative residual (``residual``). These tests
plant a bad solve (noise of 1e-4 in two columns of the 2D solve's output) and check that
every one of those figures shows it, in memory, in saved files, on the command line.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

import hcvis
from hcvis._engine import solvers
from hcvis.field import CORRECTION_BOUNDS

from shapes import icosphere, star

NOISE = 1e-4
DATA = os.path.join(os.path.dirname(__file__), "..", "data")


def plant_noise(monkeypatch, amount: float) -> None:
    """The 2D solve's output with uniform noise of +-``amount`` in columns 1 and 2."""
    solve = solvers.solve_spd

    def noisy(A, B, **kw):
        X = solve(A, B, **kw)
        X[:, 1:3] += np.random.default_rng(7).uniform(-amount, amount, (len(X), 2))
        return X

    monkeypatch.setattr(solvers, "solve_spd", noisy)


@pytest.fixture
def noisy_solve(monkeypatch):
    """Noise of 1e-4 (the issue's case)."""
    plant_noise(monkeypatch, NOISE)


@pytest.fixture
def slightly_noisy_solve(monkeypatch):
    """Noise of 2e-7: a .vti loader refuses rows off partition of unity by 1e-6 (VALUE_TOLERANCE),
    this stays below it and above the float64 bound."""
    plant_noise(monkeypatch, 2e-7)


def rectangle():
    return hcvis.Cage([[0.05, 0.1], [1.05, 0.1], [1.05, 0.8], [0.05, 0.8]])


def test_a_noisy_2d_solve_shows_in_every_solve_figure(noisy_solve):
    field = hcvis.harmonic_field(rectangle(), level=6)
    d = field.diagnostics()
    # the corrected rows hide it (what the issue measured) ...
    assert d.partition_of_unity_error < 1e-13 and d.linear_reproduction_error < 1e-13
    # ... the solve's figures show it (the issue: at least 1e-5 each)
    assert d.raw_partition_of_unity_error >= 1e-5
    assert d.raw_linear_reproduction_error >= 1e-5
    assert d.correction >= 1e-5
    assert d.residual >= 1e-5
    assert d.correction_bound == CORRECTION_BOUNDS["float64"]
    assert d.warning is not None and "1e-09" in d.warning
    assert len(d.warning.splitlines()) == 1
    # the cheap form (the window's status) says the same
    s = field.solve_diagnostics()
    assert s.correction == d.correction and s.warning == d.warning and s.n_points == 0


@pytest.mark.parametrize("make_cage, level, precision", [
    (rectangle, 6, None), (lambda: hcvis.Cage(star()), 7, None),
    (icosphere, 4, None), (icosphere, 4, "float64"),
])
def test_a_sound_solve_stays_inside_the_bounds(make_cage, level, precision):
    field = hcvis.harmonic_field(make_cage(), level=level, precision=precision)
    d = field.diagnostics()
    tol = 1e-12 if field.store.dtype == np.float64 else 1e-6
    for value in (d.raw_partition_of_unity_error, d.raw_linear_reproduction_error,
                  d.correction, d.residual):
        assert 0 <= value < tol
    assert d.warning is None


def test_the_figures_measure_what_they_name():
    """Each figure recomputed here from the raw stored rows and the corrected ones."""
    field = hcvis.harmonic_field(rectangle(), level=5)
    store = field.store
    noise = np.random.default_rng(3).uniform(0, 1e-3, store.values.shape)
    store.values += noise  # a worse solve, then the correction again
    raw = store.values.copy()
    store.finish()
    pos = store.positions(store.node_ids)
    corrected = store.dense()[store.node_ids]
    f = store.figures
    assert f.raw_partition_of_unity_error == pytest.approx(np.abs(raw.sum(1) - 1).max(), rel=1e-9)
    assert f.raw_linear_reproduction_error == pytest.approx(
        np.abs(raw @ store.cage_vertices - pos).max(), rel=1e-9)
    assert f.correction == pytest.approx(np.abs(corrected - raw).max(), rel=1e-9)
    assert f.correction > 1e-4


@pytest.mark.parametrize("ext", [".vti", ".vtkhdf"])
def test_saved_fields_keep_the_solve_figures(slightly_noisy_solve, tmp_path, ext):
    field = hcvis.harmonic_field(rectangle(), level=5)
    before = field.diagnostics()
    path = str(tmp_path / f"f{ext}")
    field.save(path)
    after = hcvis.CoordinateField.load(path).diagnostics()
    for name in ("raw_partition_of_unity_error", "raw_linear_reproduction_error",
                 "correction", "residual"):
        assert getattr(after, name) == getattr(before, name), name
    assert after.correction >= 1e-8 and after.warning is not None
    assert after.warning == before.warning


def test_a_mean_value_field_has_no_solve_figures():
    field = hcvis.coordinate_field(rectangle(), family="mean-value", level=4)
    d = field.diagnostics()
    assert math.isnan(d.correction) and math.isnan(d.residual) and d.warning is None


def test_compute_and_info_print_the_figures_and_the_warning(slightly_noisy_solve, run_cli,
                                                           tmp_path):
    path = str(tmp_path / "noisy.vti")
    status, out, err = run_cli("compute", os.path.join(DATA, "simple_cage.csv"),
                               "--level", "5", "-o", path)
    assert status == 0, err
    assert "before correction: partition of unity error" in out and "residual" in out
    assert len(err.strip().splitlines()) == 1 and "above the bound 1e-09" in err
    status, out, err = run_cli("info", path)
    assert status == 0, err
    lines = dict(line.split(":", 1) for line in out.splitlines()[1:] if ":" in line)
    lines = {k.strip(): v.strip() for k, v in lines.items()}
    assert float(lines["raw partition of unity error"]) >= 1e-8
    assert float(lines["solve residual"]) >= 1e-8
    assert lines["correction"].endswith("(bound 1e-09)")
    assert "above the bound" in lines["warning"]


def test_info_of_a_sound_field_has_no_warning(run_cli, tmp_path):
    path = str(tmp_path / "sound.vti")
    hcvis.harmonic_field(rectangle(), level=5).save(path)
    status, out, err = run_cli("info", path)
    assert status == 0, err
    assert "raw partition of unity error" in out and "warning" not in out


def test_the_window_summary_shows_the_correction_and_the_warning(monkeypatch):
    from types import SimpleNamespace

    from hcvis.window.status import field_summary

    cage = rectangle()
    sound = hcvis.harmonic_field(cage, level=5)
    model = SimpleNamespace(cage=cage, mesh_dim=2, field=sound, field_stale=False,
                            family="harmonic", level=5, view=SimpleNamespace(selected_vertex=0))
    text = field_summary(model, drawing_problem=None, computing_level=None)
    assert "correction" in text and "residual" in text and "not to be trusted" not in text
    plant_noise(monkeypatch, NOISE)
    model.field = hcvis.harmonic_field(cage, level=5)
    text = field_summary(model, drawing_problem=None, computing_level=None)
    assert "above its bound 1e-09: the solve is not to be trusted" in text


def test_a_float32_vti_of_a_multigrid_sized_error_loads(tmp_path):
    """A level-7 float32 field (the multigrid's) saved as .vti was refused by its own
    loader: its raw rows are off partition of unity by 8e-5 (docs/3d.md) and the .vti
    check asked for 1e-6. Here a level-4 float32 store gets such an error in two columns."""
    field = hcvis.harmonic_field(icosphere(), level=4)
    store = field.store
    store.values[:, 1:3] += np.random.default_rng(5).uniform(0, 5e-5, (store.n_stored, 2))
    store.finish()
    assert 2e-5 <= store.figures.raw_partition_of_unity_error <= 1e-4
    path = str(tmp_path / "f32.vti")
    field.save(path)
    loaded = hcvis.CoordinateField.load(path)
    assert loaded.store.dtype == np.float32
    assert loaded.diagnostics().partition_of_unity_error < 1e-12
