"""``hcvis cage MESH -o CAGE [--vertices N] [--offset D] [--level S]``: make a cage."""

from __future__ import annotations

import argparse
import math
import time

from ..errors import HcvisInputError
from ..io import JSON_EXTENSIONS, MESH_EXTENSIONS, TEXT_EXTENSIONS
from ._common import add_common_options, check_output, progress_printer, say

_SURFACE_EXTENSIONS = tuple(e for e in MESH_EXTENSIONS if e in (".obj", ".ply", ".stl", ".vtp", ".vtk"))


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a distance, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive distance, got {text}")
    return value


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "cage",
        help="make an enclosing cage around a mesh or point set (2D or 3D)",
        description=(
            "Make a cage around MESH: a simple polygon (2D) or a closed, manifold, "
            "non-self-intersecting triangle surface (3D) that encloses every mesh point "
            "by at least the offset and follows the mesh's limbs. Prints its quality "
            "(distance to the mesh, smallest angle). Example: "
            "hcvis cage data/3d/limbs_character.obj -o cage.obj --vertices 200"
        ),
    )
    parser.add_argument(
        "mesh", metavar="MESH",
        help="the mesh or points: .vtp .vtk .vtu .obj .ply .stl, or 2D points as .csv/.txt/.json",
    )
    parser.add_argument(
        "-o", "--output", required=True, metavar="CAGE",
        help="where to write the cage: 2D .csv .txt .json .vtp .vtk; 3D .obj .ply .stl .vtp .vtk .json",
    )
    parser.add_argument(
        "--vertices", type=int, default=None, metavar="N",
        help="about how many cage vertices (default 40 in 2D, 200 in 3D)",
    )
    parser.add_argument(
        "--offset", type=_positive_float, default=None, metavar="D",
        help="least distance from the mesh to the cage (default 2%% of the mesh's diagonal)",
    )
    parser.add_argument(
        "--level", type=int, default=None, metavar="S",
        help="voxel grid: 2**S cells along the mesh's longest side (default: from the offset)",
    )
    add_common_options(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..autocage import cage_quality, make_cage, mesh_points
    from ..io import read_mesh, write_cage

    # never over the mesh (#24: `hcvis cage MESH -o MESH` replaced it and exited 0, also
    # through a symbolic or hard link)
    check_output(args.output, TEXT_EXTENSIONS + JSON_EXTENSIONS + MESH_EXTENSIONS, "a cage",
                 inputs={"MESH": args.mesh})
    if args.vertices is not None and args.vertices < 3:
        raise HcvisInputError(f"--vertices must be at least 3, got {args.vertices}")
    mesh = read_mesh(args.mesh)
    if mesh_points(mesh)[2] == 3:
        check_output(args.output, JSON_EXTENSIONS + _SURFACE_EXTENSIONS, "a 3D cage")
    start = time.perf_counter()
    cage = make_cage(
        mesh, n_vertices=args.vertices, offset=args.offset, level=args.level,
        progress=progress_printer(args),
    )
    seconds = time.perf_counter() - start
    write_cage(cage, args.output)
    quality = cage_quality(cage, mesh)
    kind = "polygon" if cage.dim == 2 else f"surface of {len(cage.triangles)} triangles"
    say(args, f"{args.output}: a {cage.dim}D cage ({kind}) made in {seconds:.2f} s")
    say(args, f"  {quality.summary()}")
    return 0
