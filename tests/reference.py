"""The engine's own equations solved densely: a check of the linear solvers only.

The system comes from hcvis's ``assemble``, so this checks the sparse factor and the
multigrid, not the discretisation; for that see ``ghost_reference`` (the equations
written out again) and ``test_reference.py`` (a finite-element reference).
"""

from __future__ import annotations

import numpy as np


def dense_solution(cage, level: int) -> tuple[np.ndarray, np.ndarray]:
    """(unknown node ids (K,), their coordinates (K, N)): the engine's own equations
    solved by a dense LAPACK Cholesky solve, with no sparse factor and nothing of
    ``hcvis._engine.solvers`` / ``hcvis._engine.solvers3d``."""
    import scipy.linalg

    from hcvis._engine.lattice import rasterize_cage, assemble
    from hcvis.field import make_grid

    ras, _, _, dims = rasterize_cage(cage, make_grid(cage, level))
    unknown, A, B, _ = assemble(cage, ras, dims)
    return unknown, scipy.linalg.solve(A.toarray(), B.toarray(), assume_a="pos")
