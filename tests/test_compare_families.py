"""Families side by side beyond the first two: any two or three of harmonic, mean value
and Green, in 2D (negative regions outlined on the sides that go negative) and in 3D
(one camera, the same posed mesh), with a line per family under each side."""

from __future__ import annotations

import numpy as np
import pytest

import hcvis
import hcvis.io
from hcvis.cli import main
from hcvis.compare import NEGATIVE_COLOR, Comparison, check_families
from hcvis.distortion import angle_distortion, face_groups
from hcvis.model import Model

from test_compare import HORSESHOE, colour_pixels, line_mesh, read_png, snapshot

DATA = __import__("pathlib").Path(__file__).resolve().parents[1] / "data" / "3d"


def thirds(mask: np.ndarray) -> list[int]:
    width = mask.shape[1]
    return [int(mask[:, k * width // 3 : (k + 1) * width // 3].sum()) for k in range(3)]


@pytest.fixture(scope="module")
def character():
    cage = hcvis.io.read_cage(str(DATA / "character_cage.obj"))
    mesh = hcvis.io.read_mesh(str(DATA / "character_mesh.obj"))
    posed = hcvis.io.read_moved_cage(str(DATA / "character_posed_cage.obj"), cage)
    return cage, mesh, posed


def test_three_families_in_2d_outline_the_negative_sides_only(make_plotter):
    pl = make_plotter(shape=(1, 3), window_size=(1200, 400), border=False)
    model = Model(hcvis.Cage(HORSESHOE), level=5)
    model.select_vertex(3)
    comparison = Comparison(pl, model, families=("harmonic", "mean-value", "green"))
    comparison.compute()
    image = snapshot(comparison)
    pink = thirds(colour_pixels(image, NEGATIVE_COLOR))
    assert pink[0] == 0 and pink[1] > 0 and pink[2] > 0
    assert comparison.negative_fraction("green") > 0.1
    harmonic, green = comparison.summary("harmonic"), comparison.summary("green")
    assert harmonic["min"] >= -1e-12 and harmonic["negative_share"] == 0.0
    values = np.asarray(comparison.fields["green"].grid.point_data["coordinates"])
    values = values[~np.isnan(values[:, 0])]
    assert green["min"] == values.min() and green["max"] == values.max()
    assert green["negative_share"] == np.mean(values < -1e-6)


def test_the_sides_carry_the_mesh_by_their_own_family(make_plotter):
    pl = make_plotter(shape=(1, 3), window_size=(1200, 400), border=False)
    model = Model(hcvis.Cage(HORSESHOE), level=5)
    model.set_mesh(line_mesh())
    comparison = Comparison(pl, model, families="green,harmonic,mean-value")
    assert comparison.families == ("green", "harmonic", "mean-value")
    comparison.compute()
    moved = HORSESHOE.copy()
    moved[[2, 3], 0] += 1.0
    model.set_moved(moved)
    from hcvis.green import green_coordinates, green_deform

    rest = np.asarray(line_mesh().points)[:, :2]
    drawn = np.asarray(comparison.scenes["green"].painter.datasets["mesh"].points)[:, :2]
    phi, psi = green_coordinates(model.cage, rest)
    np.testing.assert_allclose(drawn, green_deform(model.cage, phi, psi, moved), atol=1e-12)


def test_3d_sides_share_one_camera_and_pose_the_mesh(make_plotter, character):
    cage, mesh, posed = character
    pl = make_plotter(shape=(1, 3), window_size=(900, 300), border=False)
    model = Model(cage, level=4)
    model.set_mesh(mesh)
    model.set_moved(posed)  # moved before the fields exist: each side poses on arrival
    model.select_vertex(114)
    comparison = Comparison(pl, model, families=("harmonic", "mean-value", "green"))
    comparison.compute()
    cameras = {id(renderer.camera) for renderer in pl.renderers}
    assert len(cameras) == 1
    groups = face_groups(mesh)[1]
    rest = np.asarray(mesh.points, dtype=np.float64)
    for family in comparison.families:
        side = comparison.models[family]
        drawn = np.asarray(comparison.scenes[family].painter.datasets["mesh"].points)
        np.testing.assert_allclose(drawn, side.deformer.deform(posed), atol=1e-12)
        assert np.abs(drawn - rest).max() > 0.1  # the arm is up
        expected = float(np.nanmax(angle_distortion(rest, drawn, groups)))
        assert comparison.summary(family)["max_angle_distortion"] == pytest.approx(expected)
    # Green coordinates keep the bent arm's shape better (measured: 16 deg against 34)
    assert (comparison.summary("green")["max_angle_distortion"]
            < comparison.summary("harmonic")["max_angle_distortion"])
    pl.camera.azimuth = 30.0  # one camera: turning it turns every side
    assert {tuple(r.camera.position) for r in pl.renderers} == {tuple(pl.camera.position)}


def test_3d_scene_poses_the_mesh_when_a_field_arrives_after_the_move(make_plotter, character):
    from hcvis.scene import Scene

    cage, mesh, posed = character
    pl = make_plotter()
    model = Model(cage, level=4, family="green")
    model.set_mesh(mesh)
    model.set_moved(posed)
    scene = Scene(pl, model)
    model.compute()
    drawn = np.asarray(scene.painter.datasets["mesh"].points)
    np.testing.assert_allclose(drawn, model.deformer.deform(posed), atol=1e-12)


@pytest.mark.parametrize(
    "families, message",
    [
        (("harmonic",), "two or three"),
        (("harmonic", "harmonic"), "each family once"),
        (("harmonic", "cubic"), "unknown coordinate family 'cubic'"),
        ("harmonic,mean-value,green,harmonic", "each family once"),
    ],
)
def test_bad_family_lists_are_refused_with_a_clear_message(families, message):
    with pytest.raises(hcvis.HcvisInputError, match=message):
        check_families(families)


def test_cli_compares_three_families_of_a_3d_character(tmp_path, capsys):
    out = tmp_path / "c.png"
    status = main(["compare", str(DATA / "character_cage.obj"), "--mesh",
                   str(DATA / "character_mesh.obj"), "--moved", str(DATA / "character_posed_cage.obj"),
                   "--vertex", "114", "--level", "4", "--families", "harmonic,mean-value,green",
                   "--size", "900x300", "-o", str(out)])
    assert status == 0
    text = capsys.readouterr().out
    for title in ("harmonic coordinates:", "mean value coordinates:", "Green coordinates:"):
        assert title in text
    assert "largest angle distortion" in text
    assert read_png(out).shape[:2] == (300, 900)


def test_cli_refuses_one_family(tmp_path, capsys):
    out = tmp_path / "c.png"
    status = main(["compare", "horseshoe", "--families", "green", "-o", str(out)])
    assert status == 2
    err = capsys.readouterr().err
    assert "two or three" in err and err.count("\n") == 1
    assert not out.exists()


def test_a_green_field_is_carried_with_its_face_terms(make_plotter):
    """The field's surface (deform_field) follows the moved cage as Green coordinates
    move points: vertex and face terms, not the vertex coordinates alone."""
    from hcvis.green import GreenBinding
    from hcvis.scene import Scene

    model = Model(hcvis.Cage(HORSESHOE), level=5, family="green")
    scene = Scene(make_plotter(), model)
    model.compute()
    model.set_view(deform_field=True)
    rest = np.array(scene.painter.datasets["field"].points[:, :2])
    moved = HORSESHOE.copy()
    moved[[2, 3], 0] += 1.0
    model.set_moved(moved)
    drawn = np.asarray(scene.painter.datasets["field"].points)[:, :2]
    expected = GreenBinding.at(model.cage, rest).place(moved)
    np.testing.assert_allclose(drawn, expected, atol=1e-12)
    phi = model.field.weights(rest)
    inside = ~np.isnan(phi[:, 0])
    assert np.abs(drawn[inside] - phi[inside] @ moved).max() > 1e-2  # not phi alone
