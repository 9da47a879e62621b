"""``hcvis render CAGE_OR_SCENE [options] -o OUT.png``: a picture, off screen.

CAGE_OR_SCENE is a cage file, a scene file written by the window (its mesh, moved
cage and view settings are used unless an option says otherwise), a field saved by
``hcvis compute`` (``.vti``: nothing is recomputed unless ``--level``/``--family``
ask for another field), or the name of a built-in example. Needs no display: without
one, VTK renders through EGL.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

from ..errors import HcvisInputError
from ..field import FAMILIES
from ..grid import INTERACTIVE_LEVEL
from ..view import MESH_COLOURINGS, MODES, UP_AXES, VIEWPOINTS
from ._common import add_common_options, check_output, parse_size, progress_printer, say


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "render",
        help="draw a coordinate field (and mesh) off screen and save it as .png",
        description=(
            "Draw the coordinate of one cage vertex as a colour map with isolines, the "
            "cage and the mesh (deformed when --moved is given), and save the picture. "
            "Works without a display. Example: hcvis render data/figure.json --vertex 5 "
            "-o figure.png"
        ),
    )
    parser.add_argument(
        "source", metavar="CAGE_OR_SCENE",
        help="a cage (.csv .txt .json .vtp .vtk; 3D also .obj .ply .stl .off), a scene file "
        "(.json), a field (.vti, .vtkhdf) "
        "or a built-in example name (figure, horseshoe, simple)",
    )
    parser.add_argument("--mesh", metavar="MESH", help="a mesh to draw (and deform)")
    parser.add_argument(
        "--moved", metavar="MOVED",
        help="the moved cage: the same vertices in the same order (any cage/point format)",
    )
    parser.add_argument("--rest", action="store_true",
                        help="draw the rest cage even if the scene has a moved one")
    add_picture_options(parser)
    add_view_options(parser)
    parser.add_argument("--level", type=int, metavar="S",
                        help="grid level: 2**S cells along the cage's longest side "
                             f"(default {INTERACTIVE_LEVEL})")
    parser.add_argument("--family", choices=FAMILIES,
                        help="coordinate family (default harmonic)")
    parser.add_argument("-o", "--output", required=True, metavar="OUT.png",
                        help="the picture to write")
    add_common_options(parser)
    parser.set_defaults(func=run)


def add_picture_options(parser: argparse.ArgumentParser, *, default_size: str = "1200x900") -> None:
    """The options that say what a picture shows (``render``, and ``animate``'s movies)."""
    parser.add_argument("--vertex", type=int, metavar="K",
                        help="the cage vertex whose coordinate is drawn (default 0)")
    parser.add_argument("--cmap", metavar="NAME",
                        help="colour map: any matplotlib name (default viridis)")
    parser.add_argument(
        "--isolines", metavar="N|V1,V2,...",
        help="N evenly spaced isolines (default 10), or the values, e.g. 0.1,0.5; 0 for none",
    )
    parser.add_argument(
        "--isosurfaces", metavar="N|V1,V2,...",
        help="3D: N isosurfaces of the coordinate spread over its colour range, or their "
        "values (between 0 and 1, e.g. 0.05,0.1,0.2), drawn instead of the slices",
    )
    parser.add_argument(
        "--up", choices=UP_AXES,
        help="3D: the model's up axis; the camera looks from the front with it up "
        "(default y, the OBJ/glTF convention, or the scene file's)",
    )
    parser.add_argument("--mode", choices=MODES,
                        help="what the colours show: one coordinate (default), the dominant "
                        "vertex, or the partition-of-unity error")
    parser.add_argument("--mesh-colouring", choices=MESH_COLOURINGS,
                        help="colour the mesh by what the moved cage did to it: how far "
                        "each point moved, each face's area ratio or its angle change "
                        "(default none)")
    parser.add_argument("--labels", action="store_true",
                        help="draw the grid nodes coloured by label")
    parser.add_argument("--no-edges", action="store_true", help="hide the mesh's edges")
    parser.add_argument("--numbers", action="store_true",
                        help="write each cage vertex's index beside it (to choose --vertex)")
    parser.add_argument("--size", default=default_size, metavar="WxH",
                        help=f"picture size in pixels (default {default_size})")


def add_view_options(parser: argparse.ArgumentParser) -> None:
    """``--view``, ``--azimuth`` and ``--elevation`` (3D; ``render`` and ``gui``)."""
    parser.add_argument(
        "--view", choices=VIEWPOINTS, metavar="VIEW",
        help="3D: where the camera looks from: " + ", ".join(VIEWPOINTS)
        + " (named from the front by the up axis, as Blender's numpad views; default "
        "front, or the scene file's)",
    )
    parser.add_argument("--azimuth", type=float, metavar="DEG",
                        help="3D: then turn the camera DEG degrees about the view's up "
                        "(positive: to the right)")
    parser.add_argument("--elevation", type=float, metavar="DEG",
                        help="3D: and raise it DEG degrees (-90 to 90; positive: from above)")


def view_options(args: argparse.Namespace, model, source: str) -> dict:
    """The view settings ``--view``/``--azimuth``/``--elevation`` ask for (checked: 3D only)."""
    asked = {name: value for name, value in (("viewpoint", args.view), ("azimuth", args.azimuth),
                                             ("elevation", args.elevation)) if value is not None}
    if asked and model.dim == 2:
        option = {"viewpoint": "--view", "azimuth": "--azimuth", "elevation": "--elevation"}[next(iter(asked))]
        raise HcvisInputError(f"{option} is for 3D cages; {source} is a 2D cage")
    return asked


def parse_isolines(text: str, *, option: str = "--isolines") -> int | list[float]:
    """``"10"`` -> 10, ``"0.2,0.5"`` -> [0.2, 0.5]."""
    from ..view import parse_levels

    return parse_levels(text, what=option)


def check_png_output(path: str, inputs: dict[str, str | None] | None = None) -> None:
    """Fail before any work if ``path`` cannot take a PNG picture."""
    check_output(path, (".png",), "the picture", inputs=inputs)


def use_offscreen_rendering_without_display() -> None:
    """Pick VTK's EGL window when there is no display (before any window is made)."""
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


def load_model(source: str):
    """A :class:`hcvis.model.Model` from a cage, scene or field file or an example name."""
    from .. import io
    from ..field import CoordinateField
    from ..model import Model

    if os.path.exists(source):
        if os.path.isdir(source):
            raise HcvisInputError(f"{source}: is a folder, not a cage, scene or field file")
        if source.lower().endswith((".vti", ".vtkhdf")):
            field = CoordinateField.load(source)
            model = Model(field.cage, level=field.level, family=field.family)
            model.set_field(field)
            return model
        if io.is_scene_file(source):
            return scene_model(source)
        return Model(io.read_cage(source))
    from .. import examples

    if source in examples.names():
        example = examples.load(source)
        return Model(example.cage, example.mesh)
    raise HcvisInputError(f"{source}: no such file, nor an example name ({', '.join(examples.names())})")


def scene_model(path: str):
    """The :class:`hcvis.model.Model` of a scene file, every setting checked.

    The one validation of a scene's settings (level, family, isolines, selected
    vertex, colour map, ...) for ``render``, ``info`` and the window: the model's own.

    Raises
    ------
    hcvis.HcvisInputError
        Naming ``path`` and the setting.
    """
    from .. import io
    from ..model import Model

    scene = io.read_scene(path)
    try:
        return Model.from_scene_file(scene)
    except HcvisInputError as exc:
        message = str(exc)
        raise type(exc)(message if message.startswith(f"{path}:") else f"{path}: {message}") from None


def parse_picture_levels(args: argparse.Namespace) -> tuple:
    """``(isolines, isosurfaces)`` from ``--isolines`` / ``--isosurfaces`` (None when not given)."""
    isolines = parse_isolines(args.isolines) if args.isolines is not None else None
    isosurfaces = (parse_isolines(args.isosurfaces, option="--isosurfaces")
                   if args.isosurfaces is not None else None)
    return isolines, isosurfaces


def picture_view(args: argparse.Namespace, model, source: str, *, isolines, isosurfaces) -> dict:
    """The view settings the picture options ask for (checked by ``model.set_view``).

    Raises
    ------
    hcvis.HcvisInputError
        A 3D-only option (``--isosurfaces``, ``--up``) with a 2D cage.
    """
    if model.cage.dim == 2:
        for option, value in (("--isosurfaces", isosurfaces), ("--up", args.up)):
            if value is not None:
                raise HcvisInputError(f"{option} is for 3D cages; {source} is a 2D cage")
    view = view_options(args, model, source)
    if args.vertex is not None:
        view["selected_vertex"] = args.vertex
    if args.cmap is not None:
        view["cmap"] = args.cmap
    if isolines is not None:
        view["isolines"] = isolines
    if isosurfaces is not None:
        view["isosurfaces"] = isosurfaces
    if args.up is not None:
        view["up"] = args.up
    if args.mode is not None:
        view["mode"] = args.mode
    if args.mesh_colouring is not None:
        view["mesh_colouring"] = args.mesh_colouring
    if args.labels:
        view["show_labels"] = True
    if args.no_edges:
        view["show_edges"] = False
    if args.numbers:
        view["show_vertex_numbers"] = True
    return view


def run(args: argparse.Namespace) -> int:
    """Draw the picture; each warning on the way is one line on stderr."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            return _run(args)
        finally:
            shown = set()
            for warning in caught:
                text = str(warning.message).strip().splitlines()[0] if str(warning.message).strip() else ""
                if text and text not in shown and not getattr(args, "quiet", False):
                    shown.add(text)
                    print(f"hcvis render: warning: {text}", file=sys.stderr)


def _run(args: argparse.Namespace) -> int:
    from .. import io
    from ..scene import render_png

    check_png_output(args.output, {"CAGE_OR_SCENE": args.source, "--mesh": args.mesh, "--moved": args.moved})
    size = parse_size(args.size)
    isolines, isosurfaces = parse_picture_levels(args)
    model = load_model(args.source)
    if args.mesh is not None:
        model.set_mesh(io.read_mesh(args.mesh), path=args.mesh)
    if args.moved is not None:
        model.set_moved(io.read_moved_cage(args.moved, model.cage))
    elif args.rest:
        model.reset_moved()
    view = picture_view(args, model, args.source, isolines=isolines, isosurfaces=isosurfaces)
    model.set_view(**view)  # checks every value before anything is computed
    if args.mesh_colouring not in (None, "none") and not model.is_moved:
        raise HcvisInputError(
            f"--mesh-colouring {args.mesh_colouring} shows what a moved cage did to the mesh, "
            f"and the cage has not moved: give --moved POSED (or a scene with a moved cage)"
        )
    if args.mesh_colouring not in (None, "none") and model.mesh is None:
        raise HcvisInputError(f"--mesh-colouring {args.mesh_colouring} needs a mesh: give --mesh MESH")
    if args.level is not None:
        model.level = args.level
    if args.family is not None:
        model.family = args.family
    field = model.field
    if (field is None or model.field_stale or field.level != model.level
            or field.family != model.family):
        model.compute(progress=progress_printer(args))
    use_offscreen_rendering_without_display()
    render_png(model, args.output, size=size)
    field = model.field
    shown = {
        "coordinate": f"{field.family} coordinate of vertex {model.view.selected_vertex} "
                      f"of {field.n_vertices}",
        "dominant": f"dominant vertex of {field.n_vertices} ({field.family})",
        "pou-error": f"partition-of-unity error of {field.n_vertices} {field.family} "
                     f"coordinates (largest {field.diagnostics().partition_of_unity_error:.1e})",
    }[model.view.mode]
    if model.cage.dim == 3 and model.view.mode == "coordinate" and model.view.isosurfaces:
        setting = model.view.isosurfaces
        shown += (f", {setting} isosurfaces" if isinstance(setting, int)
                  else f", isosurfaces at {', '.join(f'{v:g}' for v in setting)}")
    say(args, f"wrote {args.output}: {shown}, level {field.level}"
              + (", moved cage" if model.is_moved else ""))
    return 0
