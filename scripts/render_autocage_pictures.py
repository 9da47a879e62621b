#!/usr/bin/env python
"""Render the README's pictures of automatic cages (docs/images/autocage_*.png).

* ``autocage_2d.png``: the figure and the horseshoe, before (mesh) and after (the cage
  ``hcvis cage`` makes, 40 and 30 vertices);
* ``autocage_character.png``: the character of ``scripts/make_character.py`` alone and
  inside its 200-vertex cage;
* ``autocage_hand.png``: one cage vertex at the right hand's tip dragged up by 0.3: the
  hand follows, the body and the other hand stay;
* ``autocage_dialog.png`` (only with ``--dialog``, under a display): the window's
  Cage > Make cage around mesh... dialog on the character.

Usage::

    VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow python scripts/render_autocage_pictures.py
    DISPLAY=:97 QT_QPA_PLATFORM=xcb python scripts/render_autocage_pictures.py --dialog
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "scripts"))
IMAGES = os.path.join(ROOT, "docs", "images")


def _surface(cage):
    import pyvista as pv

    faces = np.column_stack([np.full(len(cage.faces), 3), cage.faces]).ravel()
    return pv.PolyData(np.asarray(cage.vertices), faces=faces)


def two_d() -> None:
    import pyvista as pv

    import hcvis
    from hcvis.io import polygon_mesh

    pl = pv.Plotter(off_screen=True, shape=(1, 4), window_size=(1800, 500), border=False)
    for k, (name, n) in enumerate((("figure", 40), ("horseshoe", 30))):
        mesh = pv.read(os.path.join(ROOT, "data", f"{name}_mesh.vtp"))
        cage = hcvis.make_cage(mesh, n_vertices=n)
        for j, with_cage in enumerate((False, True)):
            pl.subplot(0, 2 * k + j)
            pl.add_mesh(mesh, color="lightgray", show_edges=True, edge_color="gray")
            if with_cage:
                pl.add_mesh(polygon_mesh(cage.vertices), color="red", line_width=3)
                pl.add_points(np.column_stack([cage.vertices, np.zeros(cage.n_vertices)]),
                              color="navy", point_size=9, render_points_as_spheres=True)
                pl.add_text(f"hcvis cage: {cage.n_vertices} vertices", font_size=10, color="black")
            else:
                pl.add_text(f"{name} mesh", font_size=10, color="black")
            pl.view_xy()
            pl.camera.zoom(1.1)
    pl.screenshot(os.path.join(IMAGES, "autocage_2d.png"))
    pl.close()


def three_d() -> None:
    import pyvista as pv

    import hcvis
    from make_character import LEFT_HAND, RIGHT_HAND

    mesh = pv.read(os.path.join(ROOT, "data", "3d", "limbs_character.obj"))
    cage = hcvis.make_cage(mesh, n_vertices=200)
    quality = hcvis.cage_quality(cage, mesh)
    print("character:", quality.summary())
    camera = [(1.6, 2.2, 5.5), (0.0, 1.0, 0.0), (0.0, 1.0, 0.0)]
    pl = pv.Plotter(off_screen=True, shape=(1, 2), window_size=(1600, 700), border=False)
    pl.subplot(0, 0)
    pl.add_mesh(mesh, color="tan", smooth_shading=True)
    pl.add_text(f"limbs_character.obj: {mesh.n_points} vertices", font_size=11, color="black")
    pl.camera_position = camera
    pl.subplot(0, 1)
    pl.add_mesh(mesh, color="tan", smooth_shading=True)
    pl.add_mesh(_surface(cage), color="red", style="wireframe", line_width=1.5)
    pl.add_text(f"hcvis cage --vertices 200: {cage.n_vertices} vertices, "
                f"smallest angle {quality.min_angle:.0f} deg", font_size=11, color="black")
    pl.camera_position = camera
    pl.screenshot(os.path.join(IMAGES, "autocage_character.png"))
    pl.close()

    points = np.asarray(mesh.points, dtype=float)
    field = hcvis.harmonic_field(cage, level=6)
    deformer = hcvis.Deformer(field, points)
    tip = int(np.argmax(cage.vertices[:, 0]))
    moved = np.array(cage.vertices)
    moved[tip, 1] += 0.3
    posed = mesh.copy()
    posed.points = deformer.deform(moved)
    displacement = np.linalg.norm(posed.points - points, axis=1)
    hand = np.linalg.norm(points - RIGHT_HAND, axis=1) < 0.1
    other = np.linalg.norm(points - LEFT_HAND, axis=1) < 0.1
    body = np.abs(points[:, 0]) < 0.3
    print(f"hand drag 0.3: hand mean {displacement[hand].mean():.4f} max {displacement[hand].max():.4f}; "
          f"body max {displacement[body].max():.2e}; other hand max {displacement[other].max():.2e}")
    posed["displacement"] = displacement
    pl = pv.Plotter(off_screen=True, window_size=(1200, 700))
    pl.add_mesh(posed, scalars="displacement", cmap="viridis", smooth_shading=True)
    moved_cage = _surface(cage)
    moved_cage.points = moved
    pl.add_mesh(moved_cage, color="red", style="wireframe", line_width=1.0, opacity=0.5)
    pl.add_points(moved[tip][None], color="red", point_size=16, render_points_as_spheres=True)
    pl.camera_position = [(3.0, 1.7, 3.4), (0.6, 1.0, 0.0), (0.0, 1.0, 0.0)]
    pl.add_text("one cage vertex at the right hand dragged up 0.3", font_size=11, color="black",
                position="lower_left")
    pl.screenshot(os.path.join(IMAGES, "autocage_hand.png"))
    pl.close()


def dialog() -> None:
    os.environ.setdefault("QT_API", "pyqt6")
    import pyvista as pv
    from qtpy import QtWidgets

    from hcvis.window.main import MainWindow
    from hcvis.model import Model

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication([])
    mesh = pv.read(os.path.join(ROOT, "data", "3d", "limbs_character.obj"))
    window = MainWindow(Model(None, mesh, level=5))
    window.resize(900, 700)
    window.show()
    window.ask_make_cage()
    box = window.cage_dialog
    box.set_vertices(150)
    box.wait()
    box.plotter.camera_position = [(1.6, 2.2, 5.5), (0.0, 1.0, 0.0), (0.0, 1.0, 0.0)]
    box.plotter.render()
    for _ in range(10):
        app.processEvents()
    box.grab().save(os.path.join(IMAGES, "autocage_dialog.png"))
    box.reject()
    window.confirm_close = False
    window.close()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dialog", action="store_true", help="only the dialog (needs a display)")
    args = parser.parse_args()
    if args.dialog:
        dialog()
    else:
        two_d()
        three_d()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
