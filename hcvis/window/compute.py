"""The window's Compute menu: a field computed off the interface thread, with progress,
cancel, and the grid level and coordinate family it uses.

:class:`ComputeCommands` is a part of :class:`hcvis.window.main.MainWindow` (a mixin): key 5
starts a :class:`hcvis.window.worker.ComputeWorker` in a ``QThread``; its progress goes
to the status bar's progress bar, Esc or the Cancel button stops it, and its result
becomes the model's field unless the cage changed meanwhile. It uses the window's
``model``, ``tools``, ``plotter``, ``progress_bar``, ``cancel_button``,
``compute_finished`` signal, ``show_message``, ``set_mode``, ``guarded``,
``last_error`` and ``_sync_actions``.
"""

from __future__ import annotations

import os
from typing import Any

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtWidgets  # noqa: E402

from .worker import ComputeWorker  # noqa: E402
from ..errors import HcvisInputError  # noqa: E402
from ..widgets import warnings_to_messages  # noqa: E402

__all__ = ["ComputeCommands"]


class ComputeCommands:
    """Compute, cancel, level and family of :class:`hcvis.window.main.MainWindow`."""

    @property
    def computing(self) -> bool:
        return self._worker is not None

    def compute(self) -> bool:
        """Start computing the field of the current cage (key 5).

        Returns
        -------
        bool: True if a computation started; False (with the reason in the status bar)
        when there is no cage, the drawing is not a valid cage, or one is running.
        """
        if self.computing:
            self.show_message("already computing: Esc cancels")
            return False
        problem = self.tools.drawing.problem
        if problem is not None:
            self.show_message(f"cannot compute: {problem}")
            return False
        if self.model.cage is None:
            self.show_message("cannot compute: there is no cage yet (press 2 and click)")
            return False
        if self.tools.mode == "cage":  # the drawing is finished once it is computed
            self.set_mode("handles")
        worker = ComputeWorker(self.model.cage, family=self.model.family, level=self.model.level,
                               mesh=self.model.mesh)
        thread = QtCore.QThread(self)
        worker.moveToThread(thread)
        thread.started.connect(worker.run)
        worker.progressed.connect(self.guarded(self._on_progress))
        # queued: runs on this thread
        worker.finished.connect(self.guarded(self._on_compute_finished))
        self._worker, self._thread = worker, thread
        self.progress_bar.setValue(0)
        self.progress_bar.setFormat("starting")
        self.progress_bar.show()
        self.cancel_button.show()
        self.show_message(
            f"computing {self.model.family} coordinates at level {self.model.level}..."
        )
        self._sync_actions()
        thread.start()
        return True

    def cancel_compute(self) -> None:
        """Ask the running computation to stop (Esc, or the Cancel button)."""
        if self._worker is None:
            return
        self._worker.cancel()
        self.progress_bar.setFormat("cancelling...")
        self.show_message("cancelling...")

    def wait_for_compute(self, timeout_ms: int = 120_000) -> bool:
        """Block (processing events) until the computation ends; False on timeout."""
        timer = QtCore.QElapsedTimer()
        timer.start()
        while self.computing and timer.elapsed() < timeout_ms:
            QtWidgets.QApplication.processEvents(
                QtCore.QEventLoop.ProcessEventsFlag.AllEvents, 50
            )
            if self._thread is not None:
                self._thread.wait(10)
        return not self.computing

    def _on_progress(self, fraction: float, stage: str) -> None:
        if self._worker is None or self._worker.cancel_requested:
            return
        self.progress_bar.setValue(int(round(1000 * max(0.0, min(1.0, fraction)))))
        self.progress_bar.setFormat(f"{stage} %p%")

    def _on_compute_finished(self, outcome: str, result: Any) -> None:
        try:
            outcome = self._use_result(outcome, result)
        finally:
            self._sync_actions()
            self.plotter.render()
            self.compute_finished.emit(outcome)

    def _use_result(self, outcome: str, result: Any) -> str:
        worker, thread = self._worker, self._thread
        self._worker = self._thread = None
        if thread is not None:
            thread.quit()
            thread.wait()
            thread.deleteLater()
        if worker is not None:
            worker.deleteLater()
        self.progress_bar.hide()
        self.cancel_button.hide()
        if outcome == "ok":
            field, deformer = result
            if worker is not None and self.model.cage is not None and field.cage == self.model.cage:
                self.show_message(
                    f"computed {field.family} coordinates at level {field.level} "
                    f"({' x '.join(str(d) for d in field.grid.dimensions if d > 1)} grid)"
                )
                if deformer is not None and deformer.outside.size:
                    self.show_message(
                        f"{deformer.outside.size} of {deformer.n_points} mesh points are "
                        "outside the cage: they stay where they are"
                    )
                with warnings_to_messages(self.show_message):
                    self.model.set_field(field, deformer=deformer)
            else:
                outcome = "discarded"
                self.show_message("the cage changed while computing: press 5 again")
        elif outcome == "cancelled":
            self.show_message("computation cancelled")
        else:
            self.last_error = str(result)
            self.show_message(f"computing failed: {result}")
        return outcome

    # -- compute options ------------------------------------------------------------
    def ask_level(self) -> None:
        from ..grid import MAX_LEVEL

        top = MAX_LEVEL[self.model.dim or 2]
        level, ok = QtWidgets.QInputDialog.getInt(
            self, "Grid level", "2**level cells along the cage's longest side:",
            self.model.level, 1, top,
        )
        if ok:
            self.set_level(level)

    def set_level(self, level: int) -> None:
        """Use ``level`` for the next computation (the field becomes out of date)."""
        try:
            self.model.level = level
        except HcvisInputError as exc:
            self.show_message(str(exc))
            return
        self.show_message(f"level {level}: press 5 to compute")
        self._sync_actions()

    def set_family(self, family: str) -> None:
        try:
            self.model.family = family
        except HcvisInputError as exc:
            self.show_message(str(exc))
            return
        self.show_message(f"{family} coordinates chosen: press 5 to compute them")
        self._sync_actions()

    def _compute_soon(self) -> None:
        if self.computing:
            # The running computation is for the old cage: its result is discarded
            # when it ends; compute the new one after it.
            self.compute_finished.connect(self._compute_after_discard)
            return
        self.compute()

    def _compute_after_discard(self, _outcome: str) -> None:
        self.compute_finished.disconnect(self._compute_after_discard)
        if not self.computing and self.model.field_stale:
            self.compute()
