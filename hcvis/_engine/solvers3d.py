"""The 3D solve: one sparse SPD matrix (the 7-point ghost-value Laplacian), N right-hand sides.

Chosen by measurement (``benchmarks/bench_3d.py``, figures in ``docs/3d.md``) on this
project's 2-core machine, 162-vertex icosphere cage:

* up to about ``DIRECT_MAX_UNKNOWNS`` unknowns (level 6 and below) a sparse Cholesky
  factor (CHOLMOD through scikit-sparse, METIS ordering, supernodal with OpenBLAS) is
  fastest: level 6 (133 k unknowns) factors in about 3 s and solves 162 right-hand sides
  in about 2 s. Its fill grows like n^1.37: at level 7 (1.06 M unknowns) the factor
  passed 10 GB and several minutes, so
* above that, preconditioned conjugate gradients with a smoothed-aggregation algebraic
  multigrid V-cycle (:mod:`hcvis._engine.amg`: pyamg's aggregates, our own set-up and V-cycle
  applied to blocks of right-hand sides at once, red-black Gauss-Seidel on the fine
  level), in float32
  storage, wrapped in float64 iterative refinement (relative residual below ``RTOL``
  in every column: partition of unity then holds to about 1e-10 at level 7), the blocks
  spread over the cores in threads.

The right-hand sides are solved in blocks (sized by :func:`hcvis._engine.memory.plan_field` from
the memory available) straight into the field's lean store (float32 by default in 3D:
then the float32 CG stops at a relative residual of ``RTOL32`` = 1e-6, the true
residual checked with the float32 matrix, instead of refining to 1e-12;
:mod:`hcvis._engine.store` corrects each row read).
:func:`hcvis._engine.memory.check_field` refuses, before the grid is labelled, a field whose
store, solver, blocks and file write cannot fit.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .amg import BlockVCycle
from .limits import available_bytes, solver_threads
from .solvers import cholmod_available, factor
from .._typing import ProgressCallback
from ..errors import ResourceError

__all__ = [
    "solve_spd_3d",
    "estimate_solve_bytes",
    "choose_method",
    "DIRECT_MAX_UNKNOWNS",
    "RTOL",
]

#: Above this many unknowns the iterative solver is used (measured crossover).
DIRECT_MAX_UNKNOWNS = 400_000
#: Relative residual ||b - A x|| / ||b|| reached in every column by the iterative solver
#: for a float64 store (float64 iterative refinement).
RTOL = 1e-12
#: The same for a float32 store: float32 CG, its true residual checked (_float32_block).
RTOL32 = 1e-6
#: Right-hand sides per block of the iterative solver (float32 (n, k) blocks).
BLOCK = 16


# ----------------------------------------------------------------------------------
# memory
# ----------------------------------------------------------------------------------


def choose_method(n_unknowns: int) -> str:
    """``"cholmod"`` (or ``"superlu"`` without scikit-sparse) for small systems, else ``"amg"``
    (pyamg is a dependency: a missing one is a packaging error and shows as one)."""
    direct = "cholmod" if cholmod_available() else "superlu"
    if n_unknowns <= DIRECT_MAX_UNKNOWNS:
        return direct
    return "amg"


def estimate_solve_bytes(n_unknowns: int, n_rhs: int, nnz: int, method: str) -> int:
    """Peak extra memory of :func:`solve_spd_3d` in bytes (result included, ``B`` not).

    Direct: the Cholesky factor, fitted to measurements on cage Laplacians
    (nnz(L) ~ 5.2 n^1.37: 1.9 M at n = 16.6 k, 33 M at n = 133 k), 12 bytes an entry
    (value and row index), twice for the factorisation's workspace. AMG: the hierarchy
    (about 1.6 x the fine matrix, float64 and float32 copies) and float32 work blocks.
    Both return X (n, k) float64.
    """
    result = 8 * n_unknowns * n_rhs
    if method in ("cholmod", "superlu"):
        nnz_l = 5.2 * float(n_unknowns) ** 1.37
        factor = 2 * 12 * nnz_l * (3 if method == "superlu" else 1)
        return int(factor + 2 * result)
    hierarchy = 1.6 * nnz * (12 + 8) + 40 * n_unknowns
    # per running block: about twelve float32 and four float64 (n, BLOCK) arrays
    per_block = (12 * 4 + 4 * 8) * n_unknowns * min(BLOCK, n_rhs)
    return int(hierarchy + solver_threads() * per_block + result)


def _check_memory(need: int, what: str) -> None:
    have = available_bytes()
    if have is not None and need > 0.9 * have:
        raise ResourceError(
            f"{what} needs about {need / 1e9:.1f} GB of memory but only "
            f"{have / 1e9:.1f} GB are available: use a lower level"
        )


# ----------------------------------------------------------------------------------
# the solve
# ----------------------------------------------------------------------------------


def solve_spd_3d(
    A: "sp.spmatrix | BlockSolver",
    B: NDArray[np.float64] | sp.spmatrix,
    *,
    method: str = "auto",
    rtol: float | None = None,
    progress: ProgressCallback | None = None,
    progress_range: tuple[float, float] = (0.15, 1.0),
    out: NDArray | None = None,
    out_rows: NDArray[np.int64] | None = None,
    block: int | None = None,
    columns: tuple[int, int] | None = None,
) -> NDArray:
    """Solve ``A X = B`` for the 3D lattice matrix, in blocks of right-hand sides.

    The matrix is factored (or its multigrid hierarchy set up) once; the right-hand
    sides are solved ``block`` at a time and each block is written straight into
    ``out`` (the field's store), so peak memory is the store, the solver and the blocks
    in flight, not a dense (n, k) float64 solution.

    Parameters
    ----------
    A : (n, n) sparse, symmetric positive definite, or a :class:`BlockSolver`
        A solver already set up (then the caller need not keep the matrix: at level 8
        it is 0.7 GB).
    B : (n, k) float, dense or sparse
    method : {"auto", "cholmod", "superlu", "amg"}, keyword-only
        ``"auto"`` picks by size (see the module docstring).
    rtol : float, keyword-only
        Relative residual the iterative method reaches in every column. Default:
        ``RTOL`` (1e-12, float64 refinement) for a float64 ``out``, ``RTOL32`` (1e-6,
        float32 CG, the true residual checked) for a float32 one.
    progress : callable, keyword-only
        ``progress(fraction, stage)``, called between stages and blocks; it may raise
        :class:`hcvis.Cancelled`.
    progress_range : (float, float), keyword-only
        The part of the caller's progress bar this solve fills.
    out : (K, k) float32 or float64, keyword-only
        Where the solution goes: row ``out_rows[i]`` receives unknown i. Default: a new
        (n, k) float64 array.
    out_rows : (n,) int, keyword-only
    block : int, keyword-only
        Right-hand sides per block (per thread); default ``BLOCK`` (iterative) or up to
        96 (direct).
    columns : (int, int), keyword-only
        Solve only columns ``start:stop`` of ``B`` (into the same columns of ``out``).

    Returns
    -------
    out

    Raises
    ------
    hcvis.ResourceError
        Before any work, if the estimated memory is not available.
    """
    n = A.shape[0]
    k = B.shape[1]
    solver = A if isinstance(A, BlockSolver) else None
    if solver is not None:
        method = solver.method
    elif method == "auto":
        method = choose_method(n)
    if method not in ("cholmod", "superlu", "amg"):
        raise ValueError(f"unknown 3D solver {method!r}: choose auto, cholmod, superlu or amg")
    if out is None:
        out = np.empty((n, k), dtype=np.float64)
        _check_memory(
            estimate_solve_bytes(n, k, A.nnz, method),
            f"the 3D solve ({n:,} unknowns x {k} coordinates, {method})",
        )
    if out_rows is None:
        out_rows = np.arange(n)
    if rtol is None:
        rtol = RTOL32 if out.dtype == np.float32 else RTOL
    first, last = columns if columns is not None else (0, k)
    lo, hi = progress_range

    def report(fraction: float, stage: str) -> None:
        if progress is not None:
            progress(lo + (hi - lo) * fraction, stage)

    if solver is None:
        solver = BlockSolver(A, method=method, keep_float64=out.dtype != np.float32,
                             progress=lambda stage: report(0.0, stage))
    if method in ("cholmod", "superlu"):
        _solve_direct(solver, B, report, out, out_rows, block, first, last)
    else:
        assert solver.vcycle is not None  # (set up for the iterative methods)
        _solve_amg(solver.vcycle, B, rtol, report, out, out_rows, block or BLOCK, first, last)
    return out


def _dense_columns(B, start: int, stop: int) -> NDArray[np.float64]:
    if sp.issparse(B):
        return np.asarray(B[:, start:stop].toarray(), dtype=np.float64)
    return np.ascontiguousarray(B[:, start:stop], dtype=np.float64)


def _permuted_columns(B, perm: NDArray[np.int64], start: int, stop: int, dtype) -> NDArray:
    """``B[perm, start:stop]`` dense in ``dtype``, made without a float64 (n, k) copy."""
    if sp.issparse(B):
        return sp.csr_matrix(B[:, start:stop])[perm].astype(dtype).toarray()
    return np.ascontiguousarray(np.asarray(B)[perm, start:stop], dtype=dtype)


def _store_block(out, out_rows, start: int, stop: int, X: NDArray[Any]) -> None:
    """Write a solved block into the store's columns ``start:stop`` (its precision)."""
    if out.dtype != X.dtype:
        X = X.astype(out.dtype)
    out[out_rows, start:stop] = X


def _solve_direct(solver: "BlockSolver", B, report, out, out_rows, block, first, last) -> None:
    k = last - first
    # CHOLMOD's supernodal solve gains from many columns at once, given column-major:
    # 162 columns at level 6 took 5.6 s in blocks of 32, 3.6 s in 81, 2.5 s in one
    # Fortran-ordered block. Blocks of up to 96 keep progress reports and Cancel.
    if block is None:
        n_blocks = -(-k // 96)
        block = -(-k // max(n_blocks, 1))
    for start in range(first, last, max(1, block)):
        stop = min(last, start + block)
        report(0.4 + 0.6 * (start - first) / max(k, 1), f"solving {start + 1}-{stop} of {last}")
        X = solver._solve(np.asfortranarray(_dense_columns(B, start, stop)))
        _store_block(out, out_rows, start, stop, np.asarray(X))
    report(1.0, "solved")


# ----------------------------------------------------------------------------------
# conjugate gradients on blocks of right-hand sides
# ----------------------------------------------------------------------------------


def block_pcg(
    A: sp.spmatrix,
    B: NDArray,
    precondition: Callable[[NDArray], NDArray],
    *,
    rtol: float,
    max_iterations: int = 200,
    check: Callable[[], None] | None = None,
) -> tuple[NDArray, int]:
    """Preconditioned CG on every column of ``B`` (n, k) at once, in ``B``'s dtype.

    Each column has its own step lengths (the columns are independent problems sharing
    the matrix and the preconditioner); the Polak-Ribiere form of beta keeps it stable
    under a slightly inexact (float32) preconditioner. Stops when every column's
    residual is below ``rtol`` times its right-hand side's norm. Holds at most five (n, k)
    arrays besides ``B`` (X, R, P, Z and A P; four while the preconditioner runs).

    ``check()``, when given, is called every iteration (it may raise to stop).

    Returns ``(X, iterations)``.
    """
    dtype = B.dtype
    X = np.zeros_like(B)
    R = B.copy()
    b_norm = np.linalg.norm(B, axis=0)
    target = rtol * np.where(b_norm > 0, b_norm, 1.0)
    if np.all(b_norm == 0):
        return X, 0
    Z = precondition(R)
    P = Z  # the same array: P changes in place only once this Z is no longer read
    rz = np.einsum("ij,ij->j", R, Z)
    for it in range(1, max_iterations + 1):
        if check is not None:
            check()
        AP = A @ P
        pap = np.einsum("ij,ij->j", P, AP)
        alpha = np.where(pap > 0, rz / np.where(pap > 0, pap, 1), 0).astype(dtype)
        np.multiply(AP, alpha, out=AP)
        R -= AP
        np.multiply(P, alpha, out=AP)  # AP's memory reused for the step
        X += AP
        del AP
        res = np.sqrt(np.einsum("ij,ij->j", R, R))
        if np.all(res <= target):
            return X, it
        rz_mixed = np.einsum("ij,ij->j", R, Z)  # r_new . z_old, for Polak-Ribiere
        del Z
        Z = precondition(R)
        rz_new = np.einsum("ij,ij->j", R, Z)
        beta = np.where(rz > 0, (rz_new - rz_mixed) / np.where(rz > 0, rz, 1), 0)
        beta = np.maximum(beta, 0).astype(dtype)
        P *= beta
        P += Z
        rz = rz_new
    return X, max_iterations


#: Residual reduction asked of each float32 CG run inside the float64 refinement loop.
#: Measured at level 7 on one block of 16 columns (iterations per round, CPU time):
#: 1e-4 [5, 11, 3] 12.2 s; 1e-5 [7, 12] 10.5 s; 1e-6 [9, 9] 9.2 s; 1e-7 [11, 8] 12.2 s.
INNER_RTOL = 1e-6


def _refined_block(
    vcycle: BlockVCycle,
    b: NDArray[np.float64],
    rtol: float,
    check: Callable[[], None] | None = None,
) -> NDArray[np.float64]:
    """Iterative refinement: float64 residuals, float32 multigrid-CG corrections.

    ``b`` (n, k) and the result are in the cycle's (red-black) order.
    """
    A64, A32 = vcycle.A, vcycle.fine_matrix32
    if A64 is None:
        raise ValueError("this multigrid hierarchy was set up without its float64 matrix "
                         "(keep_float64=False): it solves float32 blocks only")
    b_norm = np.linalg.norm(b, axis=0)
    scale = np.where(b_norm > 0, b_norm, 1.0)
    x = np.zeros_like(b)
    r = b
    res = float((np.linalg.norm(r, axis=0) / scale).max())
    for _ in range(12):
        if res <= rtol:
            return x
        d, _ = block_pcg(
            A32, r.astype(np.float32), vcycle, rtol=max(INNER_RTOL, rtol / res), check=check
        )
        x += d
        r = b - A64 @ x
        res = float((np.linalg.norm(r, axis=0) / scale).max())
    raise RuntimeError(f"multigrid CG did not converge (relative residual {res:.1e})")


class _Stopped(Exception):
    """Raised inside a block solve when the solve as a whole was stopped."""


def _float32_block(
    vcycle: "BlockVCycle",
    b: NDArray[np.float32],
    rtol: float,
    check: Callable[[], None] | None = None,
) -> NDArray[np.float32]:
    """Float32 multigrid CG to ``rtol``; the true residual ``b - A x`` checked after.

    For a float32 store: its own rounding (6e-8 relative) is what the field keeps, so
    solving to 1e-12 would be thrown away. ``b`` (n, k) float32 and the result in the
    cycle's order. The check computes the true residual with the float32 matrix (no
    float64 copy of it is kept): at level 7 it agrees with the float64 residual to 1 %
    of its value (5.82e-7 against 5.88e-7), i.e. to 1e-8 of ``b``.
    """
    A32 = vcycle.fine_matrix32
    x, _ = block_pcg(A32, b, vcycle, rtol=rtol, check=check)
    b_norm = np.linalg.norm(b.astype(np.float64), axis=0)
    scale = np.where(b_norm > 0, b_norm, 1.0)
    for _ in range(4):
        r = A32 @ x
        np.subtract(b, r, out=r)
        res = float((np.linalg.norm(r.astype(np.float64), axis=0) / scale).max())
        if res <= 4 * rtol:
            return x
        d, _ = block_pcg(A32, r, vcycle, rtol=max(INNER_RTOL, rtol / res), check=check)
        del r
        x += d
    raise RuntimeError(f"multigrid CG did not converge (relative residual {res:.1e})")


def _solve_amg(vcycle: BlockVCycle, B, rtol: float, report, out, out_rows, block: int,
               first: int, last: int) -> None:
    k = last - first
    report(0.1, f"multigrid ready ({vcycle.n_levels} levels)")
    perm = vcycle.perm
    rows_perm = out_rows[perm]
    starts = list(range(first, last, block))
    single = out.dtype == np.float32
    done = 0

    import threading

    stop_now = threading.Event()
    lock = threading.Lock()

    def check() -> None:
        if stop_now.is_set():
            raise _Stopped

    def one_block(start: int) -> int:
        stop = min(last, start + block)
        x: NDArray[Any]
        if single:
            x = _float32_block(vcycle, _permuted_columns(B, perm, start, stop, np.float32),
                               rtol, check)
        else:
            x = _refined_block(vcycle, _permuted_columns(B, perm, start, stop, np.float64),
                               rtol, check)
        with lock:  # fancy-index writes into one array from two threads: one at a time
            _store_block(out, rows_perm, start, stop, x)
        return stop - start

    # scipy's sparse products and numpy release the GIL: blocks run on all cores
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=solver_threads()) as pool:
        futures = [pool.submit(one_block, s) for s in starts]
        try:
            for fut in futures:
                done += fut.result()
                report(0.1 + 0.9 * done / max(k, 1), f"solved {done} of {k} (multigrid CG)")
        except BaseException:
            # a progress callback raised (hcvis.Cancelled): stop the running blocks at
            # their next iteration, drop the waiting ones
            stop_now.set()
            for fut in futures:
                fut.cancel()
            raise
    report(1.0, "solved")


class BlockSolver:
    """The matrix's factor or multigrid hierarchy, set up once, solving column ranges.

    What a Dask worker keeps between blocks (:mod:`hcvis._engine.dask`), and what
    :func:`hcvis._engine.lattice.solve_harmonic` sets up before it lets the matrix go; the
    arithmetic of a block is the in-process solver's (:func:`solve_spd_3d` with the same
    blocks gives the same bits).

    Parameters
    ----------
    A : (n, n) sparse SPD
    method : {"auto", "cholmod", "superlu", "amg"}, keyword-only
    keep_float64 : bool, keyword-only
        Multigrid: keep the float64 matrix that float64 solves refine against (level
        8: 0.7 GB); float32 solves do not need it.
    progress : callable, keyword-only
        ``progress(stage)`` before the set-up starts (it may raise to cancel).
    """

    def __init__(self, A: sp.spmatrix, *, method: str = "auto", keep_float64: bool = True,
                 progress: Callable[[str], None] | None = None) -> None:
        n = A.shape[0]
        self.shape = A.shape
        self.nnz = A.nnz
        self.method = choose_method(n) if method == "auto" else method
        if self.method in ("cholmod", "superlu"):
            if progress is not None:
                progress(f"factoring ({self.method})")
            self._solve = factor(A, self.method, metis=True)
            self.vcycle = None
        else:
            if progress is not None:
                progress("setting up multigrid")
            self.vcycle = BlockVCycle(A, keep_float64=keep_float64)

    def solve(self, B, start: int, stop: int, *, dtype=np.float64,
              rtol: float | None = None) -> NDArray:
        """(n, stop - start) of ``dtype``: columns ``start:stop`` of ``A^-1 B``."""
        dtype = np.dtype(dtype)
        if rtol is None:
            rtol = RTOL32 if dtype == np.float32 else RTOL
        if self.vcycle is None:
            X = np.asarray(self._solve(np.asfortranarray(_dense_columns(B, start, stop))))
            return X.astype(dtype, copy=False)
        perm = self.vcycle.perm
        x: NDArray[Any]
        if dtype == np.float32:
            x = _float32_block(self.vcycle, _permuted_columns(B, perm, start, stop, np.float32),
                               rtol)
        else:
            x = _refined_block(self.vcycle, _permuted_columns(B, perm, start, stop, np.float64),
                               rtol)
        out = np.empty((len(perm), stop - start), dtype=dtype)
        out[perm] = x
        return out
