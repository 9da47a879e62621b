"""Peak of the first Lattice.cell_kinds() (cut cells and cell kinds) at a level, without a solve.

Usage: PYTHONPATH=<checkout> python benchmarks/bench_cell_kinds.py LEVEL (162-vertex icosphere).
"""
import sys, time, tracemalloc, resource
import numpy as np, pyvista as pv
import hcvis
from hcvis._engine import lattice as _lattice
from hcvis._engine.lattice import Lattice

# rasterize_cage was _rasterize before 2026-12-15 (a --tree baseline may be older)
rasterize_cage = getattr(_lattice, "rasterize_cage", None) or _lattice._rasterize
from hcvis._engine.store import NodeStore
from hcvis.grid import make_grid
level = int(sys.argv[1])
s = pv.Icosphere(nsub=2); cage = hcvis.Cage(s.points, s.regular_faces)
grid = make_grid(cage, level)
ras, origin, spacing, dims = rasterize_cage(cage, grid)
ids = np.union1d(np.flatnonzero(ras.inside), np.flatnonzero(ras.on_cage))
store = NodeStore(dims, origin, spacing, cage.vertices, ids, np.empty((ids.size, cage.n_vertices), np.float32))
lat = Lattice(cage, store, origin, spacing, dims, ras)
store.known  # made before the measurement (the store's own, not the binding's)
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
t = time.perf_counter()
kinds = lat.cell_kinds()
sec = time.perf_counter() - t
cur, peak = tracemalloc.get_traced_memory()
print(f"{hcvis.__file__}: level {level}, {kinds.size:,} cells: cell_kinds {sec:.2f} s, "
      f"temporary peak {peak/1e9:.3f} GB (traced), kept {cur/1e9:.3f} GB; "
      f"maxrss growth {(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0)/1e6:.2f} GB; "
      f"kinds checksum {np.bincount(kinds + 1).tolist()} cut {int(lat.cut.sum())}")
