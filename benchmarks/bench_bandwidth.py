"""The machine's limit for the 3D solve (issue 25, item 1): memory bandwidth and bytes moved.

    python benchmarks/bench_bandwidth.py [--level 6] [--columns 16] [--cage ico2]

1. **Bandwidth.** STREAM's copy (``a = b``, 16 B an element) and add (``a = b + c``,
   24 B an element; STREAM's own counting, no write-allocate) in numpy on arrays of
   2^25 float64 (256 MiB each, far past every cache), on one thread and on two (each thread
   a half of the arrays: numpy releases the GIL in its loops). Median of 5.
2. **What one column of today's 3D solve moves.** The level's lattice matrix and multigrid
   hierarchy (hcvis's own: ``BlockVCycle`` with the float32 store's settings), then one
   block of ``--columns`` right-hand sides solved as the store solves them (float32 CG to
   ``RTOL32``), with every sparse product counted: the matrix's arrays (values, column
   indices, row pointers: shared by the block's columns) plus the dense block it reads and
   the one it writes. Elementwise passes (axpys, dot products, the smoother's scalings)
   are counted from the code: an (n, k) array read or written once is ``4 n k`` bytes.
3. **The limit.** Bytes a column moves / bandwidth = the least time that column can take on
   this machine with today's algorithm; beside it the time the block really took, so the
   fraction of the limit reached. And a textbook-efficiency bound: full multigrid to the
   discretisation error in about 10 work units of the fine level (a work unit reads the
   solution and right-hand side and writes the solution, 12 B an unknown in float32; the
   7-point stencil computed on the fly away from the cage, so no matrix traffic), plus
   writing the column into the store once.

Prints one table; nothing is written. The figures depend on the load: run it under
``/work/notes/bin/quiet run`` (or on an idle machine) and quote the uptime line.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _stream(threads: int, n: int = 1 << 25, repeats: int = 5) -> dict[str, float]:
    """STREAM copy and add bandwidth in GB/s (1e9 B/s), median of ``repeats``."""
    a = np.ones(n)
    b = np.full(n, 2.0)
    c = np.full(n, 3.0)
    bounds = np.linspace(0, n, threads + 1).astype(int)
    parts = list(zip(bounds[:-1], bounds[1:]))

    def copy(part):
        lo, hi = part
        np.copyto(a[lo:hi], b[lo:hi])

    def add(part):
        lo, hi = part
        np.add(b[lo:hi], c[lo:hi], out=a[lo:hi])

    result = {}
    with ThreadPoolExecutor(threads) as pool:
        for name, kernel, bytes_per in (("copy", copy, 16), ("add", add, 24)):
            times = []
            list(pool.map(kernel, parts))  # warm: pages touched, threads started
            for _ in range(repeats):
                t = time.perf_counter()
                list(pool.map(kernel, parts))
                times.append(time.perf_counter() - t)
            result[name] = bytes_per * n / statistics.median(times) / 1e9
    assert np.all(a == 5.0)
    return result


class _Counted:
    """A sparse matrix (or hcvis's red-black matrix) whose ``@`` counts the bytes it moves."""

    total = 0

    def __init__(self, matrix):
        self._m = matrix

    def __getattr__(self, name):
        return getattr(self._m, name)

    def __matmul__(self, x):
        out = self._m @ x
        m = self._m
        if hasattr(m, "data"):
            matrix = m.data.nbytes + m.indices.nbytes + m.indptr.nbytes
        else:  # _RedBlackMatrix: its two off-diagonal parts are counted where they are used
            matrix = 0
        _Counted.total += matrix + np.asarray(x).nbytes + out.nbytes
        return out


def _count_solve(level: int, columns: int, cage_name: str) -> dict:
    import scipy.sparse as sp

    from bench_3d import make_cage
    from hcvis._engine import amg, solvers3d
    from hcvis._engine.lattice import assemble, rasterize_cage
    from hcvis.grid import make_grid

    cage = make_cage(cage_name)
    grid = make_grid(cage, level)
    ras, _, _, dims = rasterize_cage(cage, grid)
    _, A, B, _ = assemble(cage, ras, dims)
    del ras
    t = time.perf_counter()
    vcycle = amg.BlockVCycle(A, keep_float64=False)
    setup = time.perf_counter() - t
    n = A.shape[0]
    k = min(columns, B.shape[1])
    b = np.asarray(B[:, :k].toarray()[vcycle.perm], dtype=np.float32)

    # the same block solved twice: once timed as it is, once with every product counted
    t = time.perf_counter()
    x_timed = solvers3d._float32_block(vcycle, b, solvers3d.RTOL32)
    seconds = time.perf_counter() - t

    sparse_products = {"n": 0}
    for lv in vcycle.levels:
        for name in ("A", "P", "R"):
            if getattr(lv, name) is not None:
                setattr(lv, name, _Counted(getattr(lv, name)))
    for name in ("_a_rb", "_a_br", "_r_red"):
        if hasattr(vcycle, name):
            setattr(vcycle, name, _Counted(getattr(vcycle, name)))
    if hasattr(vcycle, "_fine32"):
        f = vcycle._fine32
        f.a_rb, f.a_br = _Counted(f.a_rb), _Counted(f.a_br)
    iterations = []
    original_pcg = solvers3d.block_pcg

    def counting_pcg(*args, **kwargs):
        x, it = original_pcg(*args, **kwargs)
        iterations.append(it)
        return x, it

    solvers3d.block_pcg = counting_pcg
    calls = {"n": 0}
    original_call = amg.BlockVCycle.__call__

    def counting_call(self, r):
        calls["n"] += 1
        return original_call(self, r)

    amg.BlockVCycle.__call__ = counting_call
    _Counted.total = 0
    try:
        x_counted = solvers3d._float32_block(vcycle, b, solvers3d.RTOL32)
    finally:
        solvers3d.block_pcg = original_pcg
        amg.BlockVCycle.__call__ = original_call
    assert np.array_equal(x_counted, x_timed)
    sparse_bytes = _Counted.total
    del sparse_products

    # elementwise passes over (n_i, k) float32 arrays, read from the code
    # block_pcg, per iteration: A@P (counted), einsum P.AP (2), alpha*AP (2), R -= AP (3),
    # alpha*P (2), X += (3), norm R (1), einsum R.Z (2), einsum R.Z new (2), P *= beta (2),
    # P += Z (3): 22 passes of the fine block
    # _fine_red_black: 2 + 2 + 1 + (x -= P@...: 2) + 2 + 1 + 2 + 1 = 13 passes of the fine block
    # _cycle on level i >= 1 with 2 sweeps: x = w*b (2); 1 extra pre-sweep: b - Ax (3), w*() (2),
    # x += (3); r = b - Ax (3); x += P@ (3); 2 post-sweeps of 8: 16 -> 32 passes of level i
    sizes = [lv.omega_dinv.shape[0] for lv in vcycle.levels]
    per_cycle = 13 * n + sum(32 * m for m in sizes[1:])
    n_cycles = calls["n"]
    n_iter = sum(iterations)
    elementwise = 4 * k * (22 * n * n_iter + per_cycle * n_cycles)
    # the true-residual checks of _float32_block: A@x counted; subtract (3), norms (1) each
    elementwise += 4 * k * 4 * n * max(len(iterations), 1)
    return {
        "level": level, "unknowns": n, "columns": k, "setup_s": setup, "seconds": seconds,
        "iterations": n_iter, "cycles": n_cycles, "sparse_bytes": sparse_bytes,
        "elementwise_bytes": elementwise, "levels": len(vcycle.levels) + 1,
        "operator_complexity": vcycle.operator_complexity,
        "n_vertices": cage.n_vertices,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--level", type=int, default=6)
    parser.add_argument("--columns", type=int, default=16)
    parser.add_argument("--cage", default="ico2", help="a cage of bench_3d.py (ico2, ico3, char)")
    args = parser.parse_args(argv)

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    print(f"# {' '.join(['bench_bandwidth.py', *(argv if argv is not None else sys.argv[1:])])}")
    print(f"# {os.popen('uptime').read().strip()}")
    one, two = _stream(1), _stream(2)
    print(f"STREAM copy: {one['copy']:.1f} GB/s on 1 thread, {two['copy']:.1f} GB/s on 2")
    print(f"STREAM add:  {one['add']:.1f} GB/s on 1 thread, {two['add']:.1f} GB/s on 2")
    bw = max(*one.values(), *two.values())  # the best this machine gave (STREAM reports the best)

    r = _count_solve(args.level, args.columns, args.cage)
    n, k = r["unknowns"], r["columns"]
    moved = r["sparse_bytes"] + r["elementwise_bytes"]
    per_column = moved / k
    limit_today = per_column / (bw * 1e9)
    spent = r["seconds"] / k
    textbook = (10 * 12 * n + 4 * n) / (bw * 1e9)
    print(f"{r['n_vertices']}-vertex cage '{args.cage}', level {r['level']}: {n:,} unknowns, "
          f"{r['levels']} multigrid levels (operator complexity {r['operator_complexity']:.2f}), "
          f"set-up {r['setup_s']:.2f} s")
    print(f"one block of {k} columns, float32 CG to RTOL32: {r['iterations']} iterations, "
          f"{r['cycles']} V-cycles, {r['seconds']:.2f} s on one thread")
    print(f"bytes a column moves: sparse products {r['sparse_bytes'] / k / 1e9:.3f} GB, "
          f"elementwise {r['elementwise_bytes'] / k / 1e9:.3f} GB, "
          f"total {per_column / 1e9:.3f} GB = {per_column / (4 * n):.0f} reads of the column")
    print(f"limit at {bw:.1f} GB/s (the best STREAM figure): today's algorithm "
          f"{limit_today * 1e3:.1f} ms a column; measured {spent * 1e3:.1f} ms a column on one "
          f"thread, so {limit_today / spent:.0%} of the limit (both threads share the bandwidth)")
    print(f"textbook full multigrid (10 work units, 12 B an unknown, no matrix reads): "
          f"{textbook * 1e3:.2f} ms a column, {textbook / limit_today:.1%} of today's algorithm's bytes")
    for level, scale in ((7, 8 ** (7 - args.level)), (8, 8 ** (8 - args.level))):
        if level <= args.level:
            continue
        cols = 162
        today = limit_today * scale * cols
        tb = textbook * scale * cols
        print(f"level {level}, 162 columns, scaled by 8^{level - args.level} unknowns (same "
              f"iterations assumed): today's algorithm at the limit {today:.0f} s; textbook {tb:.1f} s")
    print(f"# {os.popen('uptime').read().strip()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
