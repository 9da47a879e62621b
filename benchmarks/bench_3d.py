#!/usr/bin/env python
"""3D binding benchmark: time and peak memory of ``hcvis.harmonic_field`` on 3D cages.

Cases (issue 6): a 162-vertex icosphere cage (``pyvista.Icosphere(nsub=2)``) at levels
5, 6 and 7, and a 642-vertex one (``nsub=3``) at level 6. Each case runs in a fresh
subprocess, so its peak memory (``ru_maxrss``, which counts C allocations, unlike
tracemalloc) is its own. In the same run, as the baseline, the way Blender's Mesh
Deform binds (Joshi et al. 2007 on a voxel grid: a sparse LU factorisation, then one
right-hand side at a time) on the same matrix: scipy's SuperLU, one column per solve.

The machine is shared (2 cores): run it when it is quiet, and compare hcvis with the
baseline of the same run, not across runs.

Usage::

    python benchmarks/bench_3d.py                 # all cases + baseline at level 5
    python benchmarks/bench_3d.py --cases 2:5 2:6 --baseline-levels 5 6
    python benchmarks/bench_3d.py --convergence   # the error table of docs/3d.md
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
TARGETS = {  # (nsub, level): (seconds, GB) from issue 6
    (2, 6): (10.0, 2.0),
    (2, 7): (90.0, 8.0),
    (3, 6): (30.0, None),
}
BLENDER = {  # measured on this machine (issue 6): seconds, GB
    (2, 5): (4.0, None),
    (2, 6): (370.0, 4.1),
    (3, 6): (">480", None),
    (2, 7): (">480", 14.6),
}


def _child_hcvis(nsub: int, level: int) -> dict:
    import resource

    import numpy as np
    import pyvista as pv

    import hcvis
    from hcvis._solvers3d import choose_method

    sphere = pv.Icosphere(nsub=nsub)
    cage = hcvis.Cage(sphere.points, sphere.regular_faces)
    stages: list[tuple[float, str]] = []
    start = time.perf_counter()

    def progress(fraction: float, stage: str) -> None:
        stages.append((time.perf_counter() - start, stage))

    cpu0 = time.process_time()
    field = hcvis.harmonic_field(cage, level=level, progress=progress)
    seconds = time.perf_counter() - start
    cpu = time.process_time() - cpu0
    label = np.asarray(field.grid.point_data["label"])
    n_unknown = int(np.count_nonzero(label == hcvis.LABEL_INSIDE) + np.count_nonzero(label == hcvis.LABEL_BOUNDARY))
    rng = np.random.default_rng(0)
    d = rng.normal(size=(2000, 3))
    pts = d / np.linalg.norm(d, axis=1, keepdims=True) * rng.uniform(0, 0.93, size=(2000, 1)) ** (1 / 3)
    diag = field.diagnostics(pts)
    return {
        "method": "hcvis",
        "solver": choose_method(n_unknown),
        "nsub": nsub,
        "level": level,
        "n_vertices": cage.n_vertices,
        "grid": list(field.grid.dimensions),
        "unknowns": n_unknown,
        "seconds": seconds,
        "cpu_seconds": cpu,
        "peak_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9,
        "pou": diag.partition_of_unity_error,
        "lin": diag.linear_reproduction_error,
        "min": diag.min_coordinate,
        "max": diag.max_coordinate,
        "stages": stages,
    }


def _child_baseline(nsub: int, level: int) -> dict:
    """Blender's way on the same matrix: sparse LU, then one right-hand side at a time."""
    import resource

    import numpy as np
    import pyvista as pv
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    import hcvis
    from hcvis._lattice import _rasterize, assemble
    from hcvis.field import make_grid

    sphere = pv.Icosphere(nsub=nsub)
    cage = hcvis.Cage(sphere.points, sphere.regular_faces)
    start = time.perf_counter()
    grid = make_grid(cage, level)
    ras, _, _, dims = _rasterize(cage, grid)
    _, A, B, _ = assemble(cage, ras, dims)
    B = B.toarray()  # Blender keeps dense right-hand sides too
    lu = spla.splu(sp.csc_matrix(A), permc_spec="COLAMD")
    X = np.empty_like(B)
    for j in range(B.shape[1]):
        X[:, j] = lu.solve(np.ascontiguousarray(B[:, j]))
    seconds = time.perf_counter() - start
    return {
        "method": "baseline (SuperLU, one column at a time)",
        "nsub": nsub,
        "level": level,
        "n_vertices": cage.n_vertices,
        "unknowns": int(A.shape[0]),
        "seconds": seconds,
        "peak_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9,
        "pou": float(np.abs(X.sum(axis=1) - 1).max()),
    }


def _child_convergence(levels: list[int], reference: int) -> dict:
    import numpy as np
    import pyvista as pv

    import hcvis

    sphere = pv.Icosphere(nsub=1)
    cage = hcvis.Cage(sphere.points, sphere.regular_faces)
    rng = np.random.default_rng(7)
    d = rng.normal(size=(400, 3))
    pts = d / np.linalg.norm(d, axis=1, keepdims=True) * rng.uniform(0, 0.7, size=(400, 1))
    ref = hcvis.harmonic_field(cage, level=reference).weights(pts)
    rows = []
    for level in levels:
        w = hcvis.harmonic_field(cage, level=level).weights(pts)
        rows.append({"level": level, "max_error": float(np.abs(w - ref).max()),
                     "rms_error": float(np.sqrt(np.mean((w - ref) ** 2)))})
    return {"reference": reference, "n_vertices": cage.n_vertices, "rows": rows}


def _run_child(kind: str, *args: object, timeout: float) -> dict:
    cmd = [sys.executable, os.path.abspath(__file__), "--child", kind, *map(str, args)]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return {"error": f"did not finish in {timeout:.0f} s"}
    if out.returncode != 0:
        return {"error": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else f"exit {out.returncode}"}
    return json.loads(out.stdout.strip().splitlines()[-1])


def _fmt_target(nsub: int, level: int) -> str:
    target = TARGETS.get((nsub, level))
    if target is None:
        return ""
    seconds, gb = target
    return f"<= {seconds:.0f} s" + (f", {gb:.0f} GB" if gb else "")


def _fmt_blender(nsub: int, level: int) -> str:
    b = BLENDER.get((nsub, level))
    if b is None:
        return ""
    seconds, gb = b
    s = seconds if isinstance(seconds, str) else f"{seconds:.0f}"
    return f"{s} s" + (f", {gb} GB" if gb else "")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    parser.add_argument("--cases", nargs="*", default=["2:5", "2:6", "3:6", "2:7"],
                        help="NSUB:LEVEL icosphere cases (default: 2:5 2:6 3:6 2:7)")
    parser.add_argument("--baseline-levels", nargs="*", type=int, default=[5],
                        help="levels at which the 162-vertex baseline runs (default 5)")
    parser.add_argument("--repeat", type=int, default=1, help="runs per case (median)")
    parser.add_argument("--timeout", type=float, default=900.0)
    parser.add_argument("--convergence", action="store_true")
    args = parser.parse_args(argv)

    if args.child:
        kind, *rest = args.child
        if kind == "hcvis":
            result = _child_hcvis(int(rest[0]), int(rest[1]))
        elif kind == "baseline":
            result = _child_baseline(int(rest[0]), int(rest[1]))
        else:
            result = _child_convergence([int(x) for x in rest[1:]], int(rest[0]))
        print(json.dumps(result))
        return 0

    if args.convergence:
        res = _run_child("convergence", 7, 3, 4, 5, 6, timeout=args.timeout)
        if "error" in res:
            print("convergence:", res["error"])
            return 1
        print(f"convergence, {res['n_vertices']}-vertex icosphere cage, 400 points inside "
              f"(radius < 0.7), against level {res['reference']}")
        print("| level | max error | ratio | rms error | ratio |")
        print("|---|---|---|---|---|")
        prev = None
        for row in res["rows"]:
            r1 = f"{prev['max_error'] / row['max_error']:.2f}" if prev else ""
            r2 = f"{prev['rms_error'] / row['rms_error']:.2f}" if prev else ""
            print(f"| {row['level']} | {row['max_error']:.2e} | {r1} | {row['rms_error']:.2e} | {r2} |")
            prev = row
        return 0

    import statistics

    print(f"3D binding, {time.strftime('%Y-%m-%d %H:%M')}, load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print("| cage | level | grid | nodes inside | method | time (median) | peak memory | "
          "PoU error | target | Blender (issue 6) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for level in args.baseline_levels:
        rows.append(("baseline", 2, level))
    for case in args.cases:
        nsub, level = (int(x) for x in case.split(":"))
        rows.append(("hcvis", nsub, level))
    for kind, nsub, level in rows:
        results = [_run_child(kind, nsub, level, timeout=args.timeout) for _ in range(args.repeat)]
        good = [r for r in results if "error" not in r]
        n_vertices = 10 * 4**nsub + 2
        if not good:
            print(f"| {n_vertices} | {level} | | | {kind} | {results[0]['error']} | | | | |")
            continue
        r = good[0]
        seconds = statistics.median(x["seconds"] for x in good)
        peak = max(x["peak_gb"] for x in good)
        method = r["method"] if kind == "baseline" else f"hcvis ({r['solver']})"
        grid = "x".join(str(g) for g in r.get("grid", [])) or ""
        extra = f", cpu {r['cpu_seconds']:.0f} s" if "cpu_seconds" in r else ""
        print(f"| {n_vertices} | {level} | {grid} | {r['unknowns']:,} | {method} | "
              f"{seconds:.1f} s{extra} | {peak:.2f} GB | {r['pou']:.1e} | "
              f"{_fmt_target(nsub, level) if kind == 'hcvis' else ''} | {_fmt_blender(nsub, level)} |",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
