"""Switching the handles on, off or rebuilding them renders the view once, not once per
handle (issue 20 item 6: a 110-vertex cage on a 26k-point mesh froze the window for
40 s on every cage change -- open, undo, redo -- and on closing)."""

from __future__ import annotations

import numpy as np

import hcvis
from hcvis.interaction.handles import HandleSet
from hcvis.model import Model


def _polygon(n: int, radius: float = 1.0) -> hcvis.Cage:
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return hcvis.Cage(np.c_[radius * np.cos(t), radius * np.sin(t)])


def test_a_cage_change_and_closing_do_not_render_once_per_handle(plotter):
    model = Model(_polygon(40), level=3)
    handles = HandleSet(plotter, model)
    plotter.show(auto_close=False)
    renders = []
    window = plotter.render_window
    tag = window.AddObserver("StartEvent", lambda *_: renders.append(1))
    model.set_cage(_polygon(40, radius=1.2))  # every handle is rebuilt
    handles.set_enabled(False)
    handles.set_enabled(True)
    model.undo()
    handles.close()
    window.RemoveObserver(tag)
    assert len(renders) < 10, len(renders)  # 160 (one per widget switched) before
