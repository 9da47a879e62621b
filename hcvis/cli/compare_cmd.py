"""``hcvis compare CAGE [--families F1,F2[,F3]] [--mesh M] [--moved MOVED] [--vertex K]
[--level S] -o OUT.png``.

Draws two or three coordinate families (default harmonic beside mean value) of the same
cage vertex side by side, off screen. In 2D the region where a mean value or Green
coordinate is negative is filled in pink and bounded by its zero line in orange; in 3D
each side shows its slices or isosurfaces and the renderers share one camera. With
``--mesh`` and ``--moved`` every side shows the mesh deformed by its family. CAGE is a
cage file (2D or 3D), a scene file written by the window (its cage, mesh, moved cage and
vertex are used unless given here), or the name of a built-in example
(``hcvis.examples.names()``). One line per family is printed: smallest and largest
coordinate, share of negative weights, largest angle distortion of the posed mesh.
"""

from __future__ import annotations

import argparse
import os

from ..errors import HcvisInputError
from ..grid import INTERACTIVE_LEVEL
from ._common import add_common_options, check_output, parse_size, progress_printer, say


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "compare",
        help="picture: coordinate families side by side (negative regions outlined)",
        description=(
            "Draw two or three coordinate families (--families; default harmonic and "
            "mean value) of one cage vertex side by side and save the picture. In 2D, "
            "where a mean value or Green coordinate is negative (in concave cages) it is "
            "filled pink, bounded by its zero line in orange; harmonic coordinates are "
            "never negative. 3D cages are drawn with one camera for every side. With "
            "--mesh (and --moved) each side shows the mesh deformed by its family."
        ),
    )
    parser.add_argument(
        "--families", default=None, metavar="F1,F2[,F3]",
        help="two or three of harmonic, mean-value, green, left to right "
        "(default harmonic,mean-value)",
    )
    parser.add_argument(
        "cage", metavar="CAGE",
        help="a cage file (2D: .csv .txt .json .vtp .vtk; 3D: .obj .ply .stl .off and "
        "VTK), a scene file (.json) or a built-in example name",
    )
    parser.add_argument("--mesh", default=None, metavar="MESH", help="a mesh to deform")
    parser.add_argument(
        "--moved", default=None, metavar="MOVED",
        help="the moved cage: same vertices in the same order (any cage format)",
    )
    parser.add_argument(
        "--vertex", type=int, default=None, metavar="K",
        help="the cage vertex whose coordinate is shown (default 0, or the scene's)",
    )
    parser.add_argument(
        "--level", type=int, default=None, metavar="S",
        help="grid level: 2**S cells along the cage's longest side "
             f"(default {INTERACTIVE_LEVEL}, or the scene's)",
    )
    parser.add_argument(
        "--size", default="1600x800", metavar="WxH", help="picture size in pixels (1600x800)"
    )
    parser.add_argument(
        "-o", "--output", required=True, metavar="OUT.png", help="the picture to write"
    )
    add_common_options(parser)
    parser.set_defaults(func=run)


def _load(args: argparse.Namespace):
    """(cage, mesh, moved, vertex, level) from CAGE and the options."""
    from .. import io

    mesh = moved = None
    vertex = level = None
    source = args.cage
    if os.path.exists(source):
        if io.is_scene_file(source):
            scene = io.read_scene(source)
            cage, mesh, moved = scene.cage, scene.mesh, scene.moved_vertices
            vertex, level = scene.selected_vertex, scene.level
        else:
            cage = io.read_cage(source)
    else:
        from .. import examples

        if source not in examples.names():
            raise HcvisInputError(
                f"{source}: no such file or an example name ({', '.join(examples.names())})"
            )
        example = examples.load(source)
        cage, mesh = example.cage, example.mesh
    if args.mesh is not None:
        mesh = io.read_mesh(args.mesh)
    if args.moved is not None:
        moved = io.read_moved_cage(args.moved, cage)
    if args.vertex is not None:
        vertex = args.vertex
    if args.level is not None:
        level = args.level
    vertex = 0 if vertex is None else vertex
    if not 0 <= vertex < cage.n_vertices:
        raise HcvisInputError(
            f"--vertex {vertex}: the cage has vertices 0 to {cage.n_vertices - 1}"
        )
    return cage, mesh, moved, vertex, INTERACTIVE_LEVEL if level is None else level


def run(args: argparse.Namespace) -> int:
    output = args.output
    check_output(output, (".png",), "the picture",
                 inputs={"CAGE": args.cage, "--mesh": args.mesh, "--moved": args.moved})
    size = parse_size(args.size, smallest=(64, 32))
    from ..compare import FAMILY_TITLES, check_families

    families = check_families(args.families)
    cage, mesh, moved, vertex, level = _load(args)
    from ..grid import check_level

    level = check_level(level, cage.dim)
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    from ..compare import render_comparison_png

    comparison = render_comparison_png(
        cage, output, vertex=vertex, level=level, mesh=mesh, moved_vertices=moved,
        size=size, progress=progress_printer(args), families=families,
    )
    fields = {family: field for family, field in comparison.fields.items() if field is not None}
    # rounded as printed, and + 0.0 so that a rounding-level -5e-18 is not "-0.0000"
    smallest = ", ".join(
        f"{FAMILY_TITLES[family].replace(' coordinates', '')} "
        f"{round(float(_nanmin(fields[family].coordinate(vertex))), 4) + 0.0:.4f}"
        for family in families
    )
    outlined = next((f for f in families if f != "harmonic"), None)
    negative = ""
    if outlined is not None:
        negative = (f" (negative on {100 * comparison.negative_fraction(outlined):.1f}% of "
                    f"the inside nodes for {FAMILY_TITLES[outlined].replace(' coordinates', '')})")
    say(args, f"wrote {output}: vertex {vertex}, level {level}; smallest coordinate "
              f"{smallest}{negative}")
    for family in families:
        numbers = comparison.summary(family)
        low, high = (round(numbers[k], 4) + 0.0 for k in ("min", "max"))  # no "-0.0000"
        line = (f"  {FAMILY_TITLES[family]}: min {low:.4f}, max {high:.4f}, "
                f"{100 * numbers['negative_share']:.1f}% of weights < 0")
        if numbers["max_angle_distortion"] == numbers["max_angle_distortion"]:  # not NaN
            line += f", largest angle distortion {numbers['max_angle_distortion']:.2f} deg"
        say(args, line)
    return 0


def _nanmin(values):
    import numpy as np

    values = values[~np.isnan(values)]
    return values.min() if values.size else float("nan")
