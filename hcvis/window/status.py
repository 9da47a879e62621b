"""The window's status bar: what happened last, the field's state, and a running
computation's progress bar and Cancel button.

:class:`StatusBar` is a part the main window owns: the message on the left and the
field summary on the right are :class:`ElidedLabel` s, cut with "..." where the window
is narrow. It is handed the ``QStatusBar`` to fill and what its Cancel button calls; the
window connects the computation's signals to :meth:`StatusBar.start_progress`,
:meth:`~StatusBar.show_progress`, :meth:`~StatusBar.show_cancelling` and
:meth:`~StatusBar.end_progress`. :func:`field_summary` is the summary's text, from plain
values.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Callable

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtGui, QtWidgets  # noqa: E402
from qtpy.QtCore import Signal  # noqa: E402

if TYPE_CHECKING:  # pragma: no cover
    from ..model import Model

__all__ = ["ElidedLabel", "StatusBar", "field_summary"]


class StatusBar(QtCore.QObject):
    """The status bar's two texts, the progress bar and the Cancel button.

    Parameters
    ----------
    bar : QtWidgets.QStatusBar
        The window's status bar, to fill.
    on_cancel : callable, keyword-only
        What the Cancel button calls (no arguments).

    Signals
    -------
    message_shown(text)
        After each :meth:`show_message` (the window updates the summary then: a tool's
        news may change it too).
    """

    message_shown = Signal(str)

    def __init__(self, bar: QtWidgets.QStatusBar, *, on_cancel: Callable[[], None]) -> None:
        super().__init__(bar)
        # Two labels side by side, each cut with "..." where the window is narrow (the
        # status bar's own message is drawn under the permanent widgets instead).
        self.message_label = ElidedLabel(stretches=True)
        self.field_label = ElidedLabel()
        bar.addWidget(self.message_label, 1)
        self.progress_bar = QtWidgets.QProgressBar()
        self.progress_bar.setRange(0, 1000)
        self.progress_bar.setMaximumWidth(220)
        self.progress_bar.setTextVisible(True)
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.clicked.connect(lambda _checked=False: on_cancel())
        bar.addPermanentWidget(self.progress_bar)
        bar.addPermanentWidget(self.cancel_button)
        bar.addPermanentWidget(self.field_label)
        self.progress_bar.hide()
        self.cancel_button.hide()

    # -- texts ----------------------------------------------------------------------
    def show_message(self, text: str) -> None:
        """Show one line on the left (cut with "..." if the window is too narrow)."""
        self.message_label.set_full_text(str(text))
        self.message_shown.emit(str(text))

    def message(self) -> str:
        """The message, whole (what :meth:`show_message` was given last)."""
        return self.message_label.full_text

    def set_summary(self, text: str) -> None:
        """Show the field summary on the right (see :func:`field_summary`)."""
        self.field_label.setText(text)

    # -- a computation's progress ---------------------------------------------------
    def start_progress(self, _level: int = 0) -> None:
        """Show the progress bar at 0 and the Cancel button."""
        self.progress_bar.setValue(0)
        self.progress_bar.setFormat("starting")
        self.progress_bar.show()
        self.cancel_button.show()

    def show_progress(self, fraction: float, stage: str) -> None:
        """``fraction`` (0 to 1) done, in ``stage``."""
        self.progress_bar.setValue(int(round(1000 * max(0.0, min(1.0, fraction)))))
        self.progress_bar.setFormat(f"{stage} %p%")

    def show_cancelling(self) -> None:
        self.progress_bar.setFormat("cancelling...")

    def end_progress(self, _outcome: str = "") -> None:
        """Hide the progress bar and the Cancel button."""
        self.progress_bar.hide()
        self.cancel_button.hide()


def field_summary(
    model: "Model", *, drawing_problem: str | None, computing_level: int | None
) -> str:
    """The status bar's field summary ("no cage", "stale", or what is shown).

    Parameters
    ----------
    model : hcvis.model.Model
    drawing_problem : str or None, keyword-only
        Why the polygon being drawn is not a valid cage yet, if it is not.
    computing_level : int or None, keyword-only
        The level being computed, ``None`` when nothing is.
    """
    if computing_level is not None:
        return f"computing level {computing_level}..."
    if drawing_problem is not None:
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
    text = (
        f"{field.family}, level {field.level}, "
        f"{model.cage.n_vertices} vertices, showing vertex {model.view.selected_vertex}"
    )
    solve = field.solve_diagnostics()
    if solve.warning is not None:
        return (f"{text}; correction {solve.correction:.0e} above its bound "
                f"{solve.correction_bound:.0e}: the solve is not to be trusted")
    if solve.correction == solve.correction:  # not NaN: a solved field
        text += f", correction {solve.correction:.0e}, residual {solve.residual:.0e}"
    return text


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
