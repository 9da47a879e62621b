"""Cage validation time (issue #11 item 14): the box-overlap candidates of the 2D
edge-crossing and 3D edge-through-face tests, by the grid of hcvis._checks.sweep, against the
all-pairs search it replaced (measured in the same run, same exact tests after it).

    python benchmarks/bench_validation.py

2D: star-shaped polygons (smooth, and jagged by 5% radial noise) of N vertices,
validate_polygon end to end; baseline: the pair test on all N(N-1)/2 pairs.
3D: icospheres, validate_surface end to end; baseline: the old (edges x faces) box
filter against the grid search (hcvis._checks.sweep) alone, and validate_surface whole. Median of 3 runs (1 for the slow baselines).
"""

from __future__ import annotations

import os
import time

import numpy as np


def _median_time(fn, runs):
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def _all_pairs_2d(v):
    from hcvis._checks.polygon import _pair_test

    n = len(v)
    d = np.roll(v, -1, axis=0) - v
    eps = 1e-12 * float(np.ptp(v, axis=0).max())
    found = False
    for a in range(0, n, 256):  # rows of the upper triangle, blocked
        ia = np.repeat(np.arange(a, min(n, a + 256)), n)
        ib = np.tile(np.arange(n), min(n, a + 256) - a)
        keep = ib > ia
        hit, _ = _pair_test(v, d, ia[keep], ib[keep], n, eps)
        found |= bool(hit.any())
    return found


def _all_pairs_3d(v, tri):
    """The search that was replaced: every edge box against every face box."""
    edges = np.unique(np.sort(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    a, b = v[edges[:, 0]], v[edges[:, 1]]
    f_lo, f_hi = v[tri].min(axis=1), v[tri].max(axis=1)
    e_lo, e_hi = np.minimum(a, b), np.maximum(a, b)
    step = max(1, (1 << 18) // len(tri))
    count = 0
    for lo in range(0, len(edges), step):
        sl = slice(lo, lo + step)
        near = np.ones((len(edges[sl]), len(tri)), dtype=bool)
        for k in range(3):
            near &= (e_lo[sl, None, k] <= f_hi[None, :, k]) & (e_hi[sl, None, k] >= f_lo[None, :, k])
        count += int(near.sum())
    return count


def _grid_search_3d(v, tri):
    """The new search: edge and face boxes through hcvis._checks.sweep.candidate_pairs."""
    from hcvis._checks.sweep import candidate_pairs

    edges = np.unique(np.sort(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    a, b = v[edges[:, 0]], v[edges[:, 1]]
    lower = np.concatenate([np.minimum(a, b), v[tri].min(axis=1)])
    upper = np.concatenate([np.maximum(a, b), v[tri].max(axis=1)])
    n_edges = len(edges)
    return sum(int(((p < n_edges) & (q >= n_edges)).sum())
               for p, q in candidate_pairs(lower, upper))


def main() -> None:
    import pyvista as pv

    from hcvis._checks.polygon import validate_polygon
    from hcvis._checks.surface import validate_surface

    rng = np.random.default_rng(0)
    print(f"2D validate_polygon (load average {os.getloadavg()[0]:.1f} at start)")
    print(f"{'polygon':8s} {'N':>7s} {'hcvis s':>9s} {'all pairs s':>12s} {'speed-up':>9s}")
    for kind in ("smooth", "jagged"):
        for n in (2000, 5000, 20000, 100000):
            t = np.linspace(0, 2 * np.pi, n, endpoint=False)
            r = 1 + 0.3 * np.sin(7 * t) + (0.05 * rng.random(n) if kind == "jagged" else 0)
            v = np.stack([r * np.cos(t), r * np.sin(t)], axis=1)
            ours = _median_time(lambda: validate_polygon(v), 3)
            base = _median_time(lambda: _all_pairs_2d(v), 1) if n <= 5000 else float("nan")
            print(f"{kind:8s} {n:7d} {ours:9.3f} {base:12.3f} {base / ours:8.1f}x")
    print(f"3D validate_surface (load average {os.getloadavg()[0]:.1f})")
    print(f"{'faces':>7s} {'validate s':>11s} {'grid search s':>14s} {'old box filter s':>17s} "
          f"{'search speed-up':>16s}")
    for sub in (3, 4, 5, 6):
        sphere = pv.Icosphere(nsub=sub)
        v, tri = np.asarray(sphere.points), np.asarray(sphere.regular_faces)
        whole = _median_time(lambda: validate_surface(v, tri), 3 if sub < 6 else 1)
        search = _median_time(lambda: _grid_search_3d(v, tri), 3 if sub < 6 else 1)
        base = _median_time(lambda: _all_pairs_3d(v, tri), 1) if sub <= 5 else float("nan")
        print(f"{len(tri):7d} {whole:11.3f} {search:14.3f} {base:17.3f} {base / search:15.1f}x")
    print(f"(load average {os.getloadavg()[0]:.1f} at the end)")


if __name__ == "__main__":
    main()
