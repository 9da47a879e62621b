#!/usr/bin/env python
"""Field files at size (issue 14): ``python benchmarks/bench_files.py [CAGE LEVEL]``.

CAGE is ``ico2`` (162-vertex icosphere), ``ico3`` or ``char`` (benchmarks/bench_3d.py's
character-like cage); default ``ico2 6``. Saves the field as .vti (VTK XML, zlib) and as
.vtkhdf without a filter, with shuffle + lzf and with shuffle + gzip level 1, and prints
each file's size, the save time, the load time (``CoordinateField.load`` in a fresh
process, with its peak memory) and ``pyvista.read``'s time.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def _load(path: str) -> None:
    import hcvis

    start = time.perf_counter()
    hcvis.CoordinateField.load(path)
    print(f"load {time.perf_counter() - start:.2f} s, peak "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6:.2f} GB")


def main(argv: list[str]) -> int:
    if argv and argv[0] == "--load":
        _load(argv[1])
        return 0
    sys.path.insert(0, HERE)
    import pyvista as pv

    import bench_3d
    import hcvis
    from hcvis._files import field_file as _fieldfile

    name, level = (argv[0], int(argv[1])) if argv else ("ico2", 6)
    field = hcvis.harmonic_field(bench_3d.make_cage(name), level=level)
    print(f"{time.strftime('%Y-%m-%d %H:%M')}, load average {os.getloadavg()[0]:.1f}; {name} "
          f"level {level}: {field.store.n_stored} of {field.store.n_points} nodes stored, "
          f"store {field.store.values.nbytes / 1e9:.3f} GB")
    cases = [(".vti", {}), (".vtkhdf", {}),
             (".vtkhdf", dict(compression="lzf", shuffle=True)),
             (".vtkhdf", dict(compression="gzip", compression_opts=1, shuffle=True))]
    folder = tempfile.mkdtemp()
    for ext, filters in cases:
        _fieldfile.COMPRESSION = filters
        path = os.path.join(folder, f"field{ext}")
        start = time.perf_counter()
        field.save(path)
        saved = time.perf_counter() - start
        size = os.path.getsize(path) / 1e9
        loaded = subprocess.run([sys.executable, __file__, "--load", path], capture_output=True,
                                text=True).stdout.strip()
        start = time.perf_counter()
        try:
            pv.read(path)
            read = f"pyvista.read {time.perf_counter() - start:.2f} s"
        except Exception as exc:  # VTK cannot read h5py's lzf filter
            read = f"pyvista.read fails ({type(exc).__name__})"
        print(f"{ext} {filters or 'no filter'}: {size:.3f} GB, save {saved:.2f} s, {loaded}, {read}",
              flush=True)
        os.remove(path)
    _fieldfile.COMPRESSION = {}
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
