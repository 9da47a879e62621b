"""The window's pose list and timeline (issue 21): keep the cage as a named pose, go back
to one, rename, retime or delete it, scrub between the poses and play them.

:class:`PosePanel` is a part of the window: a dock widget handed the model, a ``guarded``
wrapper (so that an exception in a slot becomes the window's error dialog, never an
abort) and an ``error_dialog(title, text)`` callback. It only calls the model's pose
methods (:meth:`hcvis.model.Model.keep_pose`, ``go_to_pose``, ``rename_pose``,
``set_pose_time``, ``delete_pose``, ``show_time``), each one undo step, and follows the
model's ``"poses"``, ``"cage"`` and ``"moved"`` events; it edits no other part's actors.

* the list shows ``name  (t s)`` per pose in time order; double-click (or Go to) moves the
  cage there; F2 / a double-click on the name edits it (Rename);
* the time box sets the selected pose's time (seconds);
* the timeline's slider spans the first to the last pose's time: dragging it shows the
  interpolated cage (one undo step per drag), Play runs through the poses in real time
  (up to 25 frames a second, fewer when a frame takes longer to draw) and stops at the
  end (one undo step per play);
* Linear / Catmull-Rom chooses the interpolation used by the timeline and by
  :meth:`export_animation` (File > Export animation...).
"""

from __future__ import annotations

import os
from typing import Any, Callable

os.environ.setdefault("QT_API", "pyqt6")

from qtpy import QtCore, QtWidgets  # noqa: E402

from ..animation import INTERPOLATIONS  # noqa: E402
from ..errors import Cancelled, HcvisInputError  # noqa: E402

__all__ = ["PosePanel"]

#: Slider steps across the timeline.
_STEPS = 1000
#: Timeline playback: frames a second.
_PLAY_FPS = 25


class PosePanel(QtWidgets.QDockWidget):
    """Poses and timeline of ``model`` (see the module's notes)."""

    def __init__(
        self,
        model: Any,
        *,
        guarded: Callable[[Callable[..., Any]], Callable[..., Any]],
        error_dialog: Callable[[str, str], None],
        parent: QtWidgets.QWidget | None = None,
    ) -> None:
        super().__init__("Poses", parent)
        self.setObjectName("poses")
        self.model = model
        self._guarded = guarded
        self._error_dialog = error_dialog
        self._scrubbing = False
        self._refreshing = False
        body = QtWidgets.QWidget()
        layout = QtWidgets.QVBoxLayout(body)
        self.list = QtWidgets.QListWidget()
        self.list.setObjectName("pose_list")
        self.list.setEditTriggers(QtWidgets.QAbstractItemView.EditTrigger.EditKeyPressed)
        layout.addWidget(self.list)
        buttons = QtWidgets.QGridLayout()
        self.keep_button = self._button("Keep pose", self.keep_pose, "keep the cage as a pose")
        self.go_button = self._button("Go to", self.go_to_selected, "move the cage to this pose")
        self.rename_button = self._button("Rename", self.rename_selected, "rename this pose")
        self.delete_button = self._button("Delete", self.delete_selected, "forget this pose")
        for k, button in enumerate((self.keep_button, self.go_button, self.rename_button,
                                    self.delete_button)):
            buttons.addWidget(button, k // 2, k % 2)
        layout.addLayout(buttons)
        time_row = QtWidgets.QHBoxLayout()
        time_row.addWidget(QtWidgets.QLabel("Time (s)"))
        self.time_box = QtWidgets.QDoubleSpinBox()
        self.time_box.setObjectName("pose_time")
        self.time_box.setRange(0.0, 1e6)
        self.time_box.setDecimals(3)
        self.time_box.setSingleStep(0.25)
        self.time_box.setKeyboardTracking(False)  # a value when typing ends, not per key
        time_row.addWidget(self.time_box, 1)
        layout.addLayout(time_row)
        self.interpolation = QtWidgets.QComboBox()
        self.interpolation.setObjectName("pose_interpolation")
        self.interpolation.addItems(["Linear", "Catmull-Rom"])
        layout.addWidget(self.interpolation)
        timeline = QtWidgets.QHBoxLayout()
        self.play_button = self._button("Play", self.toggle_play, "play the poses")
        self.slider = QtWidgets.QSlider(QtCore.Qt.Orientation.Horizontal)
        self.slider.setObjectName("timeline")
        self.slider.setRange(0, _STEPS)
        self.time_label = QtWidgets.QLabel("")
        timeline.addWidget(self.play_button)
        timeline.addWidget(self.slider, 1)
        layout.addLayout(timeline)
        layout.addWidget(self.time_label)
        self.setWidget(body)
        self.timer = QtCore.QTimer(self)
        self.timer.setInterval(int(1000 / _PLAY_FPS))
        self._play_time = 0.0
        self._clock = QtCore.QElapsedTimer()  # play in real time, however slow a frame

        self.list.itemDoubleClicked.connect(guarded(lambda _item: self.go_to_selected()))
        self.list.itemChanged.connect(guarded(self._item_renamed))
        self.list.currentRowChanged.connect(guarded(lambda _row: self._sync_selection()))
        self.time_box.valueChanged.connect(guarded(self._time_edited))
        self.slider.sliderPressed.connect(guarded(self._scrub_start))
        self.slider.valueChanged.connect(guarded(self._scrubbed))
        self.slider.sliderReleased.connect(guarded(self._scrub_end))
        self.timer.timeout.connect(guarded(self._tick))
        for event in ("poses", "cage", "moved"):
            model.on(event, self._on_model)
        self.refresh()

    def _button(self, text: str, slot: Callable[[], Any], tip: str) -> QtWidgets.QPushButton:
        button = QtWidgets.QPushButton(text)
        button.setToolTip(tip)
        button.setObjectName("pose_" + text.lower().replace(" ", "_"))
        button.clicked.connect(self._guarded(lambda _checked=False: slot()))
        return button

    # -- what the buttons do -------------------------------------------------------------
    @property
    def interpolation_name(self) -> str:
        """``"linear"`` or ``"catmull-rom"`` (:data:`hcvis.animation.INTERPOLATIONS`)."""
        return INTERPOLATIONS[self.interpolation.currentIndex()]

    def selected(self) -> int | None:
        row = self.list.currentRow()
        return row if 0 <= row < len(self.model.poses) else None

    def _attempt(self, title: str, action: Callable[[], Any]) -> Any:
        try:
            return action()
        except HcvisInputError as exc:
            self._error_dialog(title, str(exc))
            return None

    def keep_pose(self, name: str | None = None) -> None:
        """Keep the current cage as a pose (named ``pose K`` unless ``name``)."""
        if self.model.cage is None:
            self._error_dialog("No cage", "Open or draw a cage first")
            return
        index = self._attempt("Cannot keep the pose", lambda: self.model.keep_pose(name))
        if index is not None:
            self.list.setCurrentRow(index)

    def go_to_selected(self) -> None:
        index = self.selected()
        if index is not None:
            self._attempt("Cannot go to the pose", lambda: self.model.go_to_pose(index))

    def rename_selected(self, name: str | None = None) -> None:
        """Rename the selected pose: ``name``, or edit it in place in the list."""
        index = self.selected()
        if index is None:
            return
        if name is None:
            self.list.editItem(self.list.item(index))
            return
        self._attempt("Cannot rename the pose", lambda: self.model.rename_pose(index, name))

    def delete_selected(self) -> None:
        index = self.selected()
        if index is not None:
            self._attempt("Cannot delete the pose", lambda: self.model.delete_pose(index))

    def _item_renamed(self, item: QtWidgets.QListWidgetItem) -> None:
        if self._refreshing:
            return
        index = self.list.row(item)
        name = item.text().split("  (")[0]
        if 0 <= index < len(self.model.poses) and name != self.model.poses[index].name:
            self._attempt("Cannot rename the pose", lambda: self.model.rename_pose(index, name))
            self.refresh()  # the name as the model has it (the old one if refused)

    def _time_edited(self, value: float) -> None:
        index = self.selected()
        if self._refreshing or index is None or value == self.model.poses[index].time:
            return
        name = self.model.poses[index].name
        self._attempt("Cannot move the pose", lambda: self.model.set_pose_time(index, value))
        self._select_name(name)

    # -- the timeline --------------------------------------------------------------------
    def span(self) -> tuple[float, float]:
        poses = self.model.poses
        return (poses[0].time, poses[-1].time) if poses else (0.0, 0.0)

    def time_of(self, step: int) -> float:
        start, stop = self.span()
        return start + (stop - start) * step / _STEPS

    def show_time(self, time: float) -> None:
        """Move the cage to the poses' interpolated cage at ``time`` seconds."""
        if self.model.poses:
            self.model.show_time(time, self.interpolation_name)
            self.time_label.setText(f"{time:.2f} s")

    def _scrub_start(self) -> None:
        if self.model.poses and not self._scrubbing:
            self._scrubbing = True
            self.model.begin_step()  # the whole drag of the slider is one undo step

    def _scrubbed(self, step: int) -> None:
        if not self._refreshing:
            self.show_time(self.time_of(step))

    def _scrub_end(self) -> None:
        if self._scrubbing:
            self._scrubbing = False
            self.model.end_step()

    def toggle_play(self) -> None:
        if self.timer.isActive():
            self._stop()
            return
        if len(self.model.poses) < 2:
            self._error_dialog("Nothing to play", "Keep two poses or more to play between them")
            return
        start, _ = self.span()
        self._play_time = start
        self.model.begin_step()  # one undo step for the whole play
        self.play_button.setText("Pause")
        self._clock.start()
        self.timer.start()

    def _tick(self) -> None:
        start, stop = self.span()
        self._play_time = min(start + self._clock.elapsed() / 1000.0, stop)
        self._set_slider(int(round(_STEPS * (self._play_time - start) / max(stop - start, 1e-12))))
        self.show_time(self._play_time)
        if self._play_time >= stop:
            self._stop()

    def _stop(self) -> None:
        self.timer.stop()
        self.play_button.setText("Play")
        self.model.end_step()

    def _set_slider(self, step: int) -> None:
        self._refreshing = True
        try:
            self.slider.setValue(step)
        finally:
            self._refreshing = False

    # -- following the model -------------------------------------------------------------
    def _on_model(self, event: Any) -> None:
        if event.type in ("poses", "cage"):
            self.refresh()

    def _select_name(self, name: str) -> None:
        for k, pose in enumerate(self.model.poses):
            if pose.name == name:
                self.list.setCurrentRow(k)

    def refresh(self) -> None:
        """Show the model's poses (keeping the selection by name where it can)."""
        current = self.selected()
        keep = self.model.poses[current].name if current is not None and current < len(
            self.model.poses) else None
        self._refreshing = True
        try:
            self.list.clear()
            for pose in self.model.poses:
                item = QtWidgets.QListWidgetItem(f"{pose.name}  ({pose.time:g} s)")
                item.setFlags(item.flags() | QtCore.Qt.ItemFlag.ItemIsEditable)
                self.list.addItem(item)
        finally:
            self._refreshing = False
        if keep is not None:
            self._select_name(keep)
        self._sync_selection()
        has_cage = self.model.cage is not None
        self.keep_button.setEnabled(has_cage)
        n = len(self.model.poses)
        self.slider.setEnabled(n >= 2)
        self.play_button.setEnabled(n >= 2)
        start, stop = self.span()
        self.time_label.setText(f"{n} poses, {start:g} to {stop:g} s" if n else "no pose kept")

    def _sync_selection(self) -> None:
        index = self.selected()
        for button in (self.go_button, self.rename_button, self.delete_button):
            button.setEnabled(index is not None)
        self.time_box.setEnabled(index is not None)
        if index is not None:
            self._refreshing = True
            try:
                self.time_box.setValue(self.model.poses[index].time)
            finally:
                self._refreshing = False

    # -- File > Export animation... ----------------------------------------------------
    def export_animation(self, path: str, *, fps: float = 24.0,
                         size: tuple[int, int] = (800, 600),
                         progress: Callable[[float, str], None] | None = None) -> str:
        """Write the poses' motion to ``path`` as ``hcvis animate`` does (by extension:
        .gif .mp4 .pvd .glb .npz, or a mesh format for one file a frame), ``fps`` frames
        a second over the poses' times; returns what was written.

        Raises
        ------
        hcvis.HcvisInputError
            No pose, no computed field, a format that cannot hold this mesh.
        """
        from ..movie import write_animation

        sequence = self.model.pose_sequence(self.interpolation_name)
        frames = max(2, int(round(sequence.duration * fps)) + 1) if sequence.n_poses > 1 else 1
        name = os.path.splitext(os.path.basename(self.model.mesh_path or "hcvis"))[0]
        return write_animation(path, self.model, sequence, sequence.frame_times(frames),
                               fps=fps, size=size, name=name, progress=progress)

    def ask_export_animation(self) -> str | None:
        """Ask where, then :meth:`export_animation`; errors become the window's dialog."""
        if not self.model.poses:
            self._error_dialog("No pose", "Keep poses first (Poses > Keep pose)")
            return None
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            self, "Export animation", "animation.glb",
            "glTF with morph targets (*.glb);;Movie (*.gif *.mp4);;ParaView series (*.pvd);;"
            "One mesh a frame (*.obj *.ply *.vtp *.vtk *.stl *.off);;Sparse weights (*.npz)")
        if not path:
            return None
        dialog = QtWidgets.QProgressDialog("Exporting the animation...", "Cancel", 0, 1000, self)
        dialog.setWindowModality(QtCore.Qt.WindowModality.WindowModal)
        dialog.setMinimumDuration(300)

        def progress(fraction: float, stage: str) -> None:
            dialog.setValue(int(1000 * max(0.0, min(1.0, fraction))))
            dialog.setLabelText(stage)
            QtWidgets.QApplication.processEvents()
            if dialog.wasCanceled():
                raise Cancelled("the export was cancelled")

        try:
            return self._attempt("Cannot export the animation",
                                 lambda: self.export_animation(path, progress=progress))
        except Cancelled:
            return None  # every writer removes what it had begun (hcvis/_files/atomic.py)
        finally:
            dialog.close()

    def close_panel(self) -> None:
        """Stop playing and stop following the model."""
        if self.timer.isActive():
            self._stop()
        self.model.disconnect(self)
