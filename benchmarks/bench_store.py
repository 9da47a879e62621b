#!/usr/bin/env python
"""What the sparsified store saves (issue 14): ``python benchmarks/bench_store.py CAGE LEVEL``.

Computes the field of CAGE (any cage file) at LEVEL, then for thresholds 1e-2 .. 1e-5
builds ``field.store.sparsified(threshold)`` and prints the weights kept, the CSR bytes
against the dense float32 store, the largest change of a weight (20,000 random stored
nodes) and the partition-of-unity / linear-reproduction errors after the correction.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

import hcvis
from hcvis.io import read_cage


def main(argv: list[str]) -> int:
    cage = read_cage(argv[0])
    level = int(argv[1])
    print(f"load average {os.getloadavg()[0]:.1f}")
    field = hcvis.harmonic_field(cage, level=level)
    store = field.store
    print(f"{argv[0]}: {cage.n_vertices} vertices, level {level}, {store.n_stored} stored "
          f"nodes, dense float32 store {store.values.nbytes / 1e6:.1f} MB")
    rng = np.random.default_rng(0)
    ids = store.node_ids[rng.choice(store.n_stored, min(20000, store.n_stored), replace=False)]
    exact = store.rows(ids)
    for threshold in (1e-2, 1e-3, 1e-4, 1e-5):
        start = time.perf_counter()
        sparse = store.sparsified(threshold)
        v = sparse.values
        nbytes = v.data.nbytes + v.indices.nbytes + v.indptr.nbytes
        rows = sparse.rows(ids)
        pou = np.abs(rows.sum(1) - 1).max()
        lin = np.abs(rows @ cage.vertices - store.positions(ids)).max()
        print(f"threshold {threshold:g}: kept {v.nnz / (store.n_stored * store.n_vertices):.1%} "
              f"of the weights, {nbytes / 1e6:.1f} MB ({nbytes / store.values.nbytes:.0%} of "
              f"float32 dense); max change {np.abs(rows - exact).max():.1e}; PoU {pou:.1e}, "
              f"lin {lin:.1e}, min {rows.min():.1e}; {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
