"""Sparse symmetric positive definite solves with many right-hand sides.

All N coordinates share one matrix, so it is factored once and every right-hand side
is solved against the factor, in blocks (so progress can be reported and a solve can be
cancelled between blocks).

Which solver: measured in ``benchmarks/bench_2d.py`` on this project's 2-core machine
(see the README): CHOLMOD (SuiteSparse, through scikit-sparse, with OpenBLAS) is used
when it is installed; scipy's SuperLU is the always-available fallback.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from .._typing import ProgressCallback

__all__ = ["available_methods", "check_method", "factor", "solve_spd", "cholmod_available",
           "METHODS"]


def cholmod_available() -> bool:
    try:
        import sksparse.cholmod  # noqa: F401
    except ImportError:
        return False
    return True


def available_methods() -> tuple[str, ...]:
    """The solver names that work on this machine, best first."""
    return ("cholmod", "superlu") if cholmod_available() else ("superlu",)


#: What ``harmonic_field(solver=...)`` takes.
METHODS = ("auto", "cholmod", "superlu")


def check_method(method: object) -> str:
    """``method`` if it names a solver that works here, else :class:`HcvisInputError`."""
    from ..errors import HcvisInputError

    if not isinstance(method, str) or method not in METHODS:
        raise HcvisInputError(
            f"unknown solver {method!r}: choose one of {', '.join(METHODS)}"
        )
    if method == "cholmod" and not cholmod_available():
        raise HcvisInputError(
            "solver 'cholmod' needs scikit-sparse (pip install 'hcvis[fast]'); "
            "use solver='superlu' or 'auto'"
        )
    return method


def factor(
    A: sp.spmatrix,
    method: str,
    *,
    metis: bool = False,
    progress: Callable[[str], None] | None = None,
) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
    """A solve function ``solve(B) -> X`` of the sparse Cholesky (or LU) factor of ``A``.

    Parameters
    ----------
    A : (n, n) sparse SPD
    method : {"cholmod", "superlu"}
    metis : bool, keyword-only
        CHOLMOD: a supernodal factor with a METIS ordering (the 3D solve; CHOLMOD's
        default AMD ordering when it was built without METIS), else CHOLMOD's own choice.
    progress : callable, keyword-only
        ``progress(stage)`` between the factoring's steps.
    """
    if method == "cholmod":
        if not cholmod_available():
            raise ValueError(
                "solver 'cholmod' needs scikit-sparse (pip install 'hcvis[fast]'); "
                "use solver='superlu' or 'auto'"
            )
        from sksparse.cholmod import analyze

        A = sp.csc_matrix(A)
        if not metis:
            symbolic = analyze(A)  # ordering and symbolic factor
        else:
            try:
                symbolic = analyze(A, mode="supernodal", ordering_method="metis")
            except Exception:  # CHOLMOD built without METIS: its default (AMD) ordering
                symbolic = analyze(A, mode="supernodal")
        if progress is not None:
            progress("factoring (cholmod, numeric)")
        symbolic.cholesky_inplace(A)
        solve: Callable[[NDArray[np.float64]], NDArray[np.float64]] = symbolic
        return solve
    if method == "superlu":
        lu = spla.splu(
            sp.csc_matrix(A),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
        lu_solve: Callable[[NDArray[np.float64]], NDArray[np.float64]] = lu.solve
        return lu_solve
    raise ValueError(f"unknown solver {method!r}: choose one of auto, cholmod, superlu")


def solve_spd(
    A: sp.spmatrix,
    B: NDArray[np.float64],
    *,
    method: str = "auto",
    block: int | None = None,
    progress: ProgressCallback | None = None,
    progress_range: tuple[float, float] = (0.0, 1.0),
) -> NDArray[np.float64]:
    """Solve ``A X = B`` for a sparse SPD ``A`` (n, n) and dense ``B`` (n, k).

    Parameters
    ----------
    A : (n, n) sparse
    B : (n, k) float
    method : {"auto", "cholmod", "superlu"}, keyword-only
    block : int, keyword-only
        Right-hand sides solved per call (progress is reported between blocks); by
        default all at once up to 2e7 entries (2D level 10), else 8 at a time, and at
        most 12 at a time when ``progress`` is given.
    progress : callable, keyword-only
        ``progress(fraction, stage)``; may raise :class:`hcvis.Cancelled`.

    Returns
    -------
    X : (n, k) float64
    """
    if method == "auto":
        method = available_methods()[0]
    lo, hi = progress_range
    if progress is not None:
        progress(lo, f"factoring ({method})")
    solve = factor(
        A, method,
        progress=None if progress is None else (lambda stage: progress(lo + (hi - lo) * 0.1, stage)),
    )
    k = B.shape[1]
    if block is None:
        block = k if B.shape[0] * k <= 20_000_000 else 8
        if progress is not None:
            # blocks of 12 report progress (and let Cancel in) about every 0.2 s at 2D
            # level 10 for 9% more solve time than one block (measured: 0.60 s vs 0.55 s
            # for 34 columns at load 1.7; blocks of 8: 0.76 s)
            block = min(block, 12)
    X = np.empty_like(B, dtype=np.float64)
    for start in range(0, k, block):
        stop = min(k, start + block)
        if progress is not None:
            progress(lo + (hi - lo) * (0.2 + 0.8 * start / k), f"solving {start + 1}-{stop} of {k}")
        X[:, start:stop] = solve(np.ascontiguousarray(B[:, start:stop]))
    return X
