"""``hcvis gui [SCENE.json | CAGE [MESH] | FIELD [MESH] | MESH] [--cage CAGE] [--mesh MESH]
[--moved POSED] [--level S] [--screenshot OUT.png]``.

``hcvis`` with no arguments runs this with no files (the built-in example). Files are
read, and the display is checked, before Qt starts: a bad file or a missing display is
one line on stderr and exit status 2, never a Qt abort. One file that is not a valid cage
(or has more vertices than a cage would, :data:`MOST_CAGE_VERTICES`) opens as a mesh
alone; ``--cage`` and ``--mesh`` say which a file is. What opens is not an undo step.
"""

from __future__ import annotations

import argparse
import os

from ..errors import HcvisInputError
from ..grid import INTERACTIVE_LEVEL
from ._common import add_common_options, check_output, import_window, parse_size, say
from .render_cmd import add_view_options, view_options


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "gui",
        help="open the window: draw a cage and a mesh, compute, drag handles",
        description=(
            "Open the hcvis window. With no file: the built-in 'figure' example. With a "
            "scene file (.json written by the window): that scene. With a cage (and "
            "optionally a mesh to deform): its field is computed straight away and "
            "vertex 0's coordinate is shown. With a field saved by 'hcvis compute' "
            "(.vti, .vtkhdf; and optionally a mesh): its cage and coordinates, nothing "
            "computed. With one file that is not a valid cage: that mesh alone (Cage > Make "
            "cage around mesh makes a cage for it; in 2D, key 2 draws one); --cage and "
            "--mesh say which file is which. --moved poses the cage. "
            "Keys: 1 place mesh vertices, 2 place cage "
            "vertices, 3 drag handles, 4 edges, 5 compute, 6 grid nodes by label, "
            "Ctrl+Z / Ctrl+Shift+Z undo / redo, F1 all keys."
        ),
    )
    parser.add_argument(
        "files", nargs="*", metavar="FILE",
        help="SCENE.json, or CAGE [MESH] (.csv .txt .json .vtp .vtk; 3D: .obj .ply .stl ...), "
        "or FIELD [MESH] (.vti .vtkhdf), or a MESH alone",
    )
    parser.add_argument(
        "--cage", default=None, metavar="CAGE",
        help="open this file as the cage (with a mesh given as FILE or --mesh)",
    )
    parser.add_argument(
        "--mesh", default=None, metavar="MESH",
        help="open this file as the mesh (alone, or with the cage given as FILE or --cage)",
    )
    parser.add_argument(
        "--moved", default=None, metavar="POSED",
        help="a posed cage to open the cage in: same vertices, same order "
        "(.csv .txt .json .vtp .vtk; 3D: .obj .ply .stl ...)",
    )
    parser.add_argument(
        "--level", type=int, default=None, metavar="S",
        help="grid level: 2**S cells along the cage's longest side "
             f"(default {INTERACTIVE_LEVEL}, or the scene's)",
    )
    parser.add_argument(
        "--example", default=None, metavar="NAME",
        help="open a built-in example instead of a file (figure, horseshoe, simple)",
    )
    parser.add_argument(
        "--screenshot", default=None, metavar="OUT.png",
        help="open, compute, save a picture of the window and exit",
    )
    parser.add_argument(
        "--size", default="1200x800", metavar="WxH", help="window size in pixels (1200x800)"
    )
    add_view_options(parser)
    add_common_options(parser)
    parser.set_defaults(func=run)


#: One file with more vertices than this opens as a mesh without being checked as a cage
#: (a field has a column per cage vertex: cages have tens to hundreds).
MOST_CAGE_VERTICES = 1000


def build_model(
    files: list[str],
    *,
    level: int | None = None,
    example: str | None = None,
    cage: str | None = None,
    mesh: str | None = None,
    moved: str | None = None,
):  # -> tuple[Model, scene_path | None]
    """The model ``hcvis gui FILES`` opens, and the scene file it came from (if any).

    What it opens is where the model starts: nothing to undo, nothing unsaved.

    Parameters
    ----------
    files : list of str
        ``[]``, ``[SCENE]``, ``[CAGE]``, ``[CAGE, MESH]``, ``[FIELD]``, ``[FIELD, MESH]``
        or ``[MESH]`` (one file that is not a valid cage).
    level, example : keyword-only
    cage, mesh : str, keyword-only, optional
        Files named as the cage and as the mesh (``--cage``, ``--mesh``).
    moved : str, keyword-only, optional
        A posed cage (``--moved``), matched to the cage vertex for vertex.

    Raises
    ------
    hcvis.HcvisInputError
        For a bad file, too many files, or a bad level (the message names the file).
    """
    files = list(files)
    if cage is not None:
        if len(files) > 1 or (files and mesh is not None):
            raise HcvisInputError("with --cage, give at most the mesh besides (as FILE or --mesh)")
        files = [cage, *files, *([mesh] if mesh is not None else [])]
        mesh = None
    elif mesh is not None:
        if len(files) > 1:
            raise HcvisInputError("with --mesh, give at most the cage besides (as FILE or --cage)")
        if not files:
            return _posed(_mesh_alone(mesh, None, level=level), moved), None
        files.append(mesh)
        mesh = None
    elif len(files) == 1 and example is None:
        alone = _mesh_not_cage(files[0])
        if alone is not None:
            return _posed(_mesh_alone(files[0], alone, level=level), moved), None
    model, scene_path = _build(files, level=level, example=example)
    return _posed(model, moved), scene_path


def _mesh_not_cage(path: str):
    """The mesh in ``path`` when the one file given opens as a mesh (not a scene or a
    field, and not a valid cage or too big for one), else ``None``."""
    from .. import io

    if not os.path.exists(path):
        raise HcvisInputError(f"{path}: no such file")
    if io.is_scene_file(path) or path.lower().endswith((".vti", ".vtkhdf")):
        return None
    try:
        mesh = io.read_mesh(path)
    except HcvisInputError:
        return None  # not a mesh either: the cage reader says what is wrong
    if mesh.n_points > MOST_CAGE_VERTICES:
        return mesh
    try:
        io.read_cage(path)
    except HcvisInputError:
        return mesh
    return None


def _mesh_alone(path: str, mesh, *, level: int | None):
    """A model of the mesh in ``path`` (``mesh``, when already read) and no cage."""
    from .. import io
    from ..model import Model

    if not os.path.exists(path):
        raise HcvisInputError(f"{path}: no such file")
    model = Model(level=INTERACTIVE_LEVEL if level is None else level)
    model.set_mesh(io.read_mesh(path) if mesh is None else mesh, path=os.path.abspath(path))
    return model


def _posed(model, moved: str | None):
    """``model`` with its cage in the pose of the file ``moved``; what opens is where the
    model starts: nothing to undo, nothing unsaved."""
    if moved is not None:
        from .. import io

        if model.cage is None:
            raise HcvisInputError("--moved needs a cage to pose: give a cage or a scene")
        model.set_moved(io.read_moved_cage(moved, model.cage))
    model.clear_history()
    model.mark_saved()
    return model


def _build(files: list[str], *, level: int | None, example: str | None):
    """The model of the example, a scene, a cage or a field (and a mesh)."""
    from .. import io
    from ..model import Model

    if len(files) > 2:
        raise HcvisInputError(
            f"give a scene, or a cage and optionally a mesh: got {len(files)} files"
        )
    if example is not None and files:
        raise HcvisInputError("give either --example or files, not both")
    if not files:
        from .. import examples

        if example is not None and example not in examples.names():
            raise HcvisInputError(
                f"unknown example {example!r}: choose one of {', '.join(examples.names())}"
            )
        chosen = examples.load(example or "figure")
        model = Model(chosen.cage, chosen.mesh, level=level or INTERACTIVE_LEVEL)
        model.dirty = False
        return model, None
    first = files[0]
    if not os.path.exists(first):
        raise HcvisInputError(f"{first}: no such file")
    if io.is_scene_file(first):
        if len(files) > 1:
            raise HcvisInputError(f"{first} is a scene file: give no mesh after it")
        model = Model.from_scene_file(io.read_scene(first))
        if level is not None:
            model.level = level
            model.dirty = False
        return model, os.path.abspath(first)
    mesh = None
    mesh_path = None
    if len(files) == 2:
        mesh_path = os.path.abspath(files[1])
        mesh = io.read_mesh(files[1])
    if first.lower().endswith((".vti", ".vtkhdf")):
        from ..field import CoordinateField

        if level is not None:
            raise HcvisInputError(f"{first} is a field of its own level: give no --level")
        field = CoordinateField.load(first)
        model = Model(field.cage, level=field.level, family=field.family)
        if mesh is not None:
            model.set_mesh(mesh, path=mesh_path)  # bound once, with the field below
        model.set_field(field)
    else:
        model = Model(io.read_cage(first), level=INTERACTIVE_LEVEL if level is None else level)
        if mesh is not None:
            model.set_mesh(mesh, path=mesh_path)
    model.dirty = False
    return model, None


def run(args: argparse.Namespace) -> int:
    size = parse_size(args.size, smallest=(200, 200))
    if args.screenshot is not None:
        try:
            inputs = {f"FILE {i + 1}": f for i, f in enumerate(args.files)}
            inputs.update({"--cage": args.cage, "--mesh": args.mesh, "--moved": args.moved})
            check_output(args.screenshot, (".png",), "the picture", inputs=inputs)
        except HcvisInputError as exc:
            raise HcvisInputError(f"--screenshot: {exc}") from None
    model, scene_path = build_model(args.files, level=args.level, example=args.example,
                                    cage=args.cage, mesh=args.mesh, moved=args.moved)
    if model.dim is not None:
        shown = args.files[0] if args.files else (args.cage or "the example")
        asked = view_options(args, model, shown)
        if asked:
            dirty = model.dirty
            model.set_view(**asked)  # what is looked at: the scene itself is unchanged
            model.dirty = dirty
    app = import_window()
    problem = app.display_problem()
    if problem is not None:
        raise HcvisInputError(problem)
    status = app.run(model, screenshot=args.screenshot, scene_path=scene_path, size=size)
    if args.screenshot is not None and status == 0:
        say(args, f"saved {args.screenshot}")
    return status
