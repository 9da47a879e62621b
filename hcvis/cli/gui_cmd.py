"""``hcvis gui [SCENE.json | CAGE [MESH] | FIELD [MESH]] [--level S] [--screenshot OUT.png]``.

``hcvis`` with no arguments runs this with no files (the built-in example). Files are
read, and the display is checked, before Qt starts: a bad file or a missing display is
one line on stderr and exit status 2, never a Qt abort.
"""

from __future__ import annotations

import argparse
import os

from ..errors import HcvisInputError
from ..grid import INTERACTIVE_LEVEL
from ._common import add_common_options, check_output, import_window, parse_size, say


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
            "computed. Keys: 1 place mesh vertices, 2 place cage "
            "vertices, 3 drag handles, 4 edges, 5 compute, 6 grid nodes by label, "
            "Ctrl+Z / Ctrl+Shift+Z undo / redo, F1 all keys."
        ),
    )
    parser.add_argument(
        "files", nargs="*", metavar="FILE",
        help="SCENE.json, or CAGE [MESH] (.csv .txt .json .vtp .vtk; 3D: .obj .ply .stl ...), "
        "or FIELD [MESH] (.vti .vtkhdf)",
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
    add_common_options(parser)
    parser.set_defaults(func=run)


def build_model(
    files: list[str], *, level: int | None = None, example: str | None = None
):  # -> tuple[Model, scene_path | None]
    """The model ``hcvis gui FILES`` opens, and the scene file it came from (if any).

    Raises
    ------
    hcvis.HcvisInputError
        For a bad file, too many files, or a bad level (the message names the file).
    """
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
        model = Model(chosen.cage, chosen.mesh, **({"level": level} if level else {}))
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
        model = Model(io.read_cage(first), **({"level": level} if level is not None else {}))
        if mesh is not None:
            model.set_mesh(mesh, path=mesh_path)
    model.dirty = False
    return model, None


def run(args: argparse.Namespace) -> int:
    size = parse_size(args.size, smallest=(200, 200))
    if args.screenshot is not None:
        try:
            check_output(args.screenshot, (".png",), "the picture",
                         inputs={f"FILE {i + 1}": f for i, f in enumerate(args.files)})
        except HcvisInputError as exc:
            raise HcvisInputError(f"--screenshot: {exc}") from None
    model, scene_path = build_model(args.files, level=args.level, example=args.example)
    app = import_window()
    problem = app.display_problem()
    if problem is not None:
        raise HcvisInputError(problem)
    status = app.run(model, screenshot=args.screenshot, scene_path=scene_path, size=size)
    if args.screenshot is not None and status == 0:
        say(args, f"saved {args.screenshot}")
    return status
