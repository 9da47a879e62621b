"""The commands a user runs on a saved ``.vtkhdf`` field (``hcvis info``, ``hcvis gui``),
found by running them on a level-8 file (benchmarks/bench_level8_files.py); here at level 4."""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv

import hcvis
from hcvis.cli import main


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A level-4 icosphere field saved as .vtkhdf, and a mesh inside the cage."""
    folder = tmp_path_factory.mktemp("vtkhdf")
    sphere = pv.Icosphere(nsub=1)
    sphere.save(folder / "ball.vtp")
    pv.Sphere(radius=0.6, theta_resolution=10, phi_resolution=10).save(folder / "mesh.vtp")
    assert main(["compute", str(folder / "ball.vtp"), "--level", "4", "-q",
                 "-o", str(folder / "f.vtkhdf")]) == 0
    return folder


def test_info_describes_a_vtkhdf_field(saved, capsys):
    assert main(["info", str(saved / "f.vtkhdf")]) == 0
    out = capsys.readouterr().out
    field = hcvis.HarmonicField.load(saved / "f.vtkhdf")
    diag = field.diagnostics()
    lines = dict(line.strip().split(":", 1) for line in out.splitlines()[1:])
    assert lines["kind"].strip() == "field (harmonic coordinates)"
    assert lines["cage"].strip() == "3D, 42 vertices"
    assert lines["level"].strip() == "4"
    assert lines["partition of unity error"].strip() == f"{diag.partition_of_unity_error:.3e}"
    assert float(lines["partition of unity error"]) <= 1e-12


def test_the_window_opens_a_field_file_with_its_cage_and_computes_nothing(saved, monkeypatch):
    from hcvis.cli.gui_cmd import build_model
    from hcvis.errors import HcvisInputError

    calls = []
    monkeypatch.setattr(hcvis.field, "harmonic_field",
                        lambda *a, **k: calls.append(a) or pytest.fail("computed"))
    model, scene_path = build_model([str(saved / "f.vtkhdf"), str(saved / "mesh.vtp")])
    assert scene_path is None and not calls
    saved_field = hcvis.HarmonicField.load(saved / "f.vtkhdf")
    assert model.level == 4 and model.family == "harmonic"
    assert model.field is not None and not model.field_stale
    np.testing.assert_array_equal(model.cage.vertices, saved_field.cage.vertices)
    np.testing.assert_array_equal(model.field.store.values, saved_field.store.values)
    # the mesh is bound to the loaded field: a stretched cage stretches it (linear
    # reproduction, to the float32 store's corrected rows)
    assert model.deformer is not None
    model.set_moved(np.asarray(model.cage.vertices) * [1.4, 1, 1])
    np.testing.assert_allclose(model.deformed_points(), model.rest_points() * [1.4, 1, 1],
                               atol=1e-9)
    with pytest.raises(HcvisInputError, match="give no --level"):
        build_model([str(saved / "f.vtkhdf")], level=5)
    # the command line gives one line and exit status 2 for it
    assert main(["gui", str(saved / "f.vtkhdf"), "--level", "5"]) == 2
