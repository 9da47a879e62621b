"""How much memory a field needs, and the refusal when it cannot fit.

What the process may use (:func:`available_bytes`, :func:`solver_threads`) comes from
:mod:`hcvis._engine.limits`.

:func:`plan_field` estimates, *before* the grid is labelled, the peak memory of a whole
field computation: the grid's per-node arrays, the assembly, the lean store
(:class:`hcvis._engine.store.NodeStore`), the solver (Cholesky factor or multigrid hierarchy),
the blocks of right-hand sides in flight and, when an output file is named, the write.
The number of unknowns is estimated from the cage's volume (area in 2D) over the cell
size. Constants are fitted to measured peaks (``benchmarks/bench_3d.py``, docs/3d.md).
:func:`check_field` raises :class:`hcvis.ResourceError` naming the largest level that fits.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .limits import USABLE_FRACTION, available_bytes, solver_threads
from ..errors import ResourceError

if TYPE_CHECKING:  # pragma: no cover
    from ..cage import Cage

__all__ = ["available_bytes", "FieldPlan", "plan_field", "check_field", "solver_threads"]

#: Python, numpy, scipy, VTK and pyvista once imported (measured ~0.15 GB). Not part of
#: the estimate (what is available is what the process has not taken yet); add it when
#: comparing an estimate with a measured peak resident size.
BASELINE_BYTES = 150_000_000
#: Grid planes (z) per chunk and per slab of a .vtkhdf field written or read at once
#: (:mod:`hcvis._files.field_file`; a slab at level 8, 261 x 261 nodes a plane, 162
#: vertices, float32: 0.35 GB). Here because the memory estimate counts one slab.
SLAB_PLANES = 8
#: Right-hand sides per solver block at most (larger blocks gain nothing measurable).
MAX_BLOCK = 16
#: The same for the direct solver (CHOLMOD gains from wide blocks; see _solvers3d).
DIRECT_BLOCK = 96


# ----------------------------------------------------------------------------------
# the estimate
# ----------------------------------------------------------------------------------
#: Per grid node while labelling and assembling (masks, index maps, cut cells), bytes.
PER_POINT = 48
#: Per grid node still held while solving (the cage's cut masks, the labels, what the
#: allocator keeps of labelling): fitted to the 110-vertex character at level 8 (6.2 M
#: nodes, 0.42 M unknowns), whose peak 1.02 GB was 0.1 GB above the estimate with 8.
PER_POINT_SOLVING = 24
#: Per unknown while assembling (COO triplets of about 7 entries, the CSC matrix).
PER_UNKNOWN_ASSEMBLY = 260
#: Per unknown held by the multigrid solver and what stays of the assembly while it
#: solves (float32 red-black splits and prolongators, coarse levels, index maps):
#: measured at level 7 (162 vertices) 190 B traced plus heap that glibc keeps, so that
#: plan and peak agree there (2.02 + 0.15 GB against 2.19 GB); at level 8 the real
#: figure is lower (large arrays go back to the system when freed).
PER_UNKNOWN_AMG = 200
#: Per unknown and right-hand side in flight, by store itemsize: float32 CG (X, R, P,
#: Z, A P), the V-cycle's temporaries and the float32 right-hand side, measured at level
#: 7 as (peak with blocks of 16 - peak with blocks of 4) / (2 threads x 12 columns x
#: 1.06 M unknowns) = 26 B; the float64 path also holds float64 right-hand side,
#: solution and residual.
PER_UNKNOWN_COLUMN = {4: 28, 8: 80}
#: The direct solver's dense right-hand-side block and its solution (float64, twice).
DIRECT_PER_COLUMN = 32


def _measure(cage: "Cage") -> float:
    """Volume (3D) or area (2D) inside the cage, in cage units."""
    v = np.asarray(cage.vertices, dtype=np.float64)
    if cage.dim == 2:
        x, y = v[:, 0], v[:, 1]
        return float(abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2)
    f = np.asarray(cage.faces)
    return float(abs(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum()) / 6)


@dataclass(frozen=True)
class FieldPlan:
    """The memory estimate of one field computation (bytes) and its solver blocks.

    Attributes
    ----------
    level, n_points, n_unknowns : int
        The grid level, its nodes, and the estimated unknowns (inside nodes).
    store, solver, blocks, write, peak : int
        The lean store, the solver (factor or hierarchy plus matrix), the right-hand-side
        blocks in flight, the output file's write, and the estimated peak of the process.
    block : int
        Right-hand sides per solver block (per thread) that fit.
    threads : int
    """

    level: int
    n_points: int
    n_unknowns: int
    n_vertices: int
    store: int
    solver: int
    blocks: int
    write: int
    peak: int
    block: int
    threads: int
    method: str

    def describe(self) -> str:
        def gb(size: int) -> str:
            return f"{size / 1e9:.1f}"

        return (f"store {gb(self.store)} GB, solver {gb(self.solver)} GB, "
                f"blocks {gb(self.blocks)} GB, file write {gb(self.write)} GB")


def plan_field(
    cage: "Cage",
    level: int,
    *,
    itemsize: int = 4,
    output: str | None = None,
    available: int | None = None,
    family: str = "harmonic",
) -> FieldPlan:
    """Estimate the peak memory of computing (and saving) a field, before any work.

    Parameters
    ----------
    cage : hcvis.Cage
    level : int
    itemsize : {4, 8}, keyword-only
        Bytes per stored coordinate (float32 or float64 store).
    output : str, optional, keyword-only
        The file the field will be written to (its extension decides the write's cost).
    available : int, optional, keyword-only
        Bytes usable; the block size is chosen to fit them (default: 16 a block).
    family : {"harmonic", "mean-value", "green"}, keyword-only
    """
    from .solvers3d import choose_method
    from ..grid import make_grid

    grid = make_grid(cage, level)
    n_points = int(grid.n_points)
    spacing = float(grid.spacing[0])
    n = cage.n_vertices
    dim = cage.dim
    # inside nodes: measure / h^d, plus half the boundary layer (rounded up by 5 %)
    n_unknowns = int(min(n_points, 1.05 * _measure(cage) / spacing**dim + 64))
    closed_form = family in ("mean-value", "green")
    if closed_form or dim == 2:
        # dense (n_points, N) float64 grid array (mean value; 2D harmonic), 2D factor;
        # Green coordinates add an (n_points, F) array of face coordinates
        faces = 0 if family != "green" else (n if dim == 2 else len(cage.triangles))
        store = 8 * n_points * (n + faces)
        solver = 0 if closed_form else 12 * 30 * n_points + 16 * n_points * n
        threads, block, blocks = 1, n, 0
        method = "closed form" if closed_form else "cholmod"
    else:
        from .store import NodeStore

        store = NodeStore.bytes_for(n_points, n_unknowns, n, dim, itemsize)
        method = choose_method(n_unknowns)
        threads = solver_threads() if method == "amg" else 1
        per_column = (PER_UNKNOWN_COLUMN[itemsize] if method == "amg" else DIRECT_PER_COLUMN) * n_unknowns
        if method == "amg":
            solver = PER_UNKNOWN_AMG * n_unknowns
        else:
            nnz_l = 5.2 * float(n_unknowns) ** 1.37
            solver = int(2 * 12 * nnz_l * (3 if method == "superlu" else 1))
            threads = 1
        fixed = PER_POINT_SOLVING * n_points + store + solver
        if method != "amg":
            block = min(n, DIRECT_BLOCK)
        elif available is None:
            block = MAX_BLOCK
        else:
            room = USABLE_FRACTION * available - fixed
            block = int(max(1, min(MAX_BLOCK, room // max(1, threads * per_column))))
        block = max(1, min(block, n))
        blocks = threads * block * per_column
    nx, ny, nz = (int(d) for d in grid.dimensions)
    write = _write_bytes(output, (nx, ny, nz), n, itemsize)
    assembly = PER_POINT * n_points + (PER_UNKNOWN_ASSEMBLY * n_unknowns
                                       if family == "harmonic" else 0)
    solving = PER_POINT_SOLVING * n_points + store + solver + blocks
    writing = PER_POINT * n_points + store + write
    peak = int(max(assembly, solving, writing))
    return FieldPlan(level, n_points, n_unknowns, n, int(store), int(solver), int(blocks),
                     int(write), peak, int(block), int(threads), method)


def _write_bytes(output: str | None, dims: tuple[int, int, int], n: int, itemsize: int) -> int:
    """Extra memory of writing the field to ``output`` (grid ``dims``, N = ``n``)."""
    if output is None:
        return 0
    n_points = dims[0] * dims[1] * dims[2]
    ext = os.path.splitext(output)[1].lower()
    if ext == ".vti":
        # the whole (n_points, N) grid array in the file's precision, and VTK's copy
        return 2 * itemsize * n_points * n
    # .vtkhdf: one slab of grid planes at a time, and its chunk copies (hcvis._files.field_file)

    return 2 * itemsize * min(dims[2], SLAB_PLANES) * dims[0] * dims[1] * n


def check_field(
    cage: "Cage",
    level: int,
    *,
    itemsize: int = 4,
    output: str | None = None,
    family: str = "harmonic",
    memory_limit: int | None = None,
) -> FieldPlan:
    """The plan of :func:`plan_field` if it fits, else :class:`hcvis.ResourceError`.

    ``memory_limit`` (bytes), when given, caps what the computation may use below what
    is available. The error names the estimate, what is available and the largest
    level that fits.
    """
    system = available_bytes()
    have = None if system is None else int(USABLE_FRACTION * system)  # a margin
    if memory_limit is not None:  # what the user allows is used whole
        have = int(memory_limit) if have is None else min(have, int(memory_limit))
    plan = plan_field(cage, level, itemsize=itemsize, output=output,
                      available=None if have is None else int(have / USABLE_FRACTION),
                      family=family)
    if have is None or plan.peak <= have:
        return plan
    shown = have if system is None or have < int(USABLE_FRACTION * system) else system
    fits = level - 1
    while fits >= 1:
        smaller = plan_field(cage, fits, itemsize=itemsize, output=output,
                             available=int(have / USABLE_FRACTION), family=family)
        if smaller.peak <= have:
            break
        fits -= 1
    advice = (f"use level {fits} or lower" if fits >= 1
              else "no level fits: free some memory")
    where = f" and writing {output}" if output else ""
    raise ResourceError(
        f"level {level} needs about {plan.peak / 1e9:.1f} GB of memory for "
        f"{plan.n_points:,} grid nodes and {cage.n_vertices} coordinates{where} "
        f"({plan.describe()}), but only {shown / 1e9:.1f} GB are available: {advice}"
    )
