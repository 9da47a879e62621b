"""Cage > Make cage around mesh...: :class:`MakeCageDialog`, a vertex-count slider with a
live preview of :func:`hcvis.make_cage` (2D and 3D).

The dialog draws the mesh and the previewed cage on a small plotter of its own, so the
window's scene is untouched until the user takes the cage (the window then sets it on
the model, one undo step, and computes as usual). Cages are made off the interface
thread; moving the slider again cancels the one being made.
"""

from __future__ import annotations

import os
import threading
from typing import Any

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtWidgets  # noqa: E402
from qtpy.QtCore import Qt  # noqa: E402

import numpy as np  # noqa: E402

from ..autocage import (  # noqa: E402
    DEFAULT_OFFSET_FRACTION,
    DEFAULT_VERTICES_2D,
    DEFAULT_VERTICES_3D,
    cage_quality,
    make_cage,
    mesh_points,
)
from ..cage import Cage  # noqa: E402
from ..errors import Cancelled, HcvisInputError  # noqa: E402

__all__ = ["MakeCageDialog"]

#: Slider ranges (vertex counts) in 2D and 3D.
RANGE_2D = (4, 200)
RANGE_3D = (4, 1000)


class MakeCageDialog(QtWidgets.QDialog):
    """Choose a vertex count (and offset), see the cage, take it.

    Parameters
    ----------
    parent : QWidget or None
    mesh : pyvista.DataSet or (M, dim) float
        The mesh to enclose.
    preview : bool, keyword-only
        Draw the preview on a plotter of the dialog (off in tests without a display).

    Attributes
    ----------
    cage : Cage or None
        The cage shown (the one :meth:`accept` hands over), ``None`` while none is ready.
    quality : CageQuality or None
    message : str
        What the dialog says under the preview (the quality, or why there is no cage).
    """

    def __init__(self, parent: QtWidgets.QWidget | None, mesh: Any, *, preview: bool = True) -> None:
        super().__init__(parent)
        self.setWindowTitle("Make cage around mesh")
        self.mesh = mesh
        points, _, self.dim = mesh_points(mesh)
        self._diagonal = float(np.linalg.norm(np.ptp(points, axis=0)))
        self.cage: Cage | None = None
        self.quality = None
        self.message = ""
        self._generation = 0
        self._lock = threading.Lock()
        self._result: tuple[int, Any, Any] | None = None
        self._thread: threading.Thread | None = None

        layout = QtWidgets.QVBoxLayout(self)
        self.plotter = None
        if preview:
            from pyvistaqt import QtInteractor

            self.plotter = QtInteractor(self, auto_update=False, off_screen=False)
            self.plotter.setMinimumSize(560, 420)
            layout.addWidget(self.plotter)
            self._draw_mesh()

        low, high = RANGE_2D if self.dim == 2 else RANGE_3D
        start = DEFAULT_VERTICES_2D if self.dim == 2 else DEFAULT_VERTICES_3D
        row = QtWidgets.QHBoxLayout()
        row.addWidget(QtWidgets.QLabel("Vertices:"))
        self.slider = QtWidgets.QSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(low, high)
        self.slider.setValue(start)
        self.slider.setToolTip("About how many cage vertices")
        row.addWidget(self.slider, 1)
        self.count_label = QtWidgets.QLabel(str(start))
        self.count_label.setMinimumWidth(40)
        row.addWidget(self.count_label)
        row.addWidget(QtWidgets.QLabel("Offset:"))
        self.offset = QtWidgets.QDoubleSpinBox()
        self.offset.setDecimals(4)
        self.offset.setRange(1e-4 * self._diagonal, 0.5 * self._diagonal)
        self.offset.setSingleStep(0.005 * self._diagonal)
        self.offset.setValue(DEFAULT_OFFSET_FRACTION * self._diagonal)
        self.offset.setToolTip("Least distance from the mesh to the cage")
        row.addWidget(self.offset)
        layout.addLayout(row)
        self.status = QtWidgets.QLabel("making the cage...")
        self.status.setWordWrap(True)
        layout.addWidget(self.status)
        self.buttons = QtWidgets.QDialogButtonBox(
            QtWidgets.QDialogButtonBox.StandardButton.Ok
            | QtWidgets.QDialogButtonBox.StandardButton.Cancel
        )
        self.buttons.button(QtWidgets.QDialogButtonBox.StandardButton.Ok).setText("Use this cage")
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        layout.addWidget(self.buttons)
        self._set_ready(False)

        # a new cage a moment after the slider or the offset stops moving
        self._debounce = QtCore.QTimer(self)
        self._debounce.setSingleShot(True)
        self._debounce.setInterval(250)
        self._debounce.timeout.connect(self._start)
        self._poll = QtCore.QTimer(self)
        self._poll.setInterval(40)
        self._poll.timeout.connect(self._collect)
        self.slider.valueChanged.connect(self._changed)
        self.offset.valueChanged.connect(self._changed)
        self._start()

    # -- making cages ----------------------------------------------------------------
    @property
    def busy(self) -> bool:
        """True while a cage is being made."""
        return self._thread is not None and self._thread.is_alive() or self._debounce.isActive()

    def set_vertices(self, n_vertices: int) -> None:
        """Move the slider (as a user would)."""
        self.slider.setValue(int(n_vertices))

    def _changed(self, *_: Any) -> None:
        self.count_label.setText(str(self.slider.value()))
        self._generation += 1  # the cage being made is now out of date: stop it
        self._set_ready(False)
        self.status.setText("making the cage...")
        self._debounce.start()

    def _start(self) -> None:
        self._generation += 1
        generation = self._generation
        n_vertices, offset = self.slider.value(), self.offset.value()

        def stop_if_stale(fraction: float, stage: str) -> None:
            if generation != self._generation:
                raise Cancelled()

        def work() -> None:
            try:
                cage = make_cage(self.mesh, n_vertices=n_vertices, offset=offset,
                                 progress=stop_if_stale)
                outcome: Any = (cage, cage_quality(cage, self.mesh))
            except Cancelled:
                return
            except (HcvisInputError, MemoryError) as exc:
                outcome = (None, exc)
            with self._lock:
                self._result = (generation, *outcome)

        self._thread = threading.Thread(target=work, name="hcvis-make-cage", daemon=True)
        self._thread.start()
        self._poll.start()

    def _collect(self) -> None:
        with self._lock:
            result, self._result = self._result, None
        if result is None:
            if self._thread is None or not self._thread.is_alive():
                self._poll.stop()
            return
        generation, cage, detail = result
        if generation != self._generation:
            return
        self._poll.stop()
        if cage is None:
            self.cage, self.quality = None, None
            self.message = str(detail)
            self._set_ready(False)
        else:
            self.cage, self.quality = cage, detail
            self.message = detail.summary()
            self._set_ready(True)
        self.status.setText(self.message)
        self._draw_cage()

    def _set_ready(self, ready: bool) -> None:
        self.buttons.button(QtWidgets.QDialogButtonBox.StandardButton.Ok).setEnabled(ready)

    def wait(self, timeout: float = 60.0) -> None:
        """Block until the cage asked for is shown (for scripts and tests)."""
        import time

        end = time.monotonic() + timeout
        while time.monotonic() < end:
            QtWidgets.QApplication.processEvents()
            if self._debounce.isActive():
                self._debounce.stop()
                self._start()
            if not self.busy and self._result is None and not self._poll.isActive():
                return
            if self._thread is not None:
                self._thread.join(0.02)
        raise TimeoutError("making the cage took too long")

    # -- drawing -------------------------------------------------------------------------
    def _draw_mesh(self) -> None:
        import pyvista as pv

        pl = self.plotter
        if hasattr(self.mesh, "points"):
            pl.add_mesh(self.mesh, color="lightgray", name="mesh")
        else:
            p = np.asarray(self.mesh, dtype=float)
            if p.shape[1] == 2:
                p = np.column_stack([p, np.zeros(len(p))])
            pl.add_mesh(pv.PolyData(p), color="gray", point_size=3, name="mesh")
        if self.dim == 2:
            pl.view_xy()  # type: ignore[call-arg]  # (pyvista's decorator types it unbound)
        else:
            pl.view_isometric()  # type: ignore[call-arg]
        pl.reset_camera()  # type: ignore[call-arg]
        pl.render()

    def _draw_cage(self) -> None:
        if self.plotter is None:
            return
        import pyvista as pv

        pl = self.plotter
        if self.cage is None:
            pl.remove_actor("cage")  # type: ignore[arg-type]  # (pyvista's decorator)
        elif self.cage.dim == 2:
            from ..io import polygon_mesh

            pl.add_mesh(polygon_mesh(self.cage.vertices), color="red", line_width=3, name="cage")
        else:
            triangles = self.cage.triangles
            faces = np.column_stack([np.full(len(triangles), 3), triangles]).ravel()
            surface = pv.PolyData(np.asarray(self.cage.vertices), faces=faces)
            pl.add_mesh(surface, color="red", style="wireframe", line_width=2, name="cage")
        pl.render()

    def done(self, result: int) -> None:  # noqa: D401 - Qt's name
        """Close: stop making cages and free the preview plotter."""
        self._generation += 1
        self._debounce.stop()
        self._poll.stop()
        if self._thread is not None:
            self._thread.join(10.0)
        if self.plotter is not None:
            self.plotter.close()
        super().done(result)
