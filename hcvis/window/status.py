"""The window's status bar: what happened last, the field's state, and a running
computation's progress bar and Cancel button.

:class:`StatusBar` is a part of :class:`hcvis.window.main.MainWindow` (a mixin): the message
on the left and the field summary on the right are :class:`ElidedLabel` s, cut with
"..." where the window is narrow. It uses the window's ``model``, ``tools``,
``computing``, ``cancel_compute`` and ``guarded``.
"""

from __future__ import annotations

import os

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtGui, QtWidgets  # noqa: E402

__all__ = ["ElidedLabel", "StatusBar"]


class StatusBar:
    """The status bar of :class:`hcvis.window.main.MainWindow` and the text it shows."""

    def _build_status_bar(self) -> None:
        status = self.statusBar()
        # Two labels side by side, each cut with "..." where the window is narrow (the
        # status bar's own message is drawn under the permanent widgets instead).
        self.message_label = ElidedLabel(stretches=True)
        self.field_label = ElidedLabel()
        status.addWidget(self.message_label, 1)
        self.progress_bar = QtWidgets.QProgressBar()
        self.progress_bar.setRange(0, 1000)
        self.progress_bar.setMaximumWidth(220)
        self.progress_bar.setTextVisible(True)
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.clicked.connect(self.guarded(lambda _checked=False: self.cancel_compute()))
        status.addPermanentWidget(self.progress_bar)
        status.addPermanentWidget(self.cancel_button)
        status.addPermanentWidget(self.field_label)
        self.progress_bar.hide()
        self.cancel_button.hide()

    # -- status ---------------------------------------------------------------------
    def show_message(self, text: str) -> None:
        """Show one line in the status bar (cut with "..." if the window is too narrow)."""
        self.message_label.set_full_text(str(text))
        if hasattr(self, "actions_by_name"):  # a tool's news may change the summary too
            self.field_label.setText(self.field_status())

    def status_message(self) -> str:
        """The status bar's message, whole (what :meth:`show_message` was given last)."""
        return self.message_label.full_text

    def field_status(self) -> str:
        """The status bar's field summary ("no cage", "stale", or what is shown)."""
        model = self.model
        if self.computing:
            return f"computing level {self._worker.level}..."  # type: ignore[union-attr]
        if self.tools.drawing.problem is not None:
            return "drawing: not a valid cage yet (5 computes once it is)"
        if model.cage is None:
            if model.mesh_dim == 3:  # drawing is 2D only
                return "no cage: Cage > Make cage around mesh... makes one"
            return "no cage: press 2 and click to draw one"
        if model.field is None:
            return f"{model.cage.n_vertices} vertices, {model.family} - not computed: press 5"
        if model.field_stale:
            return f"field stale (the cage changed): press 5 for {model.family}"
        field = model.field
        if (model.family, model.level) != (field.family, field.level):
            return (f"showing {field.family} level {field.level}; "
                    f"5 computes {model.family} level {model.level}")
        return (
            f"{field.family}, level {field.level}, "
            f"{model.cage.n_vertices} vertices, showing vertex {model.view.selected_vertex}"
        )


class ElidedLabel(QtWidgets.QLabel):
    """A one-line label that cuts its text with "..." to the width it is given."""

    def __init__(self, *, stretches: bool = False) -> None:
        super().__init__()
        self.full_text = ""
        self.setMinimumWidth(1)
        # the message takes the room left (Ignored); the field summary asks for its text
        horizontal = QtWidgets.QSizePolicy.Policy.Ignored if stretches else QtWidgets.QSizePolicy.Policy.Preferred
        self.setSizePolicy(horizontal, QtWidgets.QSizePolicy.Policy.Preferred)

    def set_full_text(self, text: str) -> None:
        self.full_text = text
        self.setToolTip(text)
        self._elide()
        self.updateGeometry()

    def setText(self, text: str) -> None:  # noqa: N802 (Qt's name)
        if text != self.full_text or not self.text():
            self.set_full_text(text)

    def sizeHint(self) -> QtCore.QSize:  # noqa: N802 (Qt's name)
        hint = super().sizeHint()
        return QtCore.QSize(self.fontMetrics().horizontalAdvance(self.full_text) + 8, hint.height())

    def resizeEvent(self, event: QtGui.QResizeEvent) -> None:  # noqa: N802 (Qt's name)
        super().resizeEvent(event)
        self._elide()

    def _elide(self) -> None:
        width = max(0, self.width() - 2)
        shown = self.fontMetrics().elidedText(self.full_text, QtCore.Qt.TextElideMode.ElideRight, width)
        QtWidgets.QLabel.setText(self, shown)
