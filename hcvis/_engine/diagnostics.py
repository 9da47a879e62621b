"""How well a field satisfies the properties coordinates must have: :class:`Diagnostics`.

The figures of the coordinates as read, and of the solve that made them before the
store's row correction; :data:`CORRECTION_BOUNDS` says how large a correction a sound
solve leaves. Public as :class:`hcvis.field.Diagnostics` (``field.diagnostics()``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CORRECTION_BOUNDS", "Diagnostics"]

#: Largest correction (:attr:`Diagnostics.correction`) a sound solve leaves, by the
#: store's precision: above it :attr:`Diagnostics.warning` says so. Measured (docs/3d.md,
#: "What the correction hides"): float64 direct solves correct by at most 1.2e-14 on the
#: test cages (bound 1e-9, five orders above); float32 stores by 3e-8 with the direct
#: solve (level 6 and below) and by 2.4e-5 to 6.0e-5 with the float32 multigrid at level 7
#: (relative residual 8e-7: its error grows with the matrix's condition, about 4x a
#: level, so about 2.4e-4 is expected at level 8), bound 1e-3.
CORRECTION_BOUNDS = {"float64": 1e-9, "float32": 1e-3}


@dataclass(frozen=True)
class Diagnostics:
    """How well a field satisfies the properties coordinates must have.

    The first five figures are of the coordinates as read (for a harmonic field: after
    the store's row correction, which makes partition of unity and linear reproduction
    hold to rounding whatever the solve wrote). The ``raw_`` figures, ``correction`` and
    ``residual`` are of the solve that made the field, before that correction: they
    show a bad solve. NaN where they do not apply (a mean-value field, in closed form).

    Attributes
    ----------
    partition_of_unity_error : float
        max |sum_i h_i(p) - 1| over the checked points.
    linear_reproduction_error : float
        max |sum_i h_i(p) C_i - p| over the checked points (in cage units).
    min_coordinate, max_coordinate : float
        Smallest and largest coordinate seen (harmonic: within [0, 1]).
    n_points : int
        How many inside points were checked.
    raw_partition_of_unity_error, raw_linear_reproduction_error : float
        The same two errors of the stored grid rows as the solve wrote them.
    correction : float
        The largest change the clip at 0 and the row correction made to any weight.
    residual : float
        The solve's largest relative residual ||A x - b|| / ||b|| over the columns.
    correction_bound : float
        :data:`CORRECTION_BOUNDS` for the field's storage precision (NaN: none).
    """

    partition_of_unity_error: float
    linear_reproduction_error: float
    min_coordinate: float
    max_coordinate: float
    n_points: int
    raw_partition_of_unity_error: float = float("nan")
    raw_linear_reproduction_error: float = float("nan")
    correction: float = float("nan")
    residual: float = float("nan")
    correction_bound: float = float("nan")

    @property
    def warning(self) -> str | None:
        """One line when the correction exceeds its bound (the solve was not sound), else None."""
        if self.correction > self.correction_bound:  # False for NaN
            return (f"warning: the row correction changed weights by up to "
                    f"{self.correction:.1e}, above the bound {self.correction_bound:.0e} "
                    f"for this precision: the solve is not to be trusted (relative "
                    f"residual {self.residual:.1e})")
        return None

    def solve_text(self) -> str:
        """The solve's figures on one line (empty when there are none)."""
        if np.isnan(self.correction):
            return ""
        return (f"before correction: partition of unity error "
                f"{self.raw_partition_of_unity_error:.1e}, linear reproduction error "
                f"{self.raw_linear_reproduction_error:.1e}; correction {self.correction:.1e}; "
                f"residual {self.residual:.1e}")
