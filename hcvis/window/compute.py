"""The window's computation: a field computed off the interface thread, with progress,
cancel, and the grid level and coordinate family it uses.

:class:`Computation` is a part the main window owns: :meth:`Computation.start` (key 5)
runs a :class:`hcvis.window.worker.ComputeWorker` in a ``QThread``; its progress and end
are the part's signals (the window shows them in its status bar), Esc or the Cancel
button stops it, and its result becomes the model's field unless the cage changed
meanwhile. It is handed the model, the tools (a drawing ends when its cage is computed),
the widget its dialogs belong to, the window's message line and its slot guard.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, Callable

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtWidgets  # noqa: E402
from qtpy.QtCore import Signal  # noqa: E402

from ..errors import HcvisInputError  # noqa: E402
from ..widgets import warnings_to_messages  # noqa: E402
from .worker import ComputeWorker  # noqa: E402

if TYPE_CHECKING:  # pragma: no cover
    from ..model import Model
    from ..widgets import Tools

__all__ = ["Computation"]


class Computation(QtCore.QObject):
    """Compute, cancel, level and family: the field of the model's cage, off the
    interface thread.

    Parameters
    ----------
    model : hcvis.model.Model
    tools : hcvis.widgets.Tools
        A cage being drawn is finished (handles mode) when its field is computed.
    dialog_parent : QtWidgets.QWidget, keyword-only
        The widget the level dialog belongs to (and this object's Qt parent).
    say : callable, keyword-only
        ``say(text)`` shows one status line.
    guarded : callable, keyword-only
        ``guarded(slot)`` wraps the worker's slots (an exception becomes a dialog).

    Signals
    -------
    started(level)
        A computation started.
    progressed(fraction, stage)
        Its progress (not after a cancel was asked for).
    cancelling()
        A cancel was asked for.
    finished(outcome)
        It ended: ``"ok"``, ``"cancelled"``, ``"failed"`` or ``"discarded"`` (the cage
        changed while it ran). The model has the new field by then.

    Attributes
    ----------
    worker : ComputeWorker or None
        The running computation's worker.
    last_error : str or None
        Why the last computation failed.
    """

    started = Signal(int)
    progressed = Signal(float, str)
    cancelling = Signal()
    finished = Signal(str)

    def __init__(
        self,
        model: "Model",
        tools: "Tools",
        *,
        dialog_parent: QtWidgets.QWidget,
        say: Callable[[str], None],
        guarded: Callable[[Callable[..., Any]], Callable[..., Any]],
    ) -> None:
        super().__init__(dialog_parent)
        self.model = model
        self.tools = tools
        self.dialog_parent = dialog_parent
        self.say = say
        self.guarded = guarded
        self.worker: ComputeWorker | None = None
        self.worker_thread: QtCore.QThread | None = None
        self.last_error: str | None = None

    @property
    def running(self) -> bool:
        return self.worker is not None

    @property
    def level(self) -> int | None:
        """The level being computed, ``None`` when nothing is."""
        return None if self.worker is None else self.worker.level

    def start(self) -> bool:
        """Start computing the field of the current cage (key 5).

        Returns
        -------
        bool: True if a computation started; False (with the reason in the status bar)
        when there is no cage, the drawing is not a valid cage, or one is running.
        """
        if self.running:
            self.say("already computing: Esc cancels")
            return False
        problem = self.tools.drawing.problem
        if problem is not None:
            self.say(f"cannot compute: {problem}")
            return False
        if self.model.cage is None:
            self.say("cannot compute: there is no cage yet (press 2 and click)")
            return False
        if self.tools.mode == "cage":  # the drawing is finished once it is computed
            self.tools.set_mode("handles")
        model = self.model
        worker = ComputeWorker(model.cage, family=model.family, level=model.level, mesh=model.mesh)
        thread = QtCore.QThread(self)
        worker.moveToThread(thread)
        thread.started.connect(worker.run)
        worker.progressed.connect(self.guarded(self._on_progress))
        # queued: runs on this thread
        worker.finished.connect(self.guarded(self._on_worker_finished))
        self.worker, self.worker_thread = worker, thread
        self.say(f"computing {model.family} coordinates at level {model.level}...")
        self.started.emit(worker.level)
        thread.start()
        return True

    def cancel(self) -> None:
        """Ask the running computation to stop (Esc, or the Cancel button)."""
        if self.worker is None:
            return
        self.worker.cancel()
        self.cancelling.emit()
        self.say("cancelling...")

    def wait(self, timeout_ms: int = 120_000) -> bool:
        """Block (processing events) until the computation ends; False on timeout."""
        timer = QtCore.QElapsedTimer()
        timer.start()
        while self.running and timer.elapsed() < timeout_ms:
            QtWidgets.QApplication.processEvents(
                QtCore.QEventLoop.ProcessEventsFlag.AllEvents, 50
            )
            if self.worker_thread is not None:
                self.worker_thread.wait(10)
        return not self.running

    def stop(self) -> None:
        """Cancel and wait for the thread to end (the window is closing)."""
        if self.worker is not None:
            self.worker.cancel()
        if self.worker_thread is not None:
            self.worker_thread.quit()
            self.worker_thread.wait()

    def start_soon(self) -> None:
        """Compute the current cage's field now, or after the running computation (for
        an older cage: its result is discarded) ends."""
        if self.running:
            self.finished.connect(self._start_after_discard)
            return
        self.start()

    def _start_after_discard(self, _outcome: str) -> None:
        self.finished.disconnect(self._start_after_discard)
        if not self.running and self.model.field_stale:
            self.start()

    def _on_progress(self, fraction: float, stage: str) -> None:
        if self.worker is None or self.worker.cancel_requested:
            return
        self.progressed.emit(fraction, stage)

    def _on_worker_finished(self, outcome: str, result: Any) -> None:
        try:
            outcome = self._use_result(outcome, result)
        finally:
            self.finished.emit(outcome)

    def _use_result(self, outcome: str, result: Any) -> str:
        worker, thread = self.worker, self.worker_thread
        self.worker = self.worker_thread = None
        if thread is not None:
            thread.quit()
            thread.wait()
            thread.deleteLater()
        if worker is not None:
            worker.deleteLater()
        if outcome == "ok":
            field, deformer = result
            if worker is not None and self.model.cage is not None and field.cage == self.model.cage:
                self.say(
                    f"computed {field.family} coordinates at level {field.level} "
                    f"({' x '.join(str(d) for d in field.grid.dimensions if d > 1)} grid)"
                )
                if deformer is not None and deformer.outside.size:
                    self.say(
                        f"{deformer.outside.size} of {deformer.n_points} mesh points are "
                        "outside the cage: they stay where they are"
                    )
                with warnings_to_messages(self.say):
                    self.model.set_field(field, deformer=deformer)
            else:
                outcome = "discarded"
                self.say("the cage changed while computing: press 5 again")
        elif outcome == "cancelled":
            self.say("computation cancelled")
        else:
            self.last_error = str(result)
            self.say(f"computing failed: {result}")
        return outcome

    # -- compute options ------------------------------------------------------------
    def ask_level(self) -> None:
        """Compute > Grid level...: a dialog for the next computation's level."""
        from ..grid import MAX_LEVEL

        top = MAX_LEVEL[self.model.dim or 2]
        # The box takes any two digits: a spin box limited to 1..top turned a typed 25
        # into 2 and computed that; an out-of-range level is refused by the model and
        # the status bar says why, nothing changes.
        level, ok = QtWidgets.QInputDialog.getInt(
            self.dialog_parent, "Grid level",
            f"2**level cells along the cage's longest side (1 to {top}):",
            self.model.level, 0, 99,
        )
        if ok:
            self.set_level(level)

    def set_level(self, level: int) -> None:
        """Use ``level`` for the next computation (the menus follow the model's event)."""
        try:
            self.model.level = level
        except HcvisInputError as exc:
            self.say(f"level {level} refused, the level stays {self.model.level}: {exc}")
            return
        self.say(f"level {level}: press 5 to compute")

    def set_family(self, family: str) -> None:
        """Use ``family`` for the next computation."""
        try:
            self.model.family = family
        except HcvisInputError as exc:
            self.say(str(exc))
            return
        self.say(f"{family} coordinates chosen: press 5 to compute them")
