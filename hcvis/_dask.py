"""Column blocks on a Dask cluster (optional: ``pip install 'hcvis[dask]'``).

Given the matrix, the N right-hand sides are independent. :func:`dask_column_solver`
gives :func:`hcvis._lattice.solve_harmonic` a solve that sends column blocks to the
workers of a ``dask.distributed.Client``:

* only the cage (N x 3 vertices, F x 3 faces) and the level travel to a worker; each
  worker labels the grid, assembles the matrix and sets up its factor or multigrid
  hierarchy itself, once (kept per worker process, keyed by cage, level and method),
  so no large array is shipped to it;
* a task solves one block of columns (the same blocks, with the same arithmetic, as
  the in-process solve: :class:`hcvis._solvers3d.BlockSolver`), and returns it, (n, k)
  in the store's precision; the client writes each block into the store as it arrives;
* progress is reported per finished block; a progress callback that raises
  (:class:`hcvis.Cancelled`) cancels every block: queued ones are dropped, one already
  running finishes on its worker and its result is discarded;
* a worker that dies mid-run loses its running block, which the scheduler gives to
  another worker (Dask reruns the tasks of a lost worker; ``allowed-failures``).

The result equals the in-process solve with the same blocks (tests/test_dask.py).
"""

from __future__ import annotations

import hashlib
import threading
import uuid
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["dask_column_solver", "local_client", "solve_block_task"]

# one entry per worker process: (key, unknowns, B, BlockSolver)
_CACHE: dict[str, Any] = {}
_CACHE_LOCK = threading.Lock()


def _require_distributed():
    try:
        import distributed
    except ImportError:
        from .errors import HcvisInputError

        raise HcvisInputError(
            "computing on a Dask cluster needs dask.distributed: pip install 'hcvis[dask]'"
        ) from None
    return distributed


def _key(vertices: NDArray, faces: NDArray | None, level: int, method: str) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(vertices, dtype=np.float64).tobytes())
    if faces is not None:
        h.update(np.ascontiguousarray(faces, dtype=np.int64).tobytes())
    h.update(f"{level}:{method}".encode())
    return h.hexdigest()


def _worker_system(vertices, faces, level: int, method: str):
    """(B, BlockSolver) for this cage and level, built once per worker process."""
    key = _key(vertices, faces, level, method)
    with _CACHE_LOCK:
        if _CACHE.get("key") == key:
            return _CACHE["B"], _CACHE["solver"]
        from ._lattice import _rasterize, assemble
        from ._solvers3d import BlockSolver
        from .cage import Cage
        from .grid import make_grid

        cage = Cage(vertices, faces)
        grid = make_grid(cage, level)
        ras, _, _, dims = _rasterize(cage, grid)
        _, A, B, _ = assemble(cage, ras, dims)
        del ras
        solver = BlockSolver(A, method=method)
        _CACHE.clear()
        _CACHE.update(key=key, B=B, solver=solver)
        return B, solver


def solve_block_task(vertices, faces, level: int, method: str, start: int, stop: int,
                     dtype: str) -> tuple[int, int, NDArray]:
    """A worker's task: columns ``start:stop`` of the field's solve, (n_unknowns, k)."""
    B, solver = _worker_system(vertices, faces, level, method)
    return start, stop, solver.solve(B, start, stop, dtype=np.dtype(dtype))


def dask_column_solver(client, cage, level: int) -> Callable:
    """A ``solve(A, B, out, out_rows, block, progress)`` that solves on ``client``'s workers.

    ``A`` and ``B`` (the client's own assembly) only give the sizes and the method; the
    workers assemble their own (the same, by the same code).
    """
    _require_distributed()
    from ._solvers3d import choose_method

    vertices = np.asarray(cage.vertices, dtype=np.float64)
    faces = None if cage.faces is None else np.asarray(cage.faces, dtype=np.int64)

    def solve(A, B, *, out, out_rows, block, progress=None) -> None:
        from distributed import as_completed

        n_columns = B.shape[1]
        method = choose_method(A.shape[0])
        block = int(block or 16)
        # cage and level go to the cluster once (scattered), not once per task
        v_future, f_future = client.scatter([vertices, faces], broadcast=True)
        # keys unique to this solve: id(out) is reused once an array is freed, while the
        # scheduler may still know a finished solve's keys
        run = uuid.uuid4().hex
        futures = [
            client.submit(solve_block_task, v_future, f_future, level, method, start,
                          min(n_columns, start + block), np.dtype(out.dtype).name,
                          pure=False, key=f"hcvis-columns-{start}-{run}")
            for start in range(0, n_columns, block)
        ]
        done = 0
        try:
            if progress is not None:
                progress(0.15, f"solving {n_columns} coordinates in {len(futures)} blocks "
                         f"on {len(client.scheduler_info()['workers'])} workers")
            for future in as_completed(futures):
                start, stop, X = future.result()
                out[out_rows, start:stop] = X
                done += stop - start
                future.release()
                if progress is not None:
                    progress(0.15 + 0.85 * done / n_columns,
                             f"solved {done} of {n_columns} (Dask)")
        except BaseException:
            client.cancel(futures)
            raise

    return solve


def local_client(n_workers: int):
    """A ``Client`` of a new local cluster of ``n_workers`` processes, one thread each."""
    distributed = _require_distributed()
    cluster = distributed.LocalCluster(
        n_workers=int(n_workers), threads_per_worker=1, processes=True,
        dashboard_address=":0", memory_limit=0,  # any free port: never a clash
    )
    return distributed.Client(cluster)
