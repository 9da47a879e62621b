"""Convergence of 2D harmonic coordinates: error against a solve two levels finer.

Run:  python benchmarks/convergence_2d.py [--top 9]

Cage: the smooth concave 48-vertex "trefoil" of tests/shapes.py. Error: over all N
coordinates at 4,000 random points inside the cage. Second order means the error falls
by about 4 for each level (each halving of the cell).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import hcvis  # noqa: E402
from hcvis._engine.polygon import contains  # noqa: E402
from shapes import trefoil  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top", type=int, default=9, help="finest level compared (its reference is top + 2)")
    args = parser.parse_args()
    cage = hcvis.Cage(trefoil())
    rng = np.random.default_rng(0)
    p = rng.uniform(-1.3, 1.3, size=(12000, 2))
    p = p[contains(cage, p)][:4000]
    levels = range(4, args.top + 3)
    weights = {level: hcvis.harmonic_field(cage, level=level).weights(p) for level in levels}
    print(f"{'level':>5} {'cells':>6} {'RMS error':>10} {'ratio':>6} {'median':>10} {'ratio':>6} {'max':>10}")
    previous = None
    for level in range(4, args.top + 1):
        e = np.abs(weights[level] - weights[level + 2])
        rms, median, worst = np.sqrt(np.mean(e**2)), np.median(e), e.max()
        r1 = f"{previous[0] / rms:6.2f}" if previous else "      "
        r2 = f"{previous[1] / median:6.2f}" if previous else "      "
        print(f"{level:>5} {2**level:>6} {rms:>10.2e} {r1} {median:>10.2e} {r2} {worst:>10.2e}")
        previous = (rms, median)


if __name__ == "__main__":
    main()
