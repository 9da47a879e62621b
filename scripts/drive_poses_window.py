"""The window with its Poses panel, for driving with real X events (scripts/drive_poses_window.sh).

Run under an X server (Xvfb): opens the window on the built-in figure (level 6), writes
where the panel's controls and the right hand's cage handle are on the screen to
``FOLDER/geometry.json``, then saves a screenshot of the window to ``FOLDER/NAME.png``
whenever a file ``FOLDER/NAME.request`` appears, and the model's poses and moved cage to
``FOLDER/NAME.json`` beside it. Ends when ``FOLDER/quit.request`` appears.

    python scripts/drive_poses_window.py FOLDER
"""

import json
import os
import sys

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtWidgets  # noqa: E402

import numpy as np  # noqa: E402

import hcvis.examples  # noqa: E402
from hcvis.model import Model  # noqa: E402
from hcvis.window.main import MainWindow  # noqa: E402

folder = sys.argv[1]
app = QtWidgets.QApplication([])
example = hcvis.examples.load("figure")
model = Model(example.cage, example.mesh, level=6)
model.compute()
model.dirty = False
window = MainWindow(model)
window.confirm_close = False
window.setGeometry(0, 0, 1500, 950)
window.show()
for _ in range(30):
    app.processEvents()
window.plotter.render()
app.processEvents()

hand = int(np.argmax(example.cage.vertices[:, 0]))  # the right hand's tip


def centre(widget):
    point = widget.mapToGlobal(widget.rect().center())
    return [point.x(), point.y()]


def handle_on_screen(vertex):
    renderer = window.plotter.renderer
    x, y = model.current_vertices[vertex]
    renderer.SetWorldPoint(float(x), float(y), 0.0, 1.0)
    renderer.WorldToDisplay()
    dx, dy, _ = renderer.GetDisplayPoint()
    widget = window.plotter
    ratio = widget.devicePixelRatioF()
    local = QtCore.QPoint(int(dx / ratio), int(widget.height() - dy / ratio))
    point = widget.mapToGlobal(local)
    return [point.x(), point.y()]


panel = window.poses
slider = panel.slider
left = slider.mapToGlobal(QtCore.QPoint(6, slider.height() // 2))
right = slider.mapToGlobal(QtCore.QPoint(slider.width() - 6, slider.height() // 2))
geometry = {
    "plotter": centre(window.plotter),
    "keep": centre(panel.keep_button),
    "go": centre(panel.go_button),
    "delete": centre(panel.delete_button),
    "play": centre(panel.play_button),
    "slider_left": [left.x(), left.y()],
    "slider_right": [right.x(), right.y()],
    "list_row_0": [panel.list.mapToGlobal(QtCore.QPoint(40, 10)).x(),
                   panel.list.mapToGlobal(QtCore.QPoint(40, 10)).y()],
    "hand": handle_on_screen(hand),
    "hand_vertex": hand,
}
with open(os.path.join(folder, "geometry.json"), "w") as f:
    json.dump(geometry, f)


def poll():
    for name in sorted(os.listdir(folder)):
        if not name.endswith(".request"):
            continue
        os.unlink(os.path.join(folder, name))
        stem = name[:-len(".request")]
        if stem == "quit":
            window.close()
            app.quit()
            return
        window.plotter.render()
        app.processEvents()
        window.grab().save(os.path.join(folder, stem + ".png"))
        state = {
            "poses": [(p.name, p.time) for p in model.poses],
            "rows": [panel.list.item(k).text() for k in range(panel.list.count())],
            "hand": None if model.moved_vertices is None else model.moved_vertices[hand].tolist(),
            "rest_hand": example.cage.vertices[hand].tolist(),
            "can_undo": model.can_undo,
            "last_error": getattr(window, "last_error", None),
        }
        with open(os.path.join(folder, stem + ".json"), "w") as f:
            json.dump(state, f)


timer = QtCore.QTimer()
timer.timeout.connect(poll)
timer.start(100)
app.exec()
