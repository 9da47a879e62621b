"""2D harmonic coordinates: hcvis against the seed report's method, and solver choice.

Run:  python benchmarks/bench_2d.py            (about 1-2 minutes on 2 cores)
      python benchmarks/bench_2d.py --quick    (levels 6-8, reference level 10)

Every case runs in a fresh subprocess, so peak memory (ru_maxrss, which counts the C
allocations of the sparse factorisation too) is that case's own. Accuracy is measured
against a much finer hcvis solve at 20,000 random points inside the cage (for the seed,
at the centres of its interior cells). Times are medians of repeated runs in the same
process (the first run, which imports libraries, is discarded).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def star_cage(n_tips: int = 16, inner: float = 0.45):
    """The benchmark cage: a 32-vertex star-shaped concave polygon."""
    n = 2 * n_tips
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    radius = np.where(np.arange(n) % 2 == 0, 1.0, inner)
    return np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)


def sample_points(n=20_000, seed=0):
    import hcvis
    from hcvis._engine.polygon import contains

    cage = hcvis.Cage(star_cage())
    rng = np.random.default_rng(seed)
    p = rng.uniform(-1, 1, size=(3 * n, 2))
    return p[contains(cage, p)][:n]


def _peak_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_case(kind: str, level: int, solver: str, repeats: int, out: str) -> dict:
    """Runs inside the subprocess."""
    import hcvis

    cage = hcvis.Cage(star_cage())
    times = []
    if kind == "seed":
        sys.path.insert(0, str(HERE))
        from seed_baseline import seed_coordinates

        for _ in range(repeats):
            t0 = time.perf_counter()
            centres, values, labels = seed_coordinates(cage.vertices, level=level)
            times.append(time.perf_counter() - t0)
        keep = labels == 2
        np.save(out + ".points.npy", centres[keep])
        np.save(out + ".npy", values[keep])
    else:
        pts = sample_points() if level < 99 else None
        hcvis.harmonic_field(cage, level=3, solver=solver)  # warm up imports
        base = _peak_mb()
        for _ in range(repeats):
            t0 = time.perf_counter()
            field = hcvis.harmonic_field(cage, level=level, solver=solver)
            times.append(time.perf_counter() - t0)
        peak = _peak_mb() - base  # before reading weights: the cost of the field itself
        np.save(out + ".points.npy", pts)
        np.save(out + ".npy", field.weights(pts))
        if os.path.exists(out + ".seed-points.npy"):
            seed_pts = np.load(out + ".seed-points.npy")
            np.save(out + ".at-seed.npy", field.weights(seed_pts))
        return {"times": times, "peak_mb": peak}
    return {"times": times, "peak_mb": _peak_mb()}


def spawn(kind, level, solver, repeats, tmp, seed_points=None):
    out = os.path.join(tmp, f"{kind}-{level}-{solver}")
    if seed_points is not None:
        np.save(out + ".seed-points.npy", seed_points)
    cmd = [sys.executable, __file__, "--case", kind, str(level), solver, str(repeats), out]
    res = subprocess.run(cmd, capture_output=True, text=True, check=True)
    data = json.loads(res.stdout.strip().splitlines()[-1])
    data["values"] = np.load(out + ".npy")
    data["points"] = np.load(out + ".points.npy")
    if seed_points is not None:
        data["at_seed"] = np.load(out + ".at-seed.npy")
    return data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--case", nargs=5, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.case:
        kind, level, solver, repeats, out = args.case
        print(json.dumps(run_case(kind, int(level), solver, int(repeats), out)))
        return

    import hcvis
    from hcvis._engine.solvers import available_methods

    levels = [6, 7, 8] if args.quick else [6, 7, 8, 9, 10]
    ref_level = 10 if args.quick else 11
    print(f"cage: 32-vertex star; reference: hcvis level {ref_level}; "
          f"solvers available: {', '.join(available_methods())}")
    with tempfile.TemporaryDirectory() as tmp:
        seed = spawn("seed", 6, "-", 5, tmp)
        seed_med = float(np.median(seed["times"]))
        ref = spawn("hcvis", ref_level, "auto", 1, tmp, seed_points=seed["points"])

        def error(values, truth):
            e = np.abs(values - truth)
            e = e[~np.isnan(e).any(axis=1)]
            return float(np.median(e)), float(e.max())

        def error_against_reference(data):
            return error(data["values"], ref["values"])

        rows = []
        rows.append(("seed (Jacobi, snapped)", 6, "-", seed_med, seed["peak_mb"],
                     *error(seed["values"], ref["at_seed"]), 1.0))
        same = spawn("hcvis", 6, "auto", 21, tmp, seed_points=seed["points"])
        rows.append(("hcvis at the seed's pts", 6, "auto", float(np.median(same["times"])),
                     same["peak_mb"], *error(same["at_seed"], ref["at_seed"]),
                     seed_med / float(np.median(same["times"]))))
        for solver in available_methods():
            for level in levels:
                repeats = {6: 21, 7: 21, 8: 7}.get(level, 3)
                d = spawn("hcvis", level, solver, repeats, tmp)
                med = float(np.median(d["times"]))
                rows.append((f"hcvis ({solver})", level, solver, med, d["peak_mb"],
                             *error_against_reference(d), seed_med / med))
    header = f"{'method':<24}{'level':>6}{'time s':>10}{'+MB':>9}{'median err':>12}{'max err':>10}{'vs seed':>9}"
    print(header)
    print("-" * len(header))
    for name, level, _, t, mb, med, mx, speed in rows:
        print(f"{name:<24}{level:>6}{t:>10.4f}{mb:>9.0f}{med:>12.2e}{mx:>10.2e}{speed:>8.3g}x")
    print("time: median of 21 runs (levels 6-7), 7 (level 8), 3 (levels 9-10) in one process, "
          "after a warm-up;\n+MB: growth of that process's peak resident memory (ru_maxrss) "
          "over its level after imports and warm-up (the seed row: whole process)")


if __name__ == "__main__":
    main()
