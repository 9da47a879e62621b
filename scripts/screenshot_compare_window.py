"""Picture of the window's side-by-side view (View > Compare families side by side).

Run:  xvfb-run -a -s "-screen 0 1600x1200x24" python scripts/screenshot_compare_window.py \
          docs/images/window_compare.png

The horseshoe example at level 7, its sample pose, vertex 13 selected.
"""

import os
import sys

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtWidgets  # noqa: E402

import hcvis.examples  # noqa: E402
from hcvis.window.main import MainWindow  # noqa: E402
from hcvis.model import Model  # noqa: E402

app = QtWidgets.QApplication([])
example = hcvis.examples.load("horseshoe")
model = Model(example.cage, example.mesh, level=7)
model.compute()
model.dirty = False
window = MainWindow(model)
window.resize(900, 700)
window.show()
model.select_vertex(13)
model.set_moved(example.moved_vertices)
side_by_side = window.open_comparison()
side_by_side.resize(1400, 640)
for _ in range(20):
    app.processEvents()
side_by_side.plotter.ren_win.Render()
app.processEvents()
side_by_side.grab().save(sys.argv[1])
print(f"saved {sys.argv[1]}: mean value coordinate < 0 on "
      f"{100 * side_by_side.comparison.negative_fraction():.0f}% of the cage")
window.confirm_close = False
window.close()
