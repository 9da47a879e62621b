"""``hcvis deform CAGE MESH --moved MOVED [--level S | --field FIELD.vti] -o OUT``."""

from __future__ import annotations

import argparse
import os
import sys
import warnings

import numpy as np

from ..errors import CageError, HcvisInputError
from ..field import FAMILIES
from ..grid import DEFAULT_LEVEL
from ..io import JSON_EXTENSIONS, MESH_EXTENSIONS, TEXT_EXTENSIONS
from ._common import add_common_options, check_output, progress_printer, say

_MESH_OUTPUTS = TEXT_EXTENSIONS + JSON_EXTENSIONS + MESH_EXTENSIONS


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "deform",
        help="deform a mesh by a moved cage and save it",
        description=(
            "Bind MESH to the coordinates of CAGE (computed, or read with --field) and "
            "write it deformed by the moved cage. Points outside the cage stay where they "
            "are. Example: hcvis deform data/figure_cage.csv data/figure_mesh.vtp "
            "--moved data/figure_moved.csv -o figure_posed.vtp"
        ),
    )
    parser.add_argument("cage", metavar="CAGE", help="the rest cage (formats as for compute)")
    parser.add_argument(
        "mesh", metavar="MESH",
        help="the mesh: .vtp .vtk .vtu .obj .ply .stl, or a polygon as .csv/.txt/.json",
    )
    parser.add_argument(
        "--moved", required=True, metavar="MOVED",
        help="the moved cage: same vertices, same order (.csv .txt .json .vtp .vtk ...)",
    )
    add_field_options(parser)
    parser.add_argument(
        "-o", "--output", default=None, metavar="OUT",
        help="where to write the deformed mesh; its extension picks the format "
        "(default: MESH's name with _deformed, in MESH's format)",
    )
    add_common_options(parser)
    parser.set_defaults(func=run)


def add_field_options(parser: argparse.ArgumentParser) -> None:
    """``--level S | --field FIELD`` and ``--family`` (read by :func:`field_for`)."""
    source = parser.add_mutually_exclusive_group()
    source.add_argument(
        "--level", type=int, default=None, metavar="S",
        help=f"compute the field at this grid level (default {DEFAULT_LEVEL})",
    )
    source.add_argument(
        "--field", default=None, metavar="FIELD.vti|.vtkhdf",
        help="use a field saved by 'hcvis compute' (it must be CAGE's)",
    )
    parser.add_argument(
        "--family", choices=FAMILIES, default=None,
        help="coordinate family when computing (default harmonic); with --field it "
        "must be the field's own",
    )


def default_output(mesh_path: str) -> str:
    stem, ext = os.path.splitext(os.path.basename(mesh_path))
    return os.path.join(os.path.dirname(mesh_path), f"{stem}_deformed{ext.lower() or '.vtp'}")


def field_for(args: argparse.Namespace, cage):
    """The field ``--field`` names (checked against ``cage`` and ``--family``), or one
    computed at ``--level`` (default :data:`hcvis.grid.DEFAULT_LEVEL`) -- for ``deform`` and ``animate``."""
    from .. import CoordinateField, coordinate_field

    if args.field is not None:
        field = CoordinateField.load(args.field)
        if args.family is not None and args.family != field.family:
            raise HcvisInputError(
                f"--family {args.family}: {args.field} holds {field.family} coordinates; "
                f"compute a {args.family} field ('hcvis compute --family {args.family}') "
                "or drop --field"
            )
        if field.cage != cage:
            raise HcvisInputError(
                f"{args.field}: this field was computed for another cage than {args.cage} "
                f"({_how_cages_differ(field.cage, cage)}); compute it again with 'hcvis compute'"
            )
    else:
        level = DEFAULT_LEVEL if args.level is None else args.level
        field = coordinate_field(
            cage, family=args.family or "harmonic", level=level, progress=progress_printer(args)
        )
    return field


def bind_mesh(args: argparse.Namespace, field, mesh):
    """A :class:`hcvis.Deformer` of ``mesh``, its warnings (points outside) on stderr."""
    from ..deform import Deformer

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        deformer = Deformer(field, mesh, progress=progress_printer(args))
    for warning in caught:
        if not getattr(args, "quiet", False):
            print(f"hcvis {args.command}: warning: {warning.message}", file=sys.stderr)
    return deformer


def run(args: argparse.Namespace) -> int:
    from ..io import read_cage, read_mesh, read_moved_cage, read_note, write_mesh

    output = args.output or default_output(args.mesh)
    check_output(output, _MESH_OUTPUTS, "a mesh", inputs={
        "CAGE": args.cage, "MESH": args.mesh, "--moved": args.moved, "--field": args.field,
    })
    cage = read_cage(args.cage)
    mesh = read_mesh(args.mesh)
    moved = read_moved_cage(args.moved, cage)  # same count, same faces, vertex for vertex
    note = read_note(mesh)  # an STL's corners merged into vertices: say how many
    if note:
        say(args, note)

    field = field_for(args, cage)
    deformer = bind_mesh(args, field, mesh)
    posed = deformer.deformed_mesh(moved)
    points = np.asarray(posed.points if hasattr(posed, "points") else posed)
    if not np.isfinite(points).all():
        raise HcvisInputError(
            f"{args.moved}: the deformed mesh has non-finite coordinates; nothing written"
        )
    write_mesh(posed, output)
    say(
        args,
        f"{output}: {deformer.n_points} points deformed by {cage.n_vertices} moved cage "
        f"vertices ({field.family}, level {field.level}); "
        f"{deformer.last_distortion.line()}"
        + (f"; {deformer.outside.size} points outside the cage stayed put"
           if deformer.outside.size else ""),
    )
    return 0


def _how_cages_differ(stored, given) -> str:
    """What tells the field's cage from the given one: the vertex counts, the first
    vertex that moved, or the faces (#24: it said "(150 vertices) ... (150 vertices)")."""
    import numpy as np

    if stored.n_vertices != given.n_vertices or stored.dim != given.dim:
        return f"{stored.n_vertices} vertices in {stored.dim}D against {given.n_vertices} in {given.dim}D"
    moved = np.abs(np.asarray(stored.vertices) - np.asarray(given.vertices)).max(axis=1)
    if moved.max() > 0:
        k = int(np.argmax(moved > 0))
        return (f"both have {given.n_vertices} vertices, but vertex {k} is at "
                f"{tuple(float(f'{v:.6g}') for v in stored.vertices[k])} in the field's cage and at "
                f"{tuple(float(f'{v:.6g}') for v in given.vertices[k])} in the given one")
    return f"both have the same {given.n_vertices} vertices, but other faces"
