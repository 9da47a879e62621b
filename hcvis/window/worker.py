"""Computing a field off the interface thread: :class:`ComputeWorker` (a ``QObject``
moved to a ``QThread`` by :class:`hcvis.window.main.MainWindow`).

The worker computes the field and binds the mesh to it (:class:`hcvis.Deformer`), both
in its thread, so the window stays responsive and Cancel works through both.
"""

from __future__ import annotations

import os
import threading
from typing import Any

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore  # noqa: E402
from qtpy.QtCore import Signal  # noqa: E402

from ..errors import Cancelled, HcvisInputError  # noqa: E402

__all__ = ["ComputeWorker"]


class ComputeWorker(QtCore.QObject):
    """Computes one field in a worker thread.

    Signals
    -------
    progressed(fraction, stage)
        From the field's and the binding's progress callbacks (the field takes the
        first 90%, binding the rest).
    finished(outcome, result)
        ``outcome`` is ``"ok"`` (``result`` is ``(field, deformer)``, the deformer
        ``None`` without a mesh), ``"cancelled"`` or ``"failed"`` (``result`` is the
        reason).

    Parameters
    ----------
    cage : hcvis.Cage
    family, level : keyword-only
        What to compute.
    mesh : pyvista.DataSet, keyword-only, optional
        The mesh to bind to the new field.
    """

    progressed = Signal(float, str)
    finished = Signal(str, object)

    def __init__(self, cage: Any, *, family: str, level: int, mesh: Any = None) -> None:
        super().__init__()
        self.cage = cage
        self.mesh = mesh
        self.family = family
        self.level = int(level)
        self._cancel = threading.Event()

    def cancel(self) -> None:
        """Ask the computation to stop at its next progress report."""
        self._cancel.set()

    @property
    def cancel_requested(self) -> bool:
        return self._cancel.is_set()

    def _progress(self, fraction: float, stage: str) -> None:
        if self._cancel.is_set():
            raise Cancelled()
        self.progressed.emit(float(fraction), str(stage))

    @QtCore.Slot()
    def run(self) -> None:
        from ..model import compute_and_bind

        try:
            if self._cancel.is_set():
                raise Cancelled()
            field, deformer = compute_and_bind(
                self.cage, family=self.family, level=self.level, mesh=self.mesh,
                progress=self._progress,
            )
            if self._cancel.is_set():
                raise Cancelled()
        except Cancelled:
            self.finished.emit("cancelled", None)
        except HcvisInputError as exc:
            self.finished.emit("failed", str(exc))
        except MemoryError:
            self.finished.emit(
                "failed", f"not enough memory for level {self.level}: try a lower level"
            )
        except Exception as exc:  # a bug: say it in the window, do not kill the app
            self.finished.emit("failed", f"{type(exc).__name__}: {exc}")
        else:
            self.finished.emit("ok", (field, deformer))
