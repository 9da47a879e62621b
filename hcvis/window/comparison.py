"""The side-by-side window: two or three coordinate families of the main window's model
(:class:`ComparisonWindow`, opened by View > Compare families side by side and the
entries under it)."""

from __future__ import annotations

import os
from typing import Any

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtGui, QtWidgets  # noqa: E402

from ..model import Model  # noqa: E402

__all__ = ["ComparisonWindow"]


class ComparisonWindow(QtWidgets.QMainWindow):
    """Two or three coordinate families of the main window's model, side by side.

    Same cage (2D or 3D), same selected vertex, the same moved cage and mesh: it follows
    the model (:class:`hcvis.compare.Comparison` on a ``QtInteractor`` with one renderer
    per family; in 3D they share one camera), so dragging a handle in the main window
    moves every side. In 2D the mean value and Green sides outline where their
    coordinate is negative; under each side a line gives the family's smallest and
    largest coordinate, its share of negative weights and the posed mesh's largest angle
    change. The fields are computed here on the interface thread when they are missing
    (mean value and Green ones are closed forms; a family's field is the main window's
    when current).
    """

    def __init__(
        self,
        model: Model,
        parent: QtWidgets.QWidget | None = None,
        *,
        families: "tuple[str, ...] | None" = None,
    ) -> None:
        super().__init__(parent)
        from pyvistaqt import QtInteractor

        from ..compare import FAMILY_TITLES, Comparison, check_families

        self.families = check_families(families)
        titles = [FAMILY_TITLES[family] for family in self.families]
        self.setWindowTitle("hcvis - " + " beside ".join(titles))
        screen = QtWidgets.QApplication.primaryScreen()
        widest = screen.availableGeometry().width() if screen is not None else 1800
        self.resize(min(600 * len(self.families), widest), 560)
        self.model = model
        self.closed = False
        self.plotter = QtInteractor(self, shape=(1, len(self.families)), auto_update=False,
                                    off_screen=False)
        self.plotter.setAcceptDrops(False)
        self.setCentralWidget(self.plotter)
        from ..widgets import block_vtk_keys

        block_vtk_keys(self.plotter.iren.interactor)  # 3 stereo, w wireframe, v tilts: no
        self.comparison = Comparison(self.plotter, model, families=self.families)
        self._render_pending = False
        for name in ("cage", "mesh", "field", "moved", "view"):
            model.on(name, self._on_model_event)

    def refresh(self) -> None:
        """Compute what is missing (both families at the model's level) and redraw."""
        if self.closed:
            return
        self.comparison.compute()
        self.comparison.fit_cameras()  # the window has its real size only once shown
        self.comparison.render()

    def resizeEvent(self, event: QtGui.QResizeEvent) -> None:  # noqa: N802 (Qt's name)
        super().resizeEvent(event)
        if not self.closed:
            self.comparison.fit_cameras()
            self._on_model_event(None)

    def _on_model_event(self, event: Any) -> None:
        if event is not None and event.type == "field" and not self.model.field_stale:
            # a new field in the main window: bring the other family to the same level
            QtCore.QTimer.singleShot(0, self.refresh)
            return
        if not self._render_pending:  # one redraw per event-loop turn, however many events
            self._render_pending = True
            QtCore.QTimer.singleShot(0, self._render)

    def _render(self) -> None:
        self._render_pending = False
        if not self.closed:
            self.comparison.render()

    def closeEvent(self, event: QtGui.QCloseEvent) -> None:  # noqa: N802 (Qt's name)
        if not self.closed:
            self.closed = True
            self.model.disconnect(self)
            self.comparison.detach()
            self.plotter.close()
        event.accept()
