#!/usr/bin/env python
"""3D binding benchmark: time and peak memory of ``hcvis.harmonic_field`` on 3D cages.

Cases (issues 6 and 14): ``CAGE:LEVEL`` with CAGE one of ``ico2`` (a 162-vertex
icosphere, ``pyvista.Icosphere(nsub=2)``), ``ico3`` (642 vertices) and ``char`` (a
110-vertex character-like cage made in code, :func:`character_cage`: a figure with a
head, arms spread, one reaching forward, legs apart in a stride). Each case runs in a
fresh subprocess, so its peak memory (``ru_maxrss``, which counts C allocations, unlike
tracemalloc) is its own. ``--save .vtkhdf`` also writes the field and reads it back in
another fresh process (seconds, size, peak). ``--tree PATH`` runs the same cases with the
hcvis of another checkout (e.g. a ``git worktree`` of an older commit: today's figures
beside the new ones, in the same run). In the same run, as the Blender baseline, the way
Blender's Mesh Deform binds (Joshi et al. 2007 on a voxel grid: a sparse LU
factorisation, then one right-hand side at a time) on the same matrix: scipy's SuperLU,
one column per solve.

The machine is shared (2 cores): run it when it is quiet, and compare hcvis with the
baseline of the same run, not across runs.

Usage::

    python benchmarks/bench_3d.py                 # all cases + baseline at level 5
    python benchmarks/bench_3d.py --cases 2:5 2:6 --baseline-levels 5 6
    python benchmarks/bench_3d.py --convergence   # the error table of docs/3d.md
    python benchmarks/bench_3d.py --cases ico2:8 char:8 --baseline-levels --save .vtkhdf \
        --memory 12
    python benchmarks/bench_3d.py --cases ico2:6 ico2:7 --baseline-levels --tree /tmp/old
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
TARGETS = {  # (cage, level): (seconds, GB) from issues 6 and 14
    ("ico2", 6): (10.0, 2.0),
    ("ico2", 7): (40.0, 3.0),
    ("ico3", 6): (30.0, None),
    ("ico2", 8): (600.0, 12.0),
    ("char", 8): (480.0, 12.0),
}
#: Before issue 14 (this machine, docs/3d.md, load average 0.7 to 6 while measuring):
#: seconds (cpu seconds), GB
TODAY = {
    ("ico2", 6): "12.8 s (cpu 9 s), 0.97 GB",
    ("ico2", 7): "225 s (cpu 134 s), 4.75 GB; 75 s, 6.3 GB quiet",
    ("ico2", 8): "refused (its estimate: 69 GB)",
    ("char", 8): "not run: its own estimate 16.3 GB, over a 12 GB share",
}
BLENDER = {  # measured on this machine (issue 6): seconds, GB
    ("ico2", 5): (4.0, None),
    ("ico2", 6): (370.0, 4.1),
    ("ico3", 6): (">480", None),
    ("ico2", 7): (">480", 14.6),
}


def _capsule_distance(points, a, b, radius):
    import numpy as np

    a, b = np.asarray(a, float), np.asarray(b, float)
    ab = b - a
    t = np.clip(((points - a) @ ab) / (ab @ ab), 0, 1)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1) - radius


def character_cage(n_vertices: int = 110):
    """A character-like closed cage of ``n_vertices`` vertices (about 2 units tall).

    Capsules (torso, head, two arms spread, one reaching forward, two legs apart in a
    stride) blended by their minimum distance, contoured on a 72^3 image and decimated
    (VTK's quadric decimation) to the vertex count; checked by ``hcvis.Cage``.
    """
    import numpy as np
    import pyvista as pv

    import hcvis

    parts = [
        ((0, 0, -0.05), (0, 0, 0.55), 0.24),          # torso
        ((0, 0, 0.78), (0, 0, 0.86), 0.15),           # head
        ((-0.2, 0, 0.5), (-0.85, 0.1, 0.3), 0.075),   # left arm, spread
        ((0.2, 0, 0.5), (0.8, -0.35, 0.45), 0.075),   # right arm, reaching forward
        ((-0.12, 0, -0.1), (-0.3, 0.3, -1.0), 0.09),  # left leg, striding
        ((0.12, 0, -0.1), (0.25, -0.25, -1.0), 0.09), # right leg
    ]
    lower, upper = np.array([-1.1, -0.6, -1.2]), np.array([1.05, 0.55, 1.1])
    image = pv.ImageData(dimensions=(72, 72, 72), origin=lower, spacing=(upper - lower) / 71)
    points = np.asarray(image.points)
    image.point_data["d"] = np.min([_capsule_distance(points, *p) for p in parts], axis=0)
    surface = image.contour([0.0], scalars="d").triangulate().clean()
    surface = surface.decimate(1 - (2 * n_vertices - 4) / surface.n_cells).clean()
    return hcvis.Cage(surface.points, surface.regular_faces)


def make_cage(name: str):
    import pyvista as pv

    import hcvis

    if name == "char":
        return character_cage()
    if not name.startswith("ico"):
        raise SystemExit(f"unknown cage {name!r}: ico2, ico3 or char")
    sphere = pv.Icosphere(nsub=int(name[3:]))
    return hcvis.Cage(sphere.points, sphere.regular_faces)


def _inside_sample(cage, count: int = 2000):
    import numpy as np

    from hcvis._engine.surface import contains

    rng = np.random.default_rng(0)
    lower, upper = cage.bounds
    pts = rng.uniform(lower, upper, size=(count * 8, 3))
    return pts[contains(cage, pts)][:count]


def _child_hcvis(name: str, level: int, precision: str, memory: float, save: str,
                 workdir: str) -> dict:
    import inspect
    import resource

    import numpy as np

    import hcvis
    from hcvis._engine.solvers3d import choose_method

    cage = make_cage(name)
    stages: list[tuple[float, str]] = []
    start = time.perf_counter()

    def progress(fraction: float, stage: str) -> None:
        stages.append((round(time.perf_counter() - start, 1), stage))

    options = {}
    new_api = "precision" in inspect.signature(hcvis.harmonic_field).parameters
    path = os.path.join(workdir, f"bench_{name}_{level}{save}") if save else None
    if new_api:
        options = {"precision": precision or None, "output": path,
                   "memory_limit": memory * 1e9 if memory else None}
    cpu0 = time.process_time()
    field = hcvis.harmonic_field(cage, level=level, progress=progress, **options)
    seconds = time.perf_counter() - start
    cpu = time.process_time() - cpu0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9
    if new_api:
        n_unknown = int(field.store.n_stored)
        store = f"{field.store.dtype}, {field.store.nbytes / 1e9:.2f} GB"
    else:
        label = np.asarray(field.grid.point_data["label"])
        n_unknown = int(np.count_nonzero(label != hcvis.LABEL_OUTSIDE))
        store = "dense float64"
    pts = _inside_sample(cage)
    diag = field.diagnostics(pts)
    result = {
        "method": "hcvis",
        "solver": choose_method(n_unknown),
        "cage": name,
        "level": level,
        "n_vertices": cage.n_vertices,
        "grid": [int(d) for d in field.grid.dimensions] if not new_api
        else [int(d) for d in field.store.dims],
        "unknowns": n_unknown,
        "store": store,
        "seconds": seconds,
        "cpu_seconds": cpu,
        "peak_gb": peak,
        "pou": diag.partition_of_unity_error,
        "lin": diag.linear_reproduction_error,
        "min": diag.min_coordinate,
        "max": diag.max_coordinate,
        "stages": stages[:: max(1, len(stages) // 40)],
    }
    if os.environ.get("BENCH_3D_WEIGHTS"):  # for --against-float64: the sampled weights
        np.save(os.environ["BENCH_3D_WEIGHTS"], field.weights(pts))
    if path:
        t = time.perf_counter()
        field.save(path)
        result["save_seconds"] = time.perf_counter() - t
        result["file_gb"] = os.path.getsize(path) / 1e9
        result["save_peak_gb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9
        result["file"] = path
        np.save(path + ".points.npy", pts)
        np.save(path + ".weights.npy", field.weights(pts))
    return result


def _worker_peak(dask_worker=None) -> int:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _client_estimate(cage, level: int) -> int:
    """hcvis's memory check's estimate for this field (what harmonic_field checks), plus
    what Python and the libraries hold (``_memory.BASELINE_BYTES``)."""
    from hcvis._engine import memory as _memory

    return _memory.plan_field(cage, level).peak + _memory.BASELINE_BYTES


def _child_dask(name: str, level: int, workers: int, threads: int = 0) -> dict:
    """harmonic_field on a LocalCluster of ``workers`` processes of ``threads`` threads
    each (0: hcvis._engine.dask.local_client's default; start-up not counted)."""
    import numpy as np

    import hcvis
    from hcvis._engine.dask import local_client

    cage = make_cage(name)
    client = local_client(workers, threads_per_worker=threads or None)
    threads = sum(client.nthreads().values()) // workers
    try:
        client.run(lambda: __import__("hcvis._engine.lattice"))  # imports are start-up too
        blocks: list[float] = []
        start = time.perf_counter()

        def progress(fraction: float, stage: str) -> None:
            if "(Dask)" in stage:
                blocks.append(time.perf_counter() - start)

        field = hcvis.harmonic_field(cage, level=level, client=client, progress=progress)
        seconds = time.perf_counter() - start
        worker_peak = max(client.run(_worker_peak).values())
        client_peak = _worker_peak()  # this process: the client, before the in-process run
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()
    start = time.perf_counter()
    local = hcvis.harmonic_field(cage, level=level)
    local_seconds = time.perf_counter() - start
    n_blocks = len(blocks)
    return {
        "cage": name, "level": level, "workers": workers, "threads": threads,
        "seconds": seconds, "in_process_seconds": local_seconds,
        "worker_peak_gb": worker_peak / 1e9, "client_peak_gb": client_peak / 1e9,
        "client_estimate_gb": _client_estimate(cage, level) / 1e9,
        "blocks": n_blocks, "first_block": blocks[0] if blocks else None,
        "bytes_per_block": int(field.store.n_stored * field.store.values.itemsize
                               * -(-cage.n_vertices // max(n_blocks, 1))),
        "max_difference": float(np.abs(field.store.values.astype(float)
                                       - local.store.values).max()),
    }


def _child_load(path: str) -> dict:
    import resource

    import numpy as np

    import hcvis

    start = time.perf_counter()
    field = hcvis.CoordinateField.load(path)
    seconds = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9
    pts = np.load(path + ".points.npy")
    same = float(np.abs(field.weights(pts) - np.load(path + ".weights.npy")).max())
    return {"load_seconds": seconds, "load_peak_gb": peak, "max_difference": same}


def _child_baseline(name: str, level: int) -> dict:
    """Blender's way on the same matrix: sparse LU, then one right-hand side at a time."""
    import resource

    import numpy as np
    import pyvista as pv
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    import hcvis
    from hcvis._engine import lattice as _lattice
    from hcvis._engine.lattice import assemble

    # rasterize_cage was _rasterize before 2026-12-15 (a --tree baseline may be older)
    rasterize_cage = getattr(_lattice, "rasterize_cage", None) or _lattice._rasterize
    from hcvis.field import make_grid

    cage = make_cage(name)
    start = time.perf_counter()
    grid = make_grid(cage, level)
    ras, _, _, dims = rasterize_cage(cage, grid)
    _, A, B, _ = assemble(cage, ras, dims)
    B = B.toarray()  # Blender keeps dense right-hand sides too
    lu = spla.splu(sp.csc_matrix(A), permc_spec="COLAMD")
    X = np.empty_like(B)
    for j in range(B.shape[1]):
        X[:, j] = lu.solve(np.ascontiguousarray(B[:, j]))
    seconds = time.perf_counter() - start
    return {
        "method": "baseline (SuperLU, one column at a time)",
        "cage": name,
        "level": level,
        "n_vertices": cage.n_vertices,
        "unknowns": int(A.shape[0]),
        "seconds": seconds,
        "peak_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9,
        "pou": float(np.abs(X.sum(axis=1) - 1).max()),
    }


def _child_columns(name: str, level: int, count: int) -> dict:
    """The first ``count`` columns solved in float32 (the store's solve) and in float64
    (refined to 1e-12) with one hierarchy: what float32 costs, at every unknown."""
    import numpy as np

    from hcvis._engine import lattice as _lattice
    from hcvis._engine.lattice import assemble

    # rasterize_cage was _rasterize before 2026-12-15 (a --tree baseline may be older)
    rasterize_cage = getattr(_lattice, "rasterize_cage", None) or _lattice._rasterize
    from hcvis._engine.solvers3d import BlockSolver
    from hcvis.grid import make_grid

    cage = make_cage(name)
    grid = make_grid(cage, level)
    ras, _, _, dims = rasterize_cage(cage, grid)
    _, A, B, _ = assemble(cage, ras, dims)
    del ras
    solver = BlockSolver(A, method="amg")
    t = time.perf_counter()
    x32 = solver.solve(B, 0, count, dtype=np.float32)
    t32 = time.perf_counter() - t
    t = time.perf_counter()
    x64 = solver.solve(B, 0, count, dtype=np.float64)
    t64 = time.perf_counter() - t
    diff = np.abs(x32 - x64)
    return {"cage": name, "level": level, "columns": count, "unknowns": int(A.shape[0]),
            "max_difference": float(diff.max()), "rms_difference": float(np.sqrt(np.mean(diff ** 2))),
            "largest_value": float(x64.max()), "seconds32": t32, "seconds64": t64}


def _child_convergence(levels: list[int], reference: int) -> dict:
    import numpy as np
    import pyvista as pv

    import hcvis

    sphere = pv.Icosphere(nsub=1)
    cage = hcvis.Cage(sphere.points, sphere.regular_faces)
    rng = np.random.default_rng(7)
    d = rng.normal(size=(400, 3))
    pts = d / np.linalg.norm(d, axis=1, keepdims=True) * rng.uniform(0, 0.7, size=(400, 1))
    import inspect

    # at most 12 GB (the machine is shared) where the code can be told so
    options = ({"memory_limit": 12e9}
               if "memory_limit" in inspect.signature(hcvis.harmonic_field).parameters else {})
    ref = hcvis.harmonic_field(cage, level=reference, **options).weights(pts)
    rows = []
    for level in levels:
        w = hcvis.harmonic_field(cage, level=level, **options).weights(pts)
        rows.append({"level": level, "max_error": float(np.abs(w - ref).max()),
                     "rms_error": float(np.sqrt(np.mean((w - ref) ** 2)))})
    return {"reference": reference, "n_vertices": cage.n_vertices, "rows": rows}


def _run_child(kind: str, *args: object, timeout: float, tree: str | None = None,
               env: dict | None = None) -> dict:
    cmd = [sys.executable, os.path.abspath(__file__), "--child", kind, *map(str, args)]
    env = dict(os.environ, **(env or {}),
               PYTHONPATH=os.path.abspath(tree or os.path.join(HERE, "..")))
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False,
                             env=env)
    except subprocess.TimeoutExpired:
        return {"error": f"did not finish in {timeout:.0f} s"}
    if out.returncode != 0:
        return {"error": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else f"exit {out.returncode}"}
    return json.loads(out.stdout.strip().splitlines()[-1])


def _fmt_target(name: str, level: int) -> str:
    target = TARGETS.get((name, level))
    if target is None:
        return ""
    seconds, gb = target
    return f"<= {seconds:.0f} s" + (f", {gb:.0f} GB" if gb else "")


def _fmt_blender(name: str, level: int) -> str:
    b = BLENDER.get((name, level))
    if b is None:
        return ""
    seconds, gb = b
    s = seconds if isinstance(seconds, str) else f"{seconds:.0f}"
    return f"{s} s" + (f", {gb} GB" if gb else "")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    parser.add_argument("--cases", nargs="*", default=["ico2:5", "ico2:6", "ico3:6", "ico2:7"],
                        help="CAGE:LEVEL cases, CAGE ico2, ico3 or char "
                        "(default: ico2:5 ico2:6 ico3:6 ico2:7)")
    parser.add_argument("--baseline-levels", nargs="*", type=int, default=[5],
                        help="levels at which the 162-vertex Blender-like baseline runs (default 5)")
    parser.add_argument("--tree", default=None,
                        help="also run the cases with the hcvis of this checkout (today's code)")
    parser.add_argument("--precision", default="", choices=("", "float32", "float64"))
    parser.add_argument("--memory", type=float, default=0.0, metavar="GB",
                        help="memory_limit for harmonic_field (0: what is available)")
    parser.add_argument("--save", default="", choices=("", ".vtkhdf", ".vti"),
                        help="also save the field in this format and load it back")
    parser.add_argument("--workdir", default=None, help="where saved fields go (default: temp)")
    parser.add_argument("--repeat", type=int, default=1, help="runs per case (median)")
    parser.add_argument("--timeout", type=float, default=1800.0)
    parser.add_argument("--convergence", nargs="*", type=int, default=None, metavar="LEVEL",
                        help="the error table of docs/3d.md: reference level, then the "
                        "levels compared (default 7 3 4 5 6)")
    parser.add_argument("--against-float64", action="store_true",
                        help="also solve each case with precision='float64' (not timed) and "
                        "report the largest difference of the weights at the sampled points")
    parser.add_argument("--float64-columns", type=int, default=0, metavar="K",
                        help="instead of the cases' fields: solve their first K columns in "
                        "float32 and in float64 with one hierarchy (multigrid levels; no store, "
                        "so it fits where a float64 field does not) and compare at every unknown")
    parser.add_argument("--dask", nargs="*", type=int, default=None, metavar="N",
                        help="run the cases on local Dask clusters of N workers each")
    parser.add_argument("--dask-threads", nargs="*", type=int, default=[0], metavar="T",
                        help="with --dask: threads per worker (0: hcvis._engine.dask.local_client's "
                        "default, the cores shared out among the workers)")
    args = parser.parse_args(argv)

    if args.child:
        kind, *rest = args.child
        if kind == "hcvis":
            result = _child_hcvis(rest[0], int(rest[1]), rest[2].lstrip("@"), float(rest[3]),
                                  rest[4].lstrip("@"), rest[5])
        elif kind == "load":
            result = _child_load(rest[0])
        elif kind == "dask":
            result = _child_dask(rest[0], int(rest[1]), int(rest[2]), int(rest[3]))
        elif kind == "columns":
            result = _child_columns(rest[0], int(rest[1]), int(rest[2]))
        elif kind == "baseline":
            result = _child_baseline(rest[0], int(rest[1]))
        else:
            result = _child_convergence([int(x) for x in rest[1:]], int(rest[0]))
        print(json.dumps(result))
        return 0

    if args.convergence is not None:
        levels = args.convergence or [7, 3, 4, 5, 6]
        res = _run_child("convergence", *levels, timeout=args.timeout)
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
    import tempfile

    if args.float64_columns:
        print(f"float32 against float64 solves, {time.strftime('%Y-%m-%d %H:%M')} (uptime: "
              f"{_uptime()})")
        print("| cage | level | unknowns | columns | max difference | rms difference | largest "
              "value | float32 s | float64 s |")
        print("|---|---|---|---|---|---|---|---|---|")
        for case in args.cases:
            name, level = case.split(":")
            r = _run_child("columns", name, level, args.float64_columns, timeout=args.timeout)
            if "error" in r:
                print(f"| {name} | {level} | {r['error']} | | | | | | |", flush=True)
                continue
            print(f"| {name} | {level} | {r['unknowns']:,} | {r['columns']} | "
                  f"{r['max_difference']:.1e} | {r['rms_difference']:.1e} | "
                  f"{r['largest_value']:.2f} | {r['seconds32']:.0f} | {r['seconds64']:.0f} |",
                  flush=True)
        return 0

    if args.dask:
        print(f"Dask, {time.strftime('%Y-%m-%d %H:%M')}, load average "
              f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; medians of {args.repeat}")
        print("| cage | level | workers x threads | time (runs) | in-process, same child | "
              "ratio | blocks | first block done | bytes per block | worker peak | "
              "client peak (its estimate) | max difference to in-process |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for case in args.cases:
            name, level = case.split(":")
            for workers in args.dask:
                for threads in args.dask_threads:
                    runs = [_run_child("dask", name, level, workers, threads, timeout=args.timeout)
                            for _ in range(args.repeat)]
                    good = [r for r in runs if "error" not in r]
                    if not good:
                        print(f"| {name} | {level} | {workers} | {runs[0]['error']} | | | | | | | |",
                              flush=True)
                        continue
                    med = lambda key: statistics.median(r[key] for r in good)  # noqa: E731
                    times = ", ".join(f"{r['seconds']:.1f}" for r in good)
                    print(f"| {name} | {level} | {workers} x {good[0]['threads']} | "
                          f"{med('seconds'):.1f} s ({times}) | {med('in_process_seconds'):.1f} s | "
                          f"{med('seconds') / med('in_process_seconds'):.2f} | {good[0]['blocks']} | "
                          f"{med('first_block'):.1f} s | {good[0]['bytes_per_block'] / 1e6:.0f} MB | "
                          f"{max(r['worker_peak_gb'] for r in good):.2f} GB | "
                          f"{max(r['client_peak_gb'] for r in good):.2f} GB "
                          f"({good[0]['client_estimate_gb']:.2f} GB) | "
                          f"{max(r['max_difference'] for r in good):.0e} |", flush=True)
        print(f"(load average {os.getloadavg()[0]:.1f} at the end)")
        return 0

    workdir = args.workdir or tempfile.gettempdir()
    print(f"3D binding, {time.strftime('%Y-%m-%d %H:%M')}, load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (uptime: {_uptime()})")
    print("| cage | level | grid | nodes stored | code | store | time (median) | peak memory | "
          "PoU error | file | target | today | Blender (issue 6) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for level in args.baseline_levels:
        rows.append(("baseline", "ico2", level, None))
    for case in args.cases:
        name, level = case.split(":")
        if args.tree:
            rows.append(("hcvis", name, int(level), args.tree))
        rows.append(("hcvis", name, int(level), None))
    for kind, name, level, tree in rows:
        child_args = (name, level) if kind == "baseline" else (
            name, level, f"@{args.precision}", args.memory, f"@{args.save}", workdir)
        weights = os.path.join(workdir, f"bench_3d_{os.getpid()}_weights.npy")
        compare = args.against_float64 and kind == "hcvis" and tree is None
        results = [_run_child(kind, *child_args, timeout=args.timeout, tree=tree,
                              env={"BENCH_3D_WEIGHTS": weights} if compare else None)
                   for _ in range(args.repeat)]
        good = [r for r in results if "error" not in r]
        code = "baseline" if kind == "baseline" else ("today" if tree else "this")
        if not good:
            print(f"| {name} | {level} | | | {code} | | {results[0]['error']} | | | | | | |",
                  flush=True)
            continue
        r = good[0]
        seconds = statistics.median(x["seconds"] for x in good)
        peak = max(x["peak_gb"] for x in good)
        method = r["method"] if kind == "baseline" else f"hcvis {code} ({r['solver']})"
        grid = "x".join(str(g) for g in r.get("grid", [])) or ""
        extra = f", cpu {r['cpu_seconds']:.0f} s" if "cpu_seconds" in r else ""
        file = ""
        if r.get("file"):
            loaded = _run_child("load", r["file"], timeout=args.timeout, tree=tree)
            file = (f"{r['file_gb']:.2f} GB, save {r['save_seconds']:.0f} s "
                    f"(peak {r['save_peak_gb']:.1f} GB)")
            if "error" in loaded:
                file += f", load failed: {loaded['error']}"
            else:
                file += (f", load {loaded['load_seconds']:.1f} s (peak "
                         f"{loaded['load_peak_gb']:.1f} GB, weights equal to "
                         f"{loaded['max_difference']:.0e})")
            for suffix in ("", ".points.npy", ".weights.npy"):
                if os.path.exists(r["file"] + suffix):
                    os.remove(r["file"] + suffix)
        print(f"| {r.get('n_vertices', '')} {name} | {level} | {grid} | {r['unknowns']:,} | "
              f"{method} | {r.get('store', '')} | {seconds:.1f} s{extra} | {peak:.2f} GB | "
              f"{r['pou']:.1e} | {file} | "
              f"{_fmt_target(name, level) if kind == 'hcvis' else ''} | "
              f"{TODAY.get((name, level), '') if kind == 'hcvis' else ''} | "
              f"{_fmt_blender(name, level)} |", flush=True)
        if kind == "hcvis" and r.get("stages"):
            print(f"<!-- stages: {r['stages']} -->", flush=True)
        if compare and os.path.exists(weights):
            f64 = _run_child("hcvis", name, level, "@float64", 0.0, "@", workdir,
                             timeout=args.timeout, env={"BENCH_3D_WEIGHTS": weights + ".64.npy"})
            if "error" in f64:
                print(f"<!-- float64 solve: {f64['error']} -->", flush=True)
            else:
                import numpy as np

                diff = np.abs(np.load(weights) - np.load(weights + ".64.npy"))
                print(f"<!-- against a float64 solve of the same level ({f64['seconds']:.0f} s, "
                      f"{f64['peak_gb']:.1f} GB, PoU {f64['pou']:.1e}): weights at the "
                      f"{len(diff)} sampled points differ by at most {diff.max():.1e} "
                      f"(rms {np.sqrt(np.mean(diff ** 2)):.1e}) -->", flush=True)
                os.remove(weights + ".64.npy")
            os.remove(weights)
    print(f"(load average {os.getloadavg()[0]:.1f} at the end; uptime: {_uptime()})")
    return 0


def _uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "unknown"


if __name__ == "__main__":
    sys.exit(main())
