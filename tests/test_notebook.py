"""hcvis in notebooks: pyvista's ``.plot()`` convention, rich representations,
``coordinate_grid``, and examples/explore.py run as a notebook (nbclient, static backend).
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

import hcvis
from hcvis import examples

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def figure():
    example = examples.load("figure")
    field = hcvis.harmonic_field(example.cage, level=6)
    return example, field


def test_field_plot_draws_what_hcvis_render_draws(tmp_path, figure):
    from hcvis.model import Model
    from hcvis.scene import render_png

    example, field = figure
    model = Model(example.cage, level=field.level)
    model.set_field(field)
    model.select_vertex(3)
    render_png(model, tmp_path / "render.png", size=(640, 480))
    shown = field.plot(vertex=3, off_screen=True, window_size=(640, 480),
                       screenshot=str(tmp_path / "plot.png"), return_img=True)
    from PIL import Image

    rendered = np.asarray(Image.open(tmp_path / "render.png").convert("RGB")).astype(int)
    assert shown.shape == rendered.shape
    assert np.abs(shown.astype(int) - rendered).max() <= 2
    # and it shows the coordinate: viridis' bright end near vertex 3, not a blank image
    assert len(np.unique(shown.reshape(-1, 3), axis=0)) > 50


def test_plot_on_a_plotter_given_returns_it_unshown(make_plotter, figure):
    example, field = figure
    pl = make_plotter(window_size=(300, 200))
    assert example.cage.plot(mesh=example.mesh, plotter=pl) is pl
    assert pl.renderer.actors  # the cage, its vertices, the mesh
    pl2 = make_plotter(window_size=(300, 200))
    deformer = hcvis.Deformer(field, example.mesh)
    assert deformer.plot(example.moved_vertices, vertex=10, plotter=pl2) is pl2
    posed = deformer.deform(example.moved_vertices)
    # the mesh drawn is the posed mesh (the painter's mesh dataset holds its points)
    drawn = [a.GetMapper().GetInput() for a in pl2.renderer.actors.values()
             if a.GetMapper() is not None and a.GetMapper().GetInput() is not None
             and a.GetMapper().GetInput().GetNumberOfPoints() == len(posed)]
    assert drawn and any(
        np.allclose(np.asarray(pv_points(d))[:, :2], posed, atol=1e-9) for d in drawn
    )


def pv_points(dataset):
    import pyvista as pv

    return pv.wrap(dataset).points


def test_plot_refuses_an_unknown_option_in_one_line(figure):
    _, field = figure
    with pytest.raises(hcvis.HcvisInputError, match="unknown plot option.*colour"):
        field.plot(vertex=1, colour="red", off_screen=True)
    with pytest.raises(hcvis.HcvisInputError, match="does not exist"):
        field.plot(vertex=99, off_screen=True, show=False)


def test_coordinate_grid_is_that_coordinate_as_active_scalars(figure):
    _, field = figure
    grid = field.coordinate_grid(5)
    assert grid.active_scalars_name == "coordinate 5"
    np.testing.assert_array_equal(grid.active_scalars, field.coordinate(5))
    assert tuple(grid.dimensions) == tuple(field.grid.dimensions)
    inside = ~np.isnan(grid.active_scalars)
    assert inside.sum() > 100
    assert np.nanmin(grid.active_scalars) >= -1e-9 and np.nanmax(grid.active_scalars) <= 1 + 1e-9
    # the coordinate peaks at its vertex
    peak = grid.points[np.nanargmax(grid.active_scalars)][:2]
    assert np.linalg.norm(peak - field.cage.vertices[5]) < 2 * field.spacing
    assert grid.contour([0.5]).n_points > 0  # plain pyvista works on it
    # 3D too: a box's coordinates are trilinear
    box = hcvis.Cage(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
        [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
         [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]],
    )
    field3 = hcvis.harmonic_field(box, level=3)
    grid3 = field3.coordinate_grid(6)
    node = np.nanargmax(grid3.active_scalars)
    np.testing.assert_allclose(grid3.points[node], [1, 1, 1], atol=1e-9)


def test_reprs_say_what_the_object_is(figure):
    example, field = figure
    cage_text = repr(example.cage)
    assert cage_text.startswith("Cage(2D polygon, 34 vertices, bounds (")
    html = example.cage._repr_html_()
    for piece in ("hcvis.Cage", "dimension", "2D", "vertices", "34", "closed polygon", "bounds"):
        assert piece in html
    text = repr(field)
    assert text.startswith("HarmonicField(harmonic, 2D, 34 vertices, level 6, grid ")
    nx, ny = (int(d) for d in field.grid.dimensions[:2])
    assert f"grid {nx} x {ny}," in text and ("KiB" in text or "MiB" in text)
    html = field._repr_html_()
    d = field.diagnostics()
    for piece in ("hcvis.HarmonicField", "family", "harmonic", "level", "grid", "memory",
                  f"{d.partition_of_unity_error:.2e}", "inside nodes"):
        assert piece in html
    # a mesh with 3 points outside the cage: the deformer says so
    points = np.vstack([np.asarray(example.mesh.points)[:, :2], [[5, 5], [6, 5], [-7, 0]]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        deformer = hcvis.Deformer(field, points)
    assert repr(deformer).startswith(
        f"Deformer({len(points)} points bound to 34 vertices, 3 outside, harmonic level 6, ")
    html = deformer._repr_html_()
    assert "bound points" in html and f">{len(points)}<" in html and ">3 (stay put" in html


def test_a_large_field_does_not_read_its_diagnostics_for_a_repr(figure, monkeypatch):
    _, field = figure
    monkeypatch.setattr(type(field), "REPR_DIAGNOSTICS_MAX_VALUES", 10)
    monkeypatch.setattr(type(field), "diagnostics", lambda self: pytest.fail("read"))
    assert "field.diagnostics() reads them" in field._repr_html_()


def test_reprs_and_numerics_load_no_plotting():
    code = (
        "import sys, hcvis\n"
        "f = hcvis.harmonic_field([[0, 0], [1, 0], [0, 1]], level=4)\n"
        "d = hcvis.Deformer(f, [[0.2, 0.2]])\n"
        "text = repr(f) + f._repr_html_() + repr(d) + d._repr_html_() + f.cage._repr_html_()\n"
        "bad = [m for m in ('hcvis.plotting', 'hcvis.scene', 'hcvis.painters', 'matplotlib')\n"
        "       if m in sys.modules]\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                            cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.mark.slow
def test_the_explore_notebook_runs_with_the_static_backend(tmp_path, monkeypatch):
    jupytext = pytest.importorskip("jupytext")
    nbclient = pytest.importorskip("nbclient")
    # the kernel (a subprocess) renders as on a notebook server with no display: off screen
    # through EGL, not on the tests' virtual X server (whose GL contexts the window tests
    # use: after them a kernel on it failed with "Could not create shader object")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setenv("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    notebook = jupytext.read(os.path.join(ROOT, "examples", "explore.py"))
    client = nbclient.NotebookClient(
        notebook, kernel_name="python3", timeout=600,
        resources={"metadata": {"path": str(tmp_path)}},
    )
    client.execute()  # raises CellExecutionError if a cell raises
    outputs = [out for cell in notebook.cells if cell.cell_type == "code" for out in cell.outputs]
    errors = [out for out in outputs if out.output_type == "error"]
    assert not errors
    pictures = [out for out in outputs if "image/png" in out.get("data", {})]
    assert len(pictures) == 2  # field.plot and deformer.plot, as static pictures
    html = " ".join(out.get("data", {}).get("text/html", "") for out in outputs)
    for title in ("hcvis.Cage", "hcvis.HarmonicField", "hcvis.Deformer"):
        assert title in html
    text = " ".join(out.get("text", "") for out in outputs)
    assert "the most distorted triangle is" in text and "0.5 isoline has" in text
    import base64

    for index, picture in enumerate(pictures):
        (tmp_path / f"cell-picture-{index}.png").write_bytes(base64.b64decode(picture.data["image/png"]))
