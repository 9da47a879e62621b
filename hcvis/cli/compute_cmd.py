"""``hcvis compute CAGE [--level S] [--family F] -o FIELD.vti``: compute and save a field."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import time

from ..errors import HcvisInputError
from ..field import FAMILIES, CoordinateField
from ..grid import DEFAULT_LEVEL
from ._common import add_common_options, check_output, progress_printer, say


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "compute",
        help="compute the coordinates of a cage and save them as a .vti field",
        description=(
            "Compute the coordinates of every cage vertex on a grid around CAGE and save "
            "them (with the cage) as a VTK image. Example: "
            "hcvis compute data/figure_cage.csv --level 8 -o figure.vti"
        ),
    )
    parser.add_argument(
        "cage", metavar="CAGE",
        help="the cage: .csv/.txt (x, y a line), .json, .vtp/.vtk polyline; 3D: .obj .ply .stl ...",
    )
    parser.add_argument(
        "--level", type=int, default=DEFAULT_LEVEL, metavar="S",
        help=f"grid level: 2**S cells along the cage's longest side (default {DEFAULT_LEVEL})",
    )
    parser.add_argument(
        "--family", choices=FAMILIES, default="harmonic",
        help="coordinate family (default harmonic)",
    )
    parser.add_argument(
        "-o", "--output", required=True, metavar="FIELD.vti|.vtkhdf",
        help="where to save the field: .vti, or .vtkhdf (VTK HDF5 image, for large 3D "
        "fields: written and read a slab at a time; ParaView opens both)",
    )
    parser.add_argument(
        "--precision", choices=("float32", "float64"), default=None,
        help="how coordinates are stored (default float32 in 3D, float64 in 2D)",
    )
    parser.add_argument(
        "--memory", type=float, default=None, metavar="GB",
        help="use at most this much memory (default: what is available)",
    )
    cluster = parser.add_mutually_exclusive_group()
    cluster.add_argument(
        "--workers", type=int, default=None, metavar="N",
        help="solve the column blocks on a local Dask cluster of N worker processes "
        "(3D; needs pip install 'hcvis[dask]')",
    )
    cluster.add_argument(
        "--scheduler", default=None, metavar="ADDRESS",
        help="solve the column blocks on the Dask cluster at ADDRESS (tcp://host:port)",
    )
    add_common_options(parser)
    parser.set_defaults(func=run)


@contextlib.contextmanager
def _dask_client(args: argparse.Namespace, cage):
    """The Dask client --workers / --scheduler ask for (None: solve in-process)."""
    if args.workers is None and args.scheduler is None:
        yield None
        return
    if cage.dim != 3:
        raise HcvisInputError("--workers and --scheduler solve 3D cages; 2D solves in-process")
    from .._engine.dask import require_distributed, local_client

    distributed = require_distributed()
    if args.workers is not None:
        if args.workers < 1:
            raise HcvisInputError(f"--workers must be at least 1, got {args.workers}")
        client = local_client(args.workers)
    else:
        try:
            client = distributed.Client(args.scheduler, timeout=10)
        except Exception as exc:  # noqa: BLE001 - OSError, TimeoutError, ValueError; an
            # ImportError for ucx://, TypeError and others for tls:// without certificates (#24)
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise HcvisInputError(f"--scheduler {args.scheduler}: cannot connect ({reason})") from None
    try:
        yield client
    finally:
        cluster = client.cluster if args.workers is not None else None
        client.close()
        if cluster is not None:
            cluster.close()


def run(args: argparse.Namespace) -> int:
    from .. import coordinate_field
    from ..io import read_cage

    check_output(args.output, (".vti", ".vtkhdf"), "a field", inputs={"CAGE": args.cage})
    if args.memory is not None and not (math.isfinite(args.memory) and args.memory > 0):
        raise HcvisInputError(f"--memory must be a positive, finite number of GB, got {args.memory}")
    cage = read_cage(args.cage)
    start = time.perf_counter()
    progress = progress_printer(args)
    field: CoordinateField
    if args.family == "harmonic":
        from ..field import harmonic_field

        with _dask_client(args, cage) as client:
            field = harmonic_field(
                cage, level=args.level, precision=args.precision, output=args.output,
                memory_limit=None if args.memory is None else args.memory * 1e9,
                client=client, progress=progress,
            )
    else:
        field = coordinate_field(cage, family=args.family, level=args.level, progress=progress)
    seconds = time.perf_counter() - start
    field.save(args.output)
    diag = field.diagnostics()
    dims = "x".join(str(d) for d in field.grid.dimensions[: cage.dim])
    say(
        args,
        f"{args.output}: {field.family} coordinates of {cage.n_vertices} cage vertices, "
        f"level {field.level} (grid {dims}), {seconds:.2f} s; partition of unity error "
        f"{diag.partition_of_unity_error:.1e}, linear reproduction error "
        f"{diag.linear_reproduction_error:.1e}",
    )
    if diag.solve_text():
        say(args, f"  {diag.solve_text()}")
    if diag.warning is not None:
        print(f"hcvis compute: {diag.warning}", file=sys.stderr)
    return 0
