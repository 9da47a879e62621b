"""The window is composed (issue #18): its parts are objects handed what they need, not
mixins that reach into each other through ``self``; the actions table names each row's
target and enablement; the menus follow the model's events."""

from __future__ import annotations

import ast
import importlib
import inspect
import os
from pathlib import Path

import pytest

os.environ.setdefault("QT_API", "pyqt6")

ROOT = Path(__file__).resolve().parents[1]
WINDOW = ROOT / "hcvis" / "window"


def _classes():
    """(file name, class, its ast.ClassDef) of every class hcvis/window/*.py defines."""
    for path in sorted(WINDOW.glob("*.py")):
        if path.name == "__init__.py":
            continue
        module = importlib.import_module(f"hcvis.window.{path.stem}")
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.ClassDef):
                yield path.name, getattr(module, node.name), node


def _self_attributes(node: ast.ClassDef) -> tuple[set[str], list[tuple[str, int]]]:
    """The attributes a class's code assigns on ``self``, and those it reads (with the
    line), in every method and the functions nested in them."""
    assigned: set[str] = set()
    read: list[tuple[str, int]] = []
    for sub in ast.walk(node):
        if isinstance(sub, ast.Attribute) and isinstance(sub.value, ast.Name) and sub.value.id == "self":
            if isinstance(sub.ctx, ast.Store):
                assigned.add(sub.attr)
            else:
                read.append((sub.attr, sub.lineno))
    return assigned, read


def _received(node: ast.ClassDef) -> dict[str, str]:
    """``self.name = parameter`` in ``__init__``: attribute name -> the parameter's
    annotation (source text, "" without one)."""
    for item in node.body:
        if isinstance(item, ast.FunctionDef) and item.name == "__init__":
            arguments = item.args.args + item.args.kwonlyargs
            notes = {a.arg: ast.unparse(a.annotation) if a.annotation else "" for a in arguments}
            received = {}
            for sub in ast.walk(item):
                if (isinstance(sub, ast.Assign) and isinstance(sub.value, ast.Name)
                        and sub.value.id in notes):
                    for target in sub.targets:
                        if isinstance(target, ast.Attribute) and isinstance(target.value, ast.Name) \
                                and target.value.id == "self":
                            received[target.attr] = notes[sub.value.id]
            return received
    return {}


def test_the_window_and_its_parts_are_not_mixins():
    classes = list(_classes())
    assert {cls.__name__ for _, cls, _ in classes} >= {
        "MainWindow", "StatusBar", "Computation", "FileCommands", "Menus"}
    for file, cls, node in classes:
        assert len(node.bases) <= 1, f"{file}: {cls.__name__} mixes {len(node.bases)} classes"


def test_no_window_part_uses_self_attributes_it_neither_has_nor_received():
    # A mixin reads attributes that only the class it is mixed into has (the compute
    # mixin read the status bar's progress_bar, the status mixin the compute mixin's
    # _worker): each class here may read on self only what it, its bases (Qt's) or its
    # own code set -- what it was handed in __init__ included.
    problems = []
    for file, cls, node in _classes():
        assigned, read = _self_attributes(node)
        declared = {name for klass in cls.__mro__ for name in getattr(klass, "__annotations__", {})}
        for name, line in read:
            if name not in assigned and name not in declared and not hasattr(cls, name):
                problems.append(f"{file}:{line}: {cls.__name__} reads self.{name}, "
                                "which it neither has nor was handed")
    assert problems == []


def test_a_widget_handed_to_a_part_is_used_only_through_qt():
    # Handing a part the main window as its "parent" widget would let it call the
    # window's own commands (window.use_cage, ...) behind the wiring's back.
    from qtpy import QtWidgets

    from hcvis.window.main import MainWindow

    problems = []
    for file, cls, node in _classes():
        if cls is MainWindow:
            continue
        widgets = {name for name, note in _received(node).items() if "QtWidgets." in note}
        for sub in ast.walk(node):
            if (isinstance(sub, ast.Attribute) and isinstance(sub.value, ast.Attribute)
                    and isinstance(sub.value.value, ast.Name) and sub.value.value.id == "self"
                    and sub.value.attr in widgets
                    and not hasattr(QtWidgets.QMainWindow, sub.attr)):
                problems.append(f"{file}:{sub.lineno}: {cls.__name__} calls "
                                f"self.{sub.value.attr}.{sub.attr}, not a Qt widget's")
    assert problems == []


def test_the_check_finds_a_mixin(tmp_path):
    # the check above, on a part written the old way (planted: it must fail there)
    source = (
        "class ComputeCommands:\n"
        "    def compute(self):\n"
        "        self.progress_bar.show()\n"
        "        self._worker = object()\n"
        "        self.show_message('computing')\n"
    )
    node = ast.parse(source).body[0]
    namespace: dict = {}
    exec(compile(source, "planted", "exec"), namespace)  # noqa: S102 - our own source above
    assigned, read = _self_attributes(node)
    missing = sorted({n for n, _ in read if n not in assigned and not hasattr(namespace["ComputeCommands"], n)})
    assert missing == ["progress_bar", "show_message"]


def test_every_action_row_names_a_target_that_has_its_callback_and_a_real_enablement():
    from hcvis.window.actions import ACTIONS, GROUPS, TARGETS, WindowState
    from hcvis.window.compute import Computation
    from hcvis.window.files import FileCommands
    from hcvis.window.main import MainWindow
    from hcvis.window.poses import PosePanel
    from hcvis.view import ViewSettings

    kinds = {"window": MainWindow, "files": FileCommands, "compute": Computation,
             "poses": PosePanel}
    assert set(kinds) == set(TARGETS)
    state = WindowState(dim=3, has_mesh=True, can_undo=True, can_redo=False, moved=False,
                        computing=False, field_current=True, mode="handles",
                        family="harmonic", view=ViewSettings())
    for spec in ACTIONS:
        target = kinds[spec.target]
        callback = spec.callback or ("set_view_choice" if spec.toggles else None)
        assert callback is not None and callable(getattr(target, callback, None)), spec.id
        if spec.enabled is not None:
            assert isinstance(getattr(state, spec.enabled), bool), spec.id
        if spec.group is not None:
            state.value(GROUPS[spec.group])  # the state the group's check mark shows
        if spec.toggles is not None:
            assert isinstance(getattr(state.view, spec.toggles), bool), spec.id


# -- the menus follow the model ----------------------------------------------------------------
@pytest.mark.gui
def test_the_family_and_level_menus_follow_the_model_without_the_window(qtbot):
    from hcvis.window.main import MainWindow
    import hcvis
    from hcvis.model import Model

    model = Model(hcvis.Cage([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]), level=4)
    model.compute()
    window = MainWindow(model)
    window.confirm_close = False
    qtbot.addWidget(window)
    assert window.actions_by_name["family_harmonic"].isChecked()
    model.family = "mean-value"  # not through the window: a script, the comparison window
    assert window.actions_by_name["family_mean-value"].isChecked()
    assert not window.actions_by_name["family_harmonic"].isChecked()
    assert "5 computes mean-value" in window.status.field_label.full_text
    model.level = 5
    assert "level 5" in window.status.field_label.full_text
    window.shutdown()
