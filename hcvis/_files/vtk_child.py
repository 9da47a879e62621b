"""VTK's readers run on untrusted bytes only in a child process with resource limits.

A crafted ``.vtp``, ``.vtu``, ``.vti`` or legacy ``.vtk`` can crash VTK's C++ readers
(polyhedron cells with crafted faces, XML nested 200,000 deep, binary counts that lie):
SIGSEGV or SIGABRT, which no Python ``except`` catches. Header checks before the reader
(:mod:`hcvis._files.vtkguard`) catch the lies they know of; this module catches the rest.
:func:`read_in_child` starts ``python`` on this very file (it imports only numpy and
VTK's readers, not hcvis) with the file's path; the child limits its own address space,
CPU time, core dumps and file sizes, reads the file, checks its cells, and hands back
plain arrays: one ``.npy`` file per array (read with ``allow_pickle=False``) and a JSON
manifest of what they are. The parent builds the data set from those arrays, so VTK in
the parent never parses the untrusted bytes. A crash, a limit hit or a hang of the child
becomes one :class:`~hcvis.errors.FileFormatError` line; nothing is written.

The data sets handed back: PolyData (verts, lines, polys, strips), UnstructuredGrid with
cells of fixed-size types and polygons/polylines (no polyhedra: type 42 is what crashed
the readers), and ImageData; point, cell and field data with their active attributes.
"""

from __future__ import annotations

import json
import os
import re
import resource
import signal
import subprocess
import sys
import tempfile
from typing import TYPE_CHECKING, Any, Callable

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

#: points per cell of the fixed-size VTK cell types; None: a list of any length >= the
#: value in VARIABLE_CELLS. Types not here (polyhedron 42, Lagrange/Bezier cells ...) are
#: refused.
FIXED_CELLS = {
    0: 0, 1: 1, 3: 2, 5: 3, 8: 4, 9: 4, 10: 4, 11: 8, 12: 8, 13: 6, 14: 5, 15: 10, 16: 12,
    21: 3, 22: 6, 23: 8, 24: 10, 25: 20,
}
VARIABLE_CELLS = {2: 1, 4: 2, 6: 3, 7: 3}
CELL_NAMES = {42: "polyhedron"}


def supported_cell_type(cell_type: int, n_points: int | None = None) -> str:
    """Why a cell of VTK type ``cell_type`` (with ``n_points`` points, when known) is
    refused; ``""`` when it is read."""
    if cell_type in FIXED_CELLS:
        if n_points is not None and n_points != FIXED_CELLS[cell_type]:
            return f"a cell of type {cell_type} has {n_points} points, not {FIXED_CELLS[cell_type]}"
        return ""
    if cell_type in VARIABLE_CELLS:
        if n_points is not None and n_points < VARIABLE_CELLS[cell_type]:
            return f"a cell of type {cell_type} has {n_points} points"
        return ""
    named = f" ({CELL_NAMES[cell_type]})" if cell_type in CELL_NAMES else ""
    return f"cell type {cell_type}{named} is not supported"


_ATTRIBUTES = ("Scalars", "Vectors", "Normals", "TCoords", "Tensors")
_KINDS = ("PolyData", "UnstructuredGrid", "ImageData")
_EXIT_REFUSED = 3  # the child's own one-line refusal, printed on stdout


# ---------------------------------------------------------------------------------------
# the child (runs as a script: numpy and VTK only)
# ---------------------------------------------------------------------------------------
def _child_main(argv: list[str]) -> int:
    path, ext, outdir, address_space, cpu_seconds = argv
    for limit, value in ((resource.RLIMIT_AS, int(address_space)),
                         (resource.RLIMIT_CPU, int(cpu_seconds)),
                         (resource.RLIMIT_CORE, 0)):
        if value >= 0:
            soft, hard = resource.getrlimit(limit)
            if hard != resource.RLIM_INFINITY:
                value = min(value, hard)
            resource.setrlimit(limit, (value, value if limit != resource.RLIMIT_CPU else hard))
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkCommonCore import (
        vtkDataArray, vtkLogger, vtkOutputWindow, vtkStringArray, vtkStringOutputWindow,
    )

    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)
    log = vtkStringOutputWindow()
    vtkOutputWindow.SetInstance(log)
    if ext == ".vtk":
        from vtkmodules.vtkIOLegacy import vtkDataSetReader
    else:
        from vtkmodules.vtkIOXML import vtkXMLImageDataReader, vtkXMLPolyDataReader, vtkXMLUnstructuredGridReader

    def refuse(why: str) -> int:
        print(re.sub(r"\s*\(0x[0-9a-fA-F]+\)", "", why), flush=True)
        return _EXIT_REFUSED

    reader: Any
    if ext == ".vtk":
        reader = vtkDataSetReader()
        for every in ("Scalars", "Vectors", "Normals", "TCoords", "Tensors", "Fields", "ColorScalars"):
            getattr(reader, f"ReadAll{every}On")()
    else:
        reader = {".vtp": vtkXMLPolyDataReader, ".vtu": vtkXMLUnstructuredGridReader,
                  ".vti": vtkXMLImageDataReader}[ext]()
    reader.SetFileName(path)
    reader.Update()
    errors = [ln.strip() for ln in log.GetOutput().splitlines() if ln.strip()]
    errors = [ln for ln in errors if not ln.startswith(("ERROR: In ", "Warning: In "))] or errors
    data = reader.GetOutput() if ext != ".vtk" else reader.GetOutputDataObject(0)
    if "ERROR" in log.GetOutput() or data is None:
        return refuse(errors[0] if errors else "VTK could not read it")
    kind = next((k for k in _KINDS if data.IsA(f"vtk{k}")), None)
    if kind is None:
        return refuse(f"it holds a {data.GetClassName()}; hcvis reads PolyData, "
                      "UnstructuredGrid and ImageData")
    manifest: dict[str, Any] = {"kind": kind, "arrays": {}, "strings": {}}
    count = [0]

    def save(values: Any) -> str:
        name = f"a{count[0]}.npy"
        count[0] += 1
        np.save(os.path.join(outdir, name), np.ascontiguousarray(values), allow_pickle=False)
        return name

    n_points = data.GetNumberOfPoints()
    if kind == "ImageData":
        manifest["image"] = {
            "dimensions": list(data.GetDimensions()), "origin": list(data.GetOrigin()),
            "spacing": list(data.GetSpacing()),
            "direction": [data.GetDirectionMatrix().GetElement(i, j) for i in range(3) for j in range(3)],
        }
    elif data.GetPoints() is not None:
        manifest["points"] = save(vtk_to_numpy(data.GetPoints().GetData()))
    else:
        manifest["points"] = save(np.zeros((0, 3)))

    def cell_arrays(cells: Any) -> list[str]:
        offsets = vtk_to_numpy(cells.GetOffsetsArray()).astype(np.int64)
        conn = vtk_to_numpy(cells.GetConnectivityArray()).astype(np.int64)
        if offsets.size == 0 or offsets[0] != 0 or np.any(np.diff(offsets) < 0) or offsets[-1] != conn.size:
            raise ValueError("its cell offsets are inconsistent")
        if conn.size and (conn.min() < 0 or conn.max() >= n_points):
            bad = int(conn[(conn < 0) | (conn >= n_points)][0])
            raise ValueError(f"a cell refers to point {bad}, but there are {n_points} points")
        return [save(offsets), save(conn)]

    try:
        if kind == "PolyData":
            manifest["cells"] = {
                name: cell_arrays(getter()) for name, getter in (
                    ("verts", data.GetVerts), ("lines", data.GetLines),
                    ("polys", data.GetPolys), ("strips", data.GetStrips))
                if getter() is not None and getter().GetNumberOfCells()
            }
        elif kind == "UnstructuredGrid":
            types = np.zeros(0, np.uint8)
            if data.GetCellTypes() is not None:
                types = vtk_to_numpy(data.GetCellTypes()).astype(np.uint8)
            if data.GetNumberOfCells():
                offsets_file, conn_file = cell_arrays(data.GetCells())
                sizes = np.diff(np.load(os.path.join(outdir, offsets_file)))
                if sizes.size != types.size:
                    return refuse(f"it has {types.size} cell types for {sizes.size} cells")
                for t in np.unique(types):
                    why = supported_cell_type(int(t))
                    if why:
                        return refuse(why)
                    mine = sizes[types == t]
                    wrong = (mine != FIXED_CELLS[t]) if t in FIXED_CELLS else (mine < VARIABLE_CELLS[t])
                    if wrong.any():
                        return refuse(supported_cell_type(int(t), int(mine[wrong][0])))
                manifest["cells"] = {"cells": [offsets_file, conn_file], "types": save(types)}
    except ValueError as exc:
        return refuse(str(exc))

    for where, attributes in (("point_data", data.GetPointData()), ("cell_data", data.GetCellData()),
                              ("field_data", data.GetFieldData())):
        arrays = []
        for k in range(attributes.GetNumberOfArrays()):
            array = attributes.GetAbstractArray(k)
            name = array.GetName() or f"array {k}"
            if isinstance(array, vtkStringArray):
                values = [array.GetValue(i) for i in range(array.GetNumberOfValues())]
                arrays.append([name, {"strings": values}])
            elif isinstance(array, vtkDataArray):
                values = vtk_to_numpy(array)
                if array.IsA("vtkBitArray"):
                    values = values.astype(np.uint8)
                arrays.append([name, save(values)])
        manifest["arrays"][where] = arrays
        if where != "field_data":
            manifest[where + "_active"] = {
                a: getattr(attributes, f"Get{a}")().GetName() for a in _ATTRIBUTES
                if getattr(attributes, f"Get{a}")() is not None and getattr(attributes, f"Get{a}")().GetName()
            }
    with open(os.path.join(outdir, "manifest.json"), "w", encoding="utf-8") as fh:
        json.dump(manifest, fh)
    return 0


# ---------------------------------------------------------------------------------------
# the parent
# ---------------------------------------------------------------------------------------
def child_limits(file_bytes: int, claimed_bytes: int, available: int | None) -> tuple[int, int]:
    """(address space in bytes, CPU seconds) the child may use for a file of
    ``file_bytes`` whose header claims ``claimed_bytes`` of arrays (checked to fit)."""
    data = max(file_bytes, claimed_bytes)
    address_space = (1 << 30) + 6 * data  # Python, numpy and VTK, then the arrays a few times
    if available is not None:
        address_space = min(address_space, max(available, 1 << 30))
    return address_space, 10 + data // (20 << 20)


def read_in_child(path: str, ext: str, claimed_bytes: int = 0) -> "pv.DataSet":
    """Read the VTK file ``path`` (``.vtp .vtu .vti .vtk``) in a child process; the data
    set built from what it hands back. FileFormatError (one line) if the child refuses
    the file, crashes, runs out of its limits or time."""
    from .._engine.limits import available_bytes
    from ..errors import FileFormatError
    from .text import shown_path

    def bad(why: str) -> FileFormatError:
        return FileFormatError(f"{shown_path(path)}: not a readable {ext} file ({why})")

    address_space, cpu = child_limits(os.path.getsize(path), claimed_bytes, available_bytes())
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    env.pop("PYTHONSTARTUP", None)
    with tempfile.TemporaryDirectory(prefix="hcvis-read-") as outdir:
        try:
            done = subprocess.run(
                [sys.executable, os.path.abspath(__file__), os.path.abspath(path), ext, outdir,
                 str(address_space), str(cpu)],
                stdin=subprocess.DEVNULL, capture_output=True, text=True, errors="replace",
                timeout=4 * cpu + 30, env=env,
            )
        except subprocess.TimeoutExpired:
            raise bad(f"reading it took more than {4 * cpu + 30} s") from None
        if done.returncode == _EXIT_REFUSED:
            from .text import quote

            raise bad(quote(done.stdout.strip().splitlines()[0] if done.stdout.strip() else "", limit=160)[1:-1])
        if done.returncode < 0:
            name = signal.Signals(-done.returncode).name
            if -done.returncode == signal.SIGXCPU or -done.returncode == signal.SIGKILL:
                raise bad(f"VTK's reader ran past its {cpu} s of CPU time")
            raise bad(f"VTK's reader crashed on it, signal {name}")
        if done.returncode != 0 or not os.path.exists(os.path.join(outdir, "manifest.json")):
            last = [ln for ln in done.stderr.splitlines() if ln.strip()]
            if any("MemoryError" in ln or "bad_alloc" in ln for ln in last):
                raise bad(f"VTK's reader needed more than {address_space >> 20} MB")
            raise bad(f"VTK's reader failed (exit status {done.returncode})")
        return _build(path, outdir, bad)


def _build(path: str, outdir: str, bad: Callable[[str], Exception]) -> "pv.DataSet":
    """The data set described by the child's manifest and arrays in ``outdir``."""
    import numpy as np
    import pyvista as pv
    from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonCore import vtkStringArray
    from vtkmodules.vtkCommonDataModel import vtkCellArray

    with open(os.path.join(outdir, "manifest.json"), encoding="utf-8") as fh:
        manifest = json.load(fh)

    def load(name: str) -> Any:
        if not isinstance(name, str) or os.sep in name or not name.endswith(".npy"):
            raise bad("the reader handed back a bad array name")
        return np.load(os.path.join(outdir, name), allow_pickle=False)

    def cell_array(files: list[str]) -> vtkCellArray:
        offsets, conn = (np.ascontiguousarray(load(f), dtype=np.int64) for f in files)
        cells = vtkCellArray()
        cells.SetData(numpy_to_vtkIdTypeArray(offsets, deep=True), numpy_to_vtkIdTypeArray(conn, deep=True))
        return cells

    kind = manifest["kind"]
    if kind == "ImageData":
        image = manifest["image"]
        data = pv.ImageData(dimensions=image["dimensions"], spacing=image["spacing"], origin=image["origin"])
        data.direction_matrix = np.array(image["direction"], dtype=float).reshape(3, 3)
    else:
        data = pv.PolyData() if kind == "PolyData" else pv.UnstructuredGrid()
        points = load(manifest["points"])
        if points.size:
            data.points = points
        cells = manifest.get("cells", {})
        if kind == "PolyData":
            for name, setter in (("verts", data.SetVerts), ("lines", data.SetLines),
                                 ("polys", data.SetPolys), ("strips", data.SetStrips)):
                if name in cells:
                    setter(cell_array(cells[name]))
        elif "cells" in cells:
            from vtkmodules.vtkCommonCore import vtkUnsignedCharArray

            types = numpy_to_vtk(np.ascontiguousarray(load(cells["types"]), dtype=np.uint8), deep=True,
                                 array_type=vtkUnsignedCharArray().GetDataType())
            data.SetCells(types, cell_array(cells["cells"]))
    for where, vtk_attributes in (("point_data", data.GetPointData()), ("cell_data", data.GetCellData()),
                                  ("field_data", data.GetFieldData())):
        attributes = getattr(data, where)
        for name, stored in manifest["arrays"].get(where, []):
            if isinstance(stored, dict):
                strings = vtkStringArray()
                strings.SetName(name)
                for value in stored["strings"]:
                    strings.InsertNextValue(value)
                vtk_attributes.AddArray(strings)
            elif where == "field_data":
                attributes[name] = load(stored)
            else:
                attributes.set_array(load(stored), name)
        for attribute, name in manifest.get(where + "_active", {}).items():
            getattr(vtk_attributes, f"SetActive{attribute}")(name)
    return data


if __name__ == "__main__":
    del sys.path[0]  # this folder holds modules named like the standard library's
    sys.exit(_child_main(sys.argv[1:]))
