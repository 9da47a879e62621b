#!/usr/bin/env python
"""What one Dask worker does, level by level: its set-up, a block's time, its memory.

    python benchmarks/bench_dask_worker.py [--levels 6 7 8] [--block 4] [--blocks 2]

Each level runs in a fresh process with one BLAS thread (``OPENBLAS_NUM_THREADS=1``, as
Dask's nanny starts a one-thread worker) doing what ``hcvis._engine.dask.solve_block_task``
does on a worker: label the grid and assemble (``rasterize_cage``, ``assemble``), set up the
multigrid hierarchy (``BlockSolver``, method forced to ``amg`` so that every level uses
the solver level 9 would; float32 store, no float64 matrix kept), then solve ``--blocks``
blocks of ``--block`` columns of the 162-vertex icosphere cage. Printed: the unknowns,
the wall and CPU seconds of each stage, a block's seconds and CPU-seconds per column,
the bytes a block returns (n x k x 4), the process's peak resident memory after the
set-up and after the blocks, and ``hcvis._engine.dask.worker_bytes``' estimate beside it. The
figures the level-9 estimate of docs/3d.md is scaled from.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _peak() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9


def child(level: int, block: int, blocks: int) -> dict:
    import numpy as np
    import pyvista as pv

    import hcvis
    from hcvis._engine.dask import worker_bytes
    from hcvis._engine import lattice as _lattice
    from hcvis._engine.lattice import assemble

    # rasterize_cage was _rasterize before 2026-12-15 (a --tree baseline may be older)
    rasterize_cage = getattr(_lattice, "rasterize_cage", None) or _lattice._rasterize
    from hcvis._engine.solvers3d import BlockSolver
    from hcvis.grid import make_grid

    sphere = pv.Icosphere(nsub=2)
    cage = hcvis.Cage(sphere.points, sphere.regular_faces)
    before = _peak()
    t0, c0 = time.perf_counter(), _cpu()
    grid = make_grid(cage, level)
    ras, _, _, dims = rasterize_cage(cage, grid)
    _, A, B, _ = assemble(cage, ras, dims)
    del ras
    t1, c1 = time.perf_counter(), _cpu()
    solver = BlockSolver(A, method="amg", keep_float64=False)
    del A
    t2, c2 = time.perf_counter(), _cpu()
    peak_setup = _peak()
    times, cpus = [], []
    for start in range(0, block * blocks, block):
        t, c = time.perf_counter(), _cpu()
        X = solver.solve(B, start, start + block, dtype=np.float32)
        times.append(time.perf_counter() - t)
        cpus.append(_cpu() - c)
        nbytes = X.nbytes
        del X
    estimate = worker_bytes(cage, level, itemsize=4, block=block, threads=1, returned=True)
    return {"level": level, "n_unknowns": int(B.shape[0]), "n_points": int(np.prod(dims)),
            "assembly_s": t1 - t0, "assembly_cpu": c1 - c0, "setup_s": t2 - t1,
            "setup_cpu": c2 - c1, "block_s": times, "block_cpu": cpus, "block": block,
            "block_bytes": nbytes, "peak_setup_gb": peak_setup, "peak_gb": _peak(),
            "start_gb": before, "estimate_gb": estimate["peak"] / 1e9}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--levels", nargs="*", type=int, default=[6, 7, 8])
    parser.add_argument("--block", type=int, default=4)
    parser.add_argument("--blocks", type=int, default=2)
    parser.add_argument("--child", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child is not None:
        print(json.dumps(child(args.child, args.block, args.blocks)))
        return 0
    env = dict(os.environ, PYTHONPATH=os.path.join(HERE, ".."), OPENBLAS_NUM_THREADS="1",
               OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    print(f"one Dask worker's work, 162-vertex icosphere, multigrid, float32, blocks of "
          f"{args.block}; {time.strftime('%Y-%m-%d %H:%M')}, load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print("| level | unknowns | labelling + assembly | multigrid set-up | a block (each) | "
          "CPU-s a column | bytes a block returns | peak after set-up | peak | estimate |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for level in args.levels:
        res = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", str(level),
                              "--block", str(args.block), "--blocks", str(args.blocks)],
                             capture_output=True, text=True, env=env, check=False)
        if res.returncode:
            print(f"| {level} | {res.stderr.strip().splitlines()[-1]} |", flush=True)
            continue
        r = json.loads(res.stdout.strip().splitlines()[-1])
        each = ", ".join(f"{t:.1f}" for t in r["block_s"])
        per_column = min(r["block_cpu"]) / r["block"]
        print(f"| {level} | {r['n_unknowns']:,} | {r['assembly_s']:.1f} s (cpu {r['assembly_cpu']:.1f}) | "
              f"{r['setup_s']:.1f} s (cpu {r['setup_cpu']:.1f}) | {each} s | {per_column:.2f} | "
              f"{r['block_bytes'] / 1e6:.0f} MB | {r['peak_setup_gb']:.2f} GB | {r['peak_gb']:.2f} GB | "
              f"{r['estimate_gb']:.2f} GB |", flush=True)
    print(f"(load average {os.getloadavg()[0]:.1f} at the end)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
