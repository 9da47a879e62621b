"""``hcvis info FILE``: what a file holds (cage, mesh, field or scene), and is it valid."""

from __future__ import annotations

import argparse
import os

import numpy as np

from ..errors import CageError, FileFormatError
from ._common import add_common_options


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "info",
        help="describe a file: kind, vertex count, validity, bounding box, field diagnostics",
        description=(
            "Say what FILE holds: a cage (vertex count, whether it is a valid cage and if "
            "not why), a mesh, a field saved by 'hcvis compute' (level, family, grid, "
            "partition-of-unity and linear-reproduction errors, coordinate range) or a "
            "scene file. An unreadable file is an error (exit status 2). "
            "Example: hcvis info data/figure_cage.csv"
        ),
    )
    parser.add_argument("file", metavar="FILE", help="a cage, mesh, field (.vti, .vtkhdf) or scene (.json)")
    add_common_options(parser)
    parser.set_defaults(func=run)


def _bounds(points: np.ndarray) -> str:
    lower, upper = points.min(axis=0), points.max(axis=0)
    fmt = lambda p: "(" + ", ".join(f"{c:.6g}" for c in p) + ")"  # noqa: E731
    return f"{fmt(lower)} to {fmt(upper)}"


def describe(path: str) -> list[tuple[str, str]]:
    """(key, value) lines describing the file at ``path``.

    Raises
    ------
    hcvis.FileFormatError
        If the file cannot be read as any kind hcvis knows.
    """
    from ..field import CoordinateField
    from ..io import (
        JSON_EXTENSIONS, TEXT_EXTENSIONS, is_scene_file, read_cage, read_mesh, read_points,
    )

    ext = os.path.splitext(path)[1].lower()
    if ext in (".vti", ".vtkhdf"):
        field = CoordinateField.load(path)
        diag = field.diagnostics()
        dims = "x".join(str(d) for d in field.grid.dimensions[: field.dim])
        return [
            ("kind", f"field ({field.family} coordinates)"),
            ("cage", f"{field.dim}D, {field.cage.n_vertices} vertices"),
            ("level", str(field.level)),
            ("grid", f"{dims} nodes, spacing {field.spacing:.6g}"),
            ("bounding box", _bounds(np.asarray(field.cage.vertices))),
            ("inside nodes checked", str(diag.n_points)),
            ("partition of unity error", f"{diag.partition_of_unity_error:.3e}"),
            ("linear reproduction error", f"{diag.linear_reproduction_error:.3e}"),
            ("coordinate range", f"{diag.min_coordinate:.6g} to {diag.max_coordinate:.6g}"),
        ] + _solve_lines(diag)
    if is_scene_file(path):
        from .render_cmd import scene_model

        model = scene_model(path)  # the settings checked as render checks them
        lines = [
            ("kind", "scene"),
            ("cage", f"{model.cage.dim}D, {model.cage.n_vertices} vertices, valid"),
            ("bounding box", _bounds(np.asarray(model.cage.vertices))),
            ("moved cage", "yes" if model.is_moved else "no (at rest)"),
        ]
        if model.mesh is not None:
            where = model.mesh_path if model.mesh_path else "inline"
            lines.append(("mesh", f"{model.mesh.n_points} points, {model.mesh.n_cells} cells ({where})"))
        else:
            lines.append(("mesh", "none"))
        lines += [
            ("level", str(model.level)),
            ("family", model.family),
            ("selected vertex", str(model.view.selected_vertex)),
        ]
        return lines

    if ext in TEXT_EXTENSIONS + JSON_EXTENSIONS:
        points = read_points(path)
        lines = [("kind", f"point list ({len(points)} points of dimension {points.shape[1]}): "
                          "a 2D cage, a moved cage or a mesh polygon")]
        lines.append(("vertices", str(len(points))))
    else:
        mesh = read_mesh(path)
        points = np.asarray(mesh.points)
        planar = bool(np.all(points[:, 2] == 0))
        lines = [
            ("kind", f"mesh ({type(mesh).__name__}, {'2D, z = 0' if planar else '3D'})"),
            ("points", str(mesh.n_points)),
            ("cells", str(mesh.n_cells)),
        ]
        if planar:
            points = points[:, :2]
    try:
        cage = read_cage(path)
    except CageError as exc:
        reason = str(exc).removeprefix(f"{path}: ")
        lines.append(("valid cage", f"no: {reason}"))
    except FileFormatError as exc:
        reason = str(exc).removeprefix(f"{path}: ")
        lines.append(("valid cage", f"no: {reason}"))
    else:
        extra = f", {len(cage.faces)} triangles" if cage.faces is not None else ""
        orientation = ""
        if cage.dim == 2:
            orientation = ", counter-clockwise" if cage.signed_area > 0 else ", clockwise"
        lines.append(("valid cage", f"yes ({cage.dim}D, {cage.n_vertices} vertices{extra}{orientation})"))
    lines.append(("bounding box", _bounds(points)))
    return lines


def _solve_lines(diag) -> list[tuple[str, str]]:
    """The solve's figures before the row correction (harmonic fields), and a warning."""
    if np.isnan(diag.correction):
        return []
    residual = "not kept in this file" if np.isnan(diag.residual) else f"{diag.residual:.3e}"
    lines = [
        ("raw partition of unity error", f"{diag.raw_partition_of_unity_error:.3e}"),
        ("raw linear reproduction error", f"{diag.raw_linear_reproduction_error:.3e}"),
        ("correction", f"{diag.correction:.3e} (bound {diag.correction_bound:.0e})"),
        ("solve residual", residual),
    ]
    if diag.warning is not None:
        lines.append(("warning", diag.warning.removeprefix("warning: ")))
    return lines


def run(args: argparse.Namespace) -> int:
    lines = describe(args.file)
    width = max(len(key) for key, _ in lines)
    print(args.file)
    for key, value in lines:
        print(f"  {key + ':':<{width + 1}} {value}")
    return 0
