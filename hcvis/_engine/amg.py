"""Smoothed-aggregation algebraic multigrid, applied to blocks of right-hand sides.

The preconditioner of the 3D solve (:mod:`hcvis._engine.solvers3d`): a hierarchy built once
from the lattice matrix (pyamg's aggregates, Jacobi-smoothed prolongators, Galerkin
coarse matrices, :func:`smoothed_aggregation`) and a symmetric V-cycle
(:class:`BlockVCycle`) whose every operation is a sparse x dense product on a whole
(n, k) block, red-black Gauss-Seidel on the fine level (:func:`two_colouring`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

__all__ = ["BlockVCycle", "two_colouring", "smoothed_aggregation"]

class _Level:
    __slots__ = ("A", "P", "R", "omega_dinv")

    def __init__(self, A, P, R, omega_dinv):
        self.A, self.P, self.R, self.omega_dinv = A, P, R, omega_dinv


def two_colouring(A: sp.spmatrix) -> NDArray[np.int8] | None:
    """Colours 0/1 with every off-diagonal coupling two colours, or None if impossible.

    The 7-point lattice matrix is bipartite (the parity of i + j + k), which makes
    red-black Gauss-Seidel possible. Found by breadth-first search, one frontier at a
    time (vectorised), so no grid coordinates are needed.
    """
    from scipy.sparse.csgraph import connected_components

    A = sp.csr_matrix(A)
    n = A.shape[0]
    colour = np.full(n, -1, dtype=np.int8)
    n_comp, comp = connected_components(A, directed=False)
    starts = np.unique(comp, return_index=True)[1]
    for start in starts:
        frontier = np.array([start])
        colour[start] = 0
        c = 0
        while frontier.size:
            c ^= 1
            nb = A[frontier].indices
            nb = np.unique(nb[colour[nb] < 0])
            colour[nb] = c
            frontier = nb
    off = sp.triu(A, k=1).tocoo()
    if np.any(colour[off.row] == colour[off.col]):
        return None
    return colour


def _power_rho(a: sp.csr_matrix, diag: NDArray[np.float64], steps: int = 30) -> float:
    """Spectral radius of D^-1 A by power iteration (D^-1 A is similar to an SPD matrix)."""
    x = np.random.default_rng(0).standard_normal(a.shape[0])
    rho = 0.0
    for _ in range(steps):
        y = (a @ x) / diag
        rho = float(np.linalg.norm(y) / np.linalg.norm(x))
        x = y / np.linalg.norm(y)
    return rho


def smoothed_aggregation(
    A: sp.csr_matrix, *, max_coarse: int = 500, max_levels: int = 10
) -> tuple[list[sp.csr_matrix], list[sp.csr_matrix]]:
    """Smoothed-aggregation hierarchy: matrices A_0 = A, A_1, ... and prolongators P_l.

    Aggregates from pyamg (symmetric strength, theta 0; standard aggregation); the
    tentative prolongator of the constant vector; one Jacobi smoothing step
    P = (I - 4/3 / rho(D^-1 A) D^-1 A) T; Galerkin coarse matrices P^T A P. The same
    recipe as pyamg's ``smoothed_aggregation_solver`` with its defaults, built with
    plain CSR products: pyamg's own set-up spent 6 of its 9.5 s at level 7 in
    ``abs()`` of a 1x1-block BSR matrix, or an Arnoldi estimate of rho otherwise.
    """
    from pyamg.aggregation import fit_candidates, standard_aggregation
    from pyamg.strength import symmetric_strength_of_connection

    matrices = [sp.csr_matrix(A)]
    prolongators: list[sp.csr_matrix] = []
    while matrices[-1].shape[0] > max_coarse and len(matrices) < max_levels:
        a = matrices[-1]
        strength = symmetric_strength_of_connection(a, theta=0.0)
        aggregates = standard_aggregation(strength)[0]
        if aggregates.shape[1] == 0 or aggregates.shape[1] >= a.shape[0]:
            break
        tentative = sp.csr_matrix(fit_candidates(aggregates, np.ones((a.shape[0], 1)))[0])
        diag = a.diagonal()
        rho = (
            float(np.max(np.asarray(abs(a).sum(axis=1)).ravel() / diag))
            if len(matrices) == 1
            else 1.05 * _power_rho(a, diag)
        )
        smooth = sp.diags((4.0 / 3.0 / rho) / diag) @ a
        p = (tentative - smooth @ tentative).tocsr()
        p.eliminate_zeros()
        coarse = (p.T @ (a @ p)).tocsr()
        coarse = 0.5 * (coarse + coarse.T)  # exactly symmetric despite rounding
        prolongators.append(p)
        matrices.append(sp.csr_matrix(coarse))
    return matrices, prolongators


class _RedBlackMatrix:
    """A red-first bipartite matrix [[D_r, A_rb], [A_br, D_b]] from its parts (``@`` a block)."""

    def __init__(self, diagonal: NDArray, a_rb: sp.csr_matrix, a_br: sp.csr_matrix) -> None:
        self.diagonal, self.a_rb, self.a_br = diagonal, a_rb, a_br
        self.n_red = a_rb.shape[0]
        n = self.n_red + a_br.shape[0]
        self.shape = (n, n)

    def __matmul__(self, p: NDArray) -> NDArray:
        nr = self.n_red
        out = np.multiply(self.diagonal, p)
        out[:nr] += self.a_rb @ p[nr:]
        out[nr:] += self.a_br @ p[:nr]
        return out


class BlockVCycle:
    """A symmetric multigrid V-cycle applied to (n, k) float32 blocks.

    The hierarchy is smoothed aggregation (:func:`smoothed_aggregation`: pyamg's
    aggregates, Jacobi-smoothed prolongators, Galerkin coarse matrices); the cycle is
    ours so that every operation is a sparse x dense product on a whole block. Smoothing, chosen by measurement (PCG iterations to 1e-10
    at level 6: Jacobi everywhere 17, this 13; pyamg's own symmetric Gauss-Seidel 10
    but one right-hand side at a time and twice the work per cycle):

    * the fine level, when its matrix is bipartite (``two_colouring``), by red-black
      Gauss-Seidel: red then black before the coarse correction, black then red after
      it (so the cycle is symmetric); after the first half-sweep from zero the black
      residual is exactly zero, so the residual costs half a product;
    * the coarse levels by two weighted-Jacobi sweeps before and after (weight
      4 / (3 rho), rho by power iteration: Gershgorin overestimates it 1.7x there);
    * the coarsest by a dense Cholesky solve.

    The fine-level unknowns are reordered red first: apply the cycle to vectors in
    ``perm`` order (``b[perm]``). ``A`` is the reordered float64 matrix, None when set
    up with ``keep_float64=False`` (float32 solves need only :attr:`fine_matrix32`).
    """

    def __init__(
        self,
        A: sp.spmatrix,
        *,
        coarse_sweeps: int = 2,
        max_coarse: int = 500,
        dtype=np.float32,
        keep_float64: bool = True,
    ):
        import scipy.linalg as sla

        A = sp.csr_matrix(A, dtype=np.float64)
        colour = two_colouring(A)
        if colour is None:
            self.perm = np.arange(A.shape[0])
            self.n_red = 0
        else:
            self.perm = np.r_[np.flatnonzero(colour == 0), np.flatnonzero(colour == 1)]
            self.n_red = int((colour == 0).sum())
            A = A[self.perm][:, self.perm].tocsr()
        self.A = A  # the reordered float64 matrix
        matrices, prolongators = smoothed_aggregation(A, max_coarse=max_coarse)
        self.coarse_sweeps = coarse_sweeps
        self.dtype = dtype
        self.levels: list[_Level] = []
        for i, (a, p) in enumerate(zip(matrices[:-1], prolongators)):
            diag = a.diagonal()
            if i == 0:
                # the lattice matrix is diagonally dominant: Gershgorin's bound (<= 2) is
                # sharp (measured rho(D^-1 A) = 1.99 at level 6)
                rho = float(np.max(np.asarray(abs(a).sum(axis=1)).ravel() / diag))
            else:
                rho = 1.1 * _power_rho(a, diag)
            omega = 4.0 / (3.0 * rho)
            p32 = p.astype(dtype)
            self.levels.append(
                _Level(
                    a.astype(dtype),
                    p32,
                    p32.T.tocsr(),
                    (omega / diag).astype(dtype)[:, None],
                )
            )
        if self.n_red and self.levels:
            fine = self.levels[0]
            nr = self.n_red
            a32 = fine.A
            self._a_rb = a32[:nr, nr:].tocsr()
            self._a_br = a32[nr:, :nr].tocsr()
            self._r_red = fine.R[:, :nr].tocsr()
            self._dinv = (1.0 / matrices[0].diagonal()).astype(dtype)[:, None]
            # the cycle reads only the splits on the fine level: the CG's products use
            # them too (_RedBlackMatrix), so the whole float32 fine matrix and R go
            # (level 8: 0.6 GB less)
            self._fine32 = _RedBlackMatrix(a32.diagonal()[:, None], self._a_rb, self._a_br)
            fine.A = None
            fine.R = None
            if not keep_float64:
                # float32 solves check their residual with the splits: the float64
                # matrix (level 8: 0.7 GB) is needed only by float64 refinement
                self.A = None
        self.coarse = sla.cho_factor(matrices[-1].toarray())
        self.n_levels = len(matrices)
        self.operator_complexity = float(sum(m.nnz for m in matrices) / matrices[0].nnz)

    @property
    def fine_matrix32(self):
        """The (reordered) fine matrix in the cycle's precision (``@`` a block)."""
        if self.n_red and self.levels:
            return self._fine32
        return self.levels[0].A if self.levels else self.A.astype(self.dtype)

    def __call__(self, b: NDArray) -> NDArray:
        if self.n_red and self.levels:
            return self._fine_red_black(b)
        return self._cycle(0, b)

    def _fine_red_black(self, b: NDArray) -> NDArray:
        nr = self.n_red
        d_red, d_black = self._dinv[:nr], self._dinv[nr:]
        b_red, b_black = b[:nr], b[nr:]
        x = np.empty_like(b)
        x_red, x_black = x[:nr], x[nr:]
        np.multiply(d_red, b_red, out=x_red)
        np.subtract(b_black, self._a_br @ x_red, out=x_black)
        x_black *= d_black
        # residual: zero on black rows, -A_rb x_black on red ones; the cycle is linear,
        # so the coarse correction of the negated residual is subtracted
        minus_r_red = self._a_rb @ x_black
        x -= self.levels[0].P @ self._cycle(1, self._r_red @ minus_r_red)
        np.subtract(b_black, self._a_br @ x_red, out=x_black)
        x_black *= d_black
        np.subtract(b_red, self._a_rb @ x_black, out=x_red)
        x_red *= d_red
        return x

    def _cycle(self, i: int, b: NDArray) -> NDArray:
        import scipy.linalg as sla

        if i == len(self.levels):
            return sla.cho_solve(self.coarse, b.astype(np.float64)).astype(self.dtype)
        lv = self.levels[i]
        x = lv.omega_dinv * b
        for _ in range(self.coarse_sweeps - 1):
            x += lv.omega_dinv * (b - lv.A @ x)
        r = b - lv.A @ x
        x += lv.P @ self._cycle(i + 1, lv.R @ r)
        for _ in range(self.coarse_sweeps):
            x += lv.omega_dinv * (b - lv.A @ x)
        return x
