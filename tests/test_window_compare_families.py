"""View > Compare all three families (pytest-qt under Xvfb): a 3D character in three
linked views that follow the main window's model."""

from __future__ import annotations

import os

import numpy as np
import pytest

from character import character_cage, character_mesh, hand_vertex, raised_arm
from hcvis.model import Model

pytestmark = pytest.mark.gui
os.environ.setdefault("QT_API", "pyqt6")


@pytest.fixture
def window(qtbot):
    from hcvis.window.main import MainWindow

    model = Model(character_cage(), level=4)
    model.set_mesh(character_mesh())
    model.compute()
    model.select_vertex(hand_vertex(model.cage))
    model.dirty = False
    win = MainWindow(model)

    def before_close(w):
        w.confirm_close = False

    qtbot.addWidget(win, before_close_func=before_close)
    win.resize(800, 600)
    win.show()
    qtbot.waitExposed(win)
    yield win
    win.shutdown()


def test_three_families_of_a_3d_cage_follow_the_main_window(window, qtbot):
    model = window.model
    window.actions_by_name["compare_three"].trigger()
    side_by_side = window.comparison_window
    assert side_by_side is not None and side_by_side.families == ("harmonic", "mean-value", "green")
    qtbot.waitExposed(side_by_side)
    comparison = side_by_side.comparison
    assert comparison.fields["harmonic"] is model.field  # the main window's field is reused
    assert len({id(r.camera) for r in side_by_side.plotter.renderers}) == 1  # one camera
    # the main window raises the arm: every side poses the mesh with its own family
    model.set_moved(raised_arm(model.cage))
    rest = np.asarray(model.mesh.points)
    for family, side in comparison.models.items():
        drawn = np.asarray(comparison.scenes[family].painter.datasets["mesh"].points)
        np.testing.assert_allclose(drawn, side.deformer.deform(model.moved_vertices), atol=1e-9)
        assert np.abs(drawn - rest).max() > 0.05
        line = comparison.actors[f"stats-{family}"].GetText(4)
        assert line.startswith("min ") and "angles change by up to" in line
    # another choice of families: the window is replaced
    window.actions_by_name["compare_green"].trigger()
    assert side_by_side.closed
    assert window.comparison_window.families == ("harmonic", "green")
    window.comparison_window.close()
