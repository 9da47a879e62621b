"""An undo history: snapshots on an undo and a redo list, grouped into steps.

:class:`History` keeps the bookkeeping (which snapshot goes where, once per step); what a
snapshot holds and how it is put back is the owner's (:class:`hcvis.model.Model`).
"""

from __future__ import annotations

from typing import Callable, Generic, TypeVar

__all__ = ["History"]

State = TypeVar("State")


class History(Generic[State]):
    """Undo and redo lists of snapshots; the changes between :meth:`begin_step` and
    :meth:`end_step` are one step (only the state before the first is recorded)."""

    def __init__(self) -> None:
        self._undo: list[State] = []
        self._redo: list[State] = []
        self.in_step = False  # between begin_step and end_step
        self._step_recorded = False  # the step's start is on the undo list already

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def clear(self) -> None:
        """Forget every step, and end the current one."""
        self._undo.clear()
        self._redo.clear()
        self.end_step()

    def begin_step(self) -> None:
        if not self.in_step:
            self.in_step = True
            self._step_recorded = False

    def end_step(self) -> None:
        self.in_step = False
        self._step_recorded = False

    def record(self, snapshot: Callable[[], State]) -> None:
        """Put ``snapshot()``, the state before a change, on the undo list (once a step);
        the redo list is forgotten."""
        if self.in_step:
            if self._step_recorded:
                return
            self._step_recorded = True
        self._undo.append(snapshot())
        self._redo.clear()

    def undo(self, snapshot: Callable[[], State]) -> State | None:
        """End the step; the state to go back to (``snapshot()``, the current state, goes
        on the redo list), or ``None`` when there is no step to undo."""
        self.end_step()
        if not self._undo:
            return None
        self._redo.append(snapshot())
        return self._undo.pop()

    def redo(self, snapshot: Callable[[], State]) -> State | None:
        """End the step; the state to go forward to (``snapshot()`` goes on the undo
        list), or ``None`` when there is none."""
        self.end_step()
        if not self._redo:
            return None
        self._undo.append(snapshot())
        return self._redo.pop()
