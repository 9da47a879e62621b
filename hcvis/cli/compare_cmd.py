"""``hcvis compare CAGE [--mesh M] [--moved MOVED] [--vertex K] [--level S] -o OUT.png``.

Draws harmonic coordinates (left) beside mean value coordinates (right) of the same
cage vertex, off screen, with the region where the mean value coordinate is negative
filled in pink and its zero line in orange; with ``--mesh`` and ``--moved`` both sides
show the mesh deformed by their family. CAGE is a cage file, a scene file written by
the window (its cage, mesh, moved cage and vertex are used unless given here), or the
name of a built-in example (``hcvis.examples.names()``).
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
        help="picture: harmonic beside mean value coordinates (negative region outlined)",
        description=(
            "Draw harmonic coordinates (left) and mean value coordinates (right) of one "
            "cage vertex side by side and save the picture. Where the mean value "
            "coordinate is negative (in concave cages) it is filled pink, bounded by its "
            "zero line in orange; harmonic coordinates are never negative. With --mesh "
            "(and --moved) each side shows the mesh deformed by its family."
        ),
    )
    parser.add_argument(
        "cage", metavar="CAGE",
        help="a 2D cage file (.csv .txt .json .vtp .vtk), a scene file (.json) or a "
        "built-in example name (figure, horseshoe, simple)",
    )
    parser.add_argument("--mesh", default=None, metavar="MESH", help="a 2D mesh to deform")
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
    cage, mesh, moved, vertex, level = _load(args)
    if cage.dim != 2:
        raise HcvisInputError(f"{args.cage}: compare draws 2D cages only (this one is 3D)")
    from ..grid import check_level

    level = check_level(level, cage.dim)
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    from ..compare import render_comparison_png

    comparison = render_comparison_png(
        cage, output, vertex=vertex, level=level, mesh=mesh, moved_vertices=moved,
        size=size, progress=progress_printer(args),
    )
    fields = comparison.fields
    # rounded as printed, and + 0.0 so that a rounding-level -5e-18 is not "-0.0000"
    harmonic_min = round(float(_nanmin(fields["harmonic"].coordinate(vertex))), 4) + 0.0
    mean_value_min = round(float(_nanmin(fields["mean-value"].coordinate(vertex))), 4) + 0.0
    say(args, f"wrote {output}: vertex {vertex}, level {level}; smallest coordinate "
              f"harmonic {harmonic_min:.4f}, mean value {mean_value_min:.4f} "
              f"(negative on {100 * comparison.negative_fraction():.1f}% of the inside nodes)")
    return 0


def _nanmin(values):
    import numpy as np

    values = values[~np.isnan(values)]
    return values.min() if values.size else float("nan")
