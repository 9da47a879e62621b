"""Column blocks on a Dask cluster (optional: ``pip install 'hcvis[dask]'``).

Given the matrix, the N right-hand sides are independent. :func:`dask_column_solver`
gives :func:`hcvis._engine.lattice.solve_harmonic` a solve that sends column blocks to the
workers of a ``dask.distributed.Client``:

* only the cage (N x 3 vertices, F x 3 faces) and the level travel to a worker, with
  every task (not scattered once: scattered data dies with its worker); each
  worker labels the grid, assembles the matrix and sets up its factor or multigrid
  hierarchy itself, once (kept per worker process, keyed by cage, level and method),
  so no large array is shipped to it;
* a task solves one block of columns (the same blocks, with the same arithmetic, as
  the in-process solve: :class:`hcvis._engine.solvers3d.BlockSolver`). A block of at most
  :data:`ZARR_THRESHOLD` bytes is returned, (n, k) in the store's precision; a larger
  one is written by the worker into a zarr array on a directory every worker and the
  client see (:class:`BlockStore`: uncompressed, one chunk column per block, so no two
  blocks share a chunk), and the client reads it from there a chunk of rows at a time.
  Either way the client writes each block into the store as it arrives, and the field
  is bit for bit the in-process one;
* progress is reported per finished block; a progress callback that raises
  (:class:`hcvis.Cancelled`) or any error cancels every block and waits until the
  scheduler has dropped them (Dask's cancel is a message it sends without waiting):
  queued ones never run, one already running finishes on its worker and its result is
  discarded (a zarr block's worker sees the store is gone and deletes what it wrote);
* a worker that dies mid-run loses its running block, which the scheduler gives to
  another worker (Dask reruns the tasks of a lost worker; ``allowed-failures``); a zarr
  block rewritten by the rerun replaces its chunks whole (zarr writes a chunk to a
  temporary file and renames it);
* the zarr store is removed when the solve ends: done, cancelled or failed;
* a worker with several threads sets up once and solves multigrid blocks side by side
  (direct solves one at a time, with that many BLAS threads); :func:`local_client` shares
  the cores out among its workers;
* before any block is sent, every machine's workers are checked to fit in its memory
  together (:func:`worker_bytes`, the in-process estimate's constants without the store):
  :class:`hcvis.ResourceError` otherwise.

Settings (Dask's configuration, so also ``DASK_HCVIS__ZARR_THRESHOLD=64MB`` in the
environment, or keywords of :func:`dask_column_solver`): ``hcvis.zarr-threshold``
(bytes, or a string such as ``"256 MB"``), ``hcvis.zarr-directory`` (where the store's
directory is made: by default beside the output file, else the temporary directory).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import threading
import time
import uuid
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["dask_column_solver", "local_client", "solve_block_task", "BlockStore",
           "ZARR_THRESHOLD", "worker_bytes", "require_distributed"]

#: A block whose result is larger than this (bytes) goes through the zarr store instead
#: of being returned. Measured on a LocalCluster (benchmarks/bench_dask_blocks.py,
#: benchmarks/results/dask_blocks.txt, quiet machine): returning is faster up to 256 MB
#: (0.66 s against 0.85 s), zarr from 512 MB (1.76 s against 3.05 s), and a returned
#: block costs the client twice its size (Dask's frames, then the array), zarr one chunk
#: of rows (67 MB).
ZARR_THRESHOLD = 256_000_000
#: Rows of a zarr chunk (a chunk is ZARR_ROWS x block columns; the client reads a block
#: back this many rows at a time).
ZARR_ROWS = 1 << 18
#: How long a cancel waits for the scheduler to drop the blocks (seconds).
CANCEL_WAIT = 30.0

# one entry per worker process: (key, unknowns, B, BlockSolver)
_CACHE: dict[str, Any] = {}
_CACHE_LOCK = threading.Lock()
# a worker with several threads solves multigrid blocks side by side (as the in-process
# solve does), but one direct (CHOLMOD / SuperLU) solve at a time: a factor's workspace
# is not shared between threads; its BLAS uses the worker's cores instead
_DIRECT_LOCK = threading.Lock()


def require_distributed():
    """The ``distributed`` module, or a clear error naming the extra to install."""
    try:
        import distributed
    except ImportError:
        from ..errors import HcvisInputError

        raise HcvisInputError(
            "computing on a Dask cluster needs dask.distributed: pip install 'hcvis[dask]'"
        ) from None
    return distributed


def _zarr():
    try:
        import zarr
    except ImportError:
        from ..errors import HcvisInputError

        raise HcvisInputError(
            "column blocks larger than the zarr threshold go through a zarr store, which "
            "needs zarr 3: pip install 'hcvis[dask]' (or raise hcvis.zarr-threshold)"
        ) from None
    return zarr


def _key(vertices: NDArray, faces: NDArray | None, level: int, method: str, dtype: str) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(vertices, dtype=np.float64).tobytes())
    if faces is not None:
        h.update(np.ascontiguousarray(faces, dtype=np.int64).tobytes())
    h.update(f"{level}:{method}:{dtype}".encode())
    return h.hexdigest()


def _worker_system(vertices, faces, level: int, method: str, dtype: str = "float64"):
    """(B, BlockSolver) for this cage, level and store precision, built once per worker
    process (a float32 store's hierarchy keeps no float64 matrix, as in-process)."""
    key = _key(vertices, faces, level, method, dtype)
    with _CACHE_LOCK:
        if _CACHE.get("key") == key:
            return _CACHE["B"], _CACHE["solver"]
        from .lattice import rasterize_cage, assemble
        from .solvers3d import BlockSolver
        from ..cage import Cage
        from ..grid import make_grid

        cage = Cage(vertices, faces)
        grid = make_grid(cage, level)
        ras, _, _, dims = rasterize_cage(cage, grid)
        _, A, B, _ = assemble(cage, ras, dims)
        del ras
        solver = BlockSolver(A, method=method, keep_float64=np.dtype(dtype) != np.float32)
        _CACHE.clear()
        _CACHE.update(key=key, B=B, solver=solver)
        return B, solver


class BlockStore:
    """A directory holding one zarr array, (n_unknowns, N), that workers write blocks into.

    ``root/columns.zarr`` is the array (uncompressed, chunks of ``ZARR_ROWS`` rows x
    ``block`` columns, so that a block owns whole chunks), ``root/live`` a marker with
    the solve's token: workers check it to see the store (the same directory as the
    client's) and that the solve still runs.

    Parameters
    ----------
    root : str
        The store's directory (made by :meth:`create`).
    token : str
    """

    ARRAY = "columns.zarr"
    MARKER = "live"

    def __init__(self, root: str, token: str) -> None:
        self.root = root
        self.token = token

    @property
    def array_path(self) -> str:
        return os.path.join(self.root, self.ARRAY)

    @property
    def marker_path(self) -> str:
        return os.path.join(self.root, self.MARKER)

    @classmethod
    def create(cls, directory: str, shape: tuple[int, int], block: int, dtype) -> "BlockStore":
        """A new store in a new directory under ``directory``."""
        zarr = _zarr()
        root = tempfile.mkdtemp(prefix="hcvis-blocks-", dir=directory)
        store = cls(root, uuid.uuid4().hex)
        try:
            zarr.create_array(
                store=store.array_path, shape=shape, dtype=np.dtype(dtype),
                chunks=(min(ZARR_ROWS, max(1, shape[0])), block), compressors=None,
                fill_value=np.nan, chunk_key_encoding={"name": "default", "separator": "/"},
            )
            with open(store.marker_path, "w", encoding="ascii") as fh:
                fh.write(store.token)
        except BaseException:
            shutil.rmtree(root, ignore_errors=True)
            raise
        return store

    def live(self) -> bool:
        """Whether this solve still runs (its marker is there, with its token)."""
        try:
            with open(self.marker_path, encoding="ascii") as fh:
                return fh.read() == self.token
        except OSError:
            return False

    def write(self, start: int, X: NDArray) -> bool:
        """(On a worker) write block ``X`` (n, k) at columns ``start:``; False if cancelled.

        A store removed meanwhile (the solve was cancelled or failed) is removed again
        after the write, which may have made its directories anew.
        """
        if not self.live():
            return False
        zarr = _zarr()
        try:
            array = zarr.open_array(self.array_path, mode="r+")
            array[:, start:start + X.shape[1]] = X
        finally:
            if not self.live():
                shutil.rmtree(self.root, ignore_errors=True)
        return self.live()

    def read_into(self, out: NDArray, out_rows: NDArray, start: int, stop: int) -> None:
        """(On the client) ``out[out_rows, start:stop]`` = the block, a chunk of rows at a
        time; then the block's chunk files are deleted (the disk holds blocks in flight)."""
        zarr = _zarr()
        array = zarr.open_array(self.array_path, mode="r")
        n = array.shape[0]
        for r0 in range(0, n, ZARR_ROWS):
            r1 = min(n, r0 + ZARR_ROWS)
            out[out_rows[r0:r1], start:stop] = array[r0:r1, start:stop]
        column = start // array.chunks[1]
        for row in range(-(-n // array.chunks[0])):
            try:
                os.remove(os.path.join(self.array_path, "c", str(row), str(column)))
            except FileNotFoundError:
                pass

    def remove(self) -> None:
        """Remove the store: the marker first, so that a worker still writing cleans up."""
        try:
            os.remove(self.marker_path)
        except OSError:
            pass
        shutil.rmtree(self.root, ignore_errors=True)


def _marker_text(path: str) -> str | None:
    """(On a worker) the marker file's text, None if this worker does not see it."""
    try:
        with open(path, encoding="ascii") as fh:
            return fh.read()
    except OSError:
        return None


def _workers_not_seeing(client, store: BlockStore) -> list[str]:
    """Addresses of the workers to which ``store`` is not the client's directory."""
    seen = client.run(_marker_text, store.marker_path)
    return sorted(address for address, text in seen.items() if text != store.token)


def _known_keys(keys, dask_scheduler=None) -> list[str]:
    """(On the scheduler) which of ``keys`` it still knows."""
    return [k for k in keys if k in dask_scheduler.tasks]


def _wait_dropped(client, keys: list[str], timeout: float = CANCEL_WAIT) -> None:
    """Wait until the scheduler has dropped ``keys`` (cancel-keys is fire and forget)."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            left = client.run_on_scheduler(_known_keys, keys)
        except Exception:  # a scheduler that does not run functions: nothing to wait on
            return
        if not left or time.monotonic() > deadline:
            return
        time.sleep(0.02)


#: A worker's resident memory per unknown while it sets up the multigrid hierarchy (the
#: assembled matrix, the hierarchy being built, the right-hand sides), bytes; measured
#: (benchmarks/bench_dask_worker.py, one-thread worker, 162-vertex icosphere, float32):
#: level 7, 0.94 GB for 1.06 M unknowns; level 8, 6.13 GB for 8.49 M: 720 B an unknown
#: (less the 0.17 GB a process starts with). Above the in-process constants' solver
#: (420 B an unknown), which leave this phase to the store that dominates in-process.
WORKER_SETUP_PER_UNKNOWN = 720


def worker_bytes(cage, level: int, *, itemsize: int, block: int, threads: int,
                 returned: bool) -> dict[str, int]:
    """Peak memory of one worker process (bytes).

    A worker labels and assembles the grid (``assembly``), sets up the factor or
    hierarchy (``setup``; multigrid: :data:`WORKER_SETUP_PER_UNKNOWN`, measured), then
    holds the labels, the matrix and its factor or hierarchy (``solver``), ``threads``
    blocks in flight (``blocks``; one at a time for a direct solver) and, when blocks are
    returned, up to ``threads`` finished blocks waiting to be fetched (``held``); the
    in-process estimate's constants (:mod:`hcvis._engine.memory`). It holds no store.
    ``peak`` is the largest of the three phases.
    """
    from . import memory as m

    plan = m.plan_field(cage, level, itemsize=itemsize)
    amg = plan.method == "amg"
    per_column = (m.PER_UNKNOWN_COLUMN[itemsize] if amg else m.DIRECT_PER_COLUMN) * plan.n_unknowns
    assembly = m.PER_POINT * plan.n_points + m.PER_UNKNOWN_ASSEMBLY * plan.n_unknowns
    setup = m.PER_POINT_SOLVING * plan.n_points + (
        WORKER_SETUP_PER_UNKNOWN * plan.n_unknowns if amg else plan.solver)
    blocks = (threads if amg else 1) * block * per_column
    held = threads * block * plan.n_unknowns * itemsize if returned else 0
    solving = m.PER_POINT_SOLVING * plan.n_points + plan.solver + blocks + held
    return {"assembly": int(assembly), "setup": int(setup), "solver": int(plan.solver),
            "blocks": int(blocks), "held": int(held),
            "peak": int(max(assembly, setup, solving))}


def _check_workers_memory(client, cage, level: int, *, itemsize: int, block: int,
                          returned: bool) -> None:
    """:class:`hcvis.ResourceError` unless every machine's workers fit in its memory.

    Workers on one host share its memory (their estimates are added); what a host has is
    the least that its workers report (:func:`hcvis._engine.limits.available_bytes`).
    """
    from urllib.parse import urlsplit

    from .limits import USABLE_FRACTION, available_bytes
    from ..errors import ResourceError

    have = client.run(available_bytes)
    threads = client.nthreads()
    hosts: dict[str, list[str]] = {}
    for address in have:
        hosts.setdefault(urlsplit(address).hostname or address, []).append(address)
    for host, addresses in sorted(hosts.items()):
        needs = [worker_bytes(cage, level, itemsize=itemsize, block=block,
                              threads=threads.get(a, 1), returned=returned) for a in addresses]
        known = [have[a] for a in addresses if have[a] is not None]
        if not known:
            continue
        need = sum(n["peak"] for n in needs)
        room = USABLE_FRACTION * min(known)
        if need > room:
            one = needs[0]
            gb = lambda b: f"{b / 1e9:.1f}"  # noqa: E731
            raise ResourceError(
                f"level {level} needs about {gb(one['peak'])} GB on each Dask worker "
                f"(assembly {gb(one['assembly'])} GB, solver {gb(one['solver'])} GB, blocks "
                f"{gb(one['blocks'] + one['held'])} GB), {gb(need)} GB for the "
                f"{len(addresses)} workers on {host}, but only {gb(min(known))} GB are "
                f"available there: use fewer workers a machine, or a lower level")


def solve_block_task(vertices, faces, level: int, method: str, start: int, stop: int,
                     dtype: str, store: BlockStore | None = None
                     ) -> tuple[int, int, NDArray | None]:
    """A worker's task: columns ``start:stop`` of the field's solve, (n_unknowns, k).

    With ``store`` the block is written there and None is returned in its place (also
    when the solve was cancelled: nothing is solved or written then).
    """
    if store is not None and not store.live():
        return start, stop, None
    B, solver = _worker_system(vertices, faces, level, method, dtype)
    if solver.vcycle is None:
        with _DIRECT_LOCK:
            X = solver.solve(B, start, stop, dtype=np.dtype(dtype))
    else:
        X = solver.solve(B, start, stop, dtype=np.dtype(dtype))
    if store is None:
        return start, stop, X
    store.write(start, X)
    return start, stop, None


def _setting(name: str, given, default):
    if given is not None:
        return given
    import dask

    value = dask.config.get(f"hcvis.{name}", None)
    return default if value is None else value


def dask_column_solver(client, cage, level: int, *, output: str | None = None,
                       zarr_threshold: int | str | None = None,
                       zarr_directory: str | None = None) -> Callable:
    """A ``solve(A, B, out, out_rows, block, progress)`` that solves on ``client``'s workers.

    ``A`` and ``B`` (the client's own assembly) only give the sizes and the method; the
    workers assemble their own (the same, by the same code).

    Parameters
    ----------
    output : str, optional, keyword-only
        The field's file: the zarr store is made beside it unless a directory is set.
    zarr_threshold : int or str, optional, keyword-only
        Blocks of more bytes go through zarr (default: Dask config
        ``hcvis.zarr-threshold``, else :data:`ZARR_THRESHOLD`; ``0``: every block).
    zarr_directory : str, optional, keyword-only
        A directory every worker sees at the same path (default: Dask config
        ``hcvis.zarr-directory``, else beside ``output``, else the temporary directory).
        When the default is not seen by the workers, blocks are returned instead; a
        directory given here or in the config that they do not see is an error.
    """
    require_distributed()
    from .solvers3d import choose_method

    vertices = np.asarray(cage.vertices, dtype=np.float64)
    faces = None if cage.faces is None else np.asarray(cage.faces, dtype=np.int64)

    def solve(A, B, *, out, out_rows, block, progress=None) -> None:
        from dask.utils import parse_bytes
        from distributed import as_completed

        from ..errors import HcvisInputError

        n_unknowns, n_columns = B.shape
        method = choose_method(A.shape[0])
        block = int(block or 16)
        threshold = _setting("zarr-threshold", zarr_threshold, ZARR_THRESHOLD)
        threshold = parse_bytes(threshold) if isinstance(threshold, str) else int(threshold)
        directory = _setting("zarr-directory", zarr_directory, None)
        chosen = directory is not None
        if directory is None:
            directory = (os.path.dirname(os.path.abspath(output)) if output
                         else tempfile.gettempdir())
        itemsize = np.dtype(out.dtype).itemsize
        starts = range(0, n_columns, block)
        spill = {s: n_unknowns * (min(n_columns, s + block) - s) * itemsize > threshold
                 for s in starts}
        store = None
        futures: list = []
        try:
            if any(spill.values()):
                store = BlockStore.create(os.path.abspath(directory), (n_unknowns, n_columns),
                                          block, out.dtype)
                blind = _workers_not_seeing(client, store)
                if blind:
                    store.remove()
                    store = None
                    if chosen:
                        raise HcvisInputError(
                            f"the zarr directory {directory} is not the same directory on "
                            f"the Dask workers {', '.join(blind)}: set hcvis.zarr-directory "
                            f"to a directory they all share")
                    spill = dict.fromkeys(spill, False)  # the default: return blocks
            _check_workers_memory(client, cage, level, itemsize=itemsize, block=block,
                                  returned=not all(spill.values()))
            # the cage goes with every task (a few kB): data scattered to the workers is
            # lost with the worker that holds it, and Dask cannot make it again
            # keys unique to this solve: an earlier solve's may still be known
            run = uuid.uuid4().hex
            futures = [
                client.submit(solve_block_task, vertices, faces, level, method, start,
                              min(n_columns, start + block), np.dtype(out.dtype).name,
                              store if spill[start] else None,
                              pure=False, key=f"hcvis-columns-{start}-{run}")
                for start in starts
            ]
            done = 0
            if progress is not None:
                via = f", {sum(spill.values())} through zarr" if store is not None else ""
                progress(0.15, f"solving {n_columns} coordinates in {len(futures)} blocks "
                         f"on {len(client.scheduler_info()['workers'])} workers{via}")
            for future in as_completed(futures):
                start, stop, X = future.result()
                if X is None:
                    assert store is not None  # (a block comes back as None only through it)
                    store.read_into(out, out_rows, start, stop)
                else:
                    out[out_rows, start:stop] = X
                del X
                done += stop - start
                future.release()
                if progress is not None:
                    progress(0.15 + 0.85 * done / n_columns,
                             f"solved {done} of {n_columns} (Dask)")
        except BaseException:
            if futures:
                client.cancel(futures)
                _wait_dropped(client, [f.key for f in futures])
            raise
        finally:
            if store is not None:
                store.remove()

    return solve


def local_client(n_workers: int, *, threads_per_worker: int | None = None):
    """A ``Client`` of a new local cluster of ``n_workers`` processes.

    ``threads_per_worker`` (default: the cores this process may use, shared out among
    the workers, at least 1) threads run blocks side by side in each worker, which sets
    up its solver once for all of them; its BLAS gets as many threads (Dask's nanny sets
    1 otherwise), for the direct solver's one-at-a-time solves.
    """
    distributed = require_distributed()
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    threads = int(threads_per_worker or max(1, cores // max(1, int(n_workers))))
    blas = {name: str(threads) for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS",
                                            "OPENBLAS_NUM_THREADS")}
    cluster = distributed.LocalCluster(
        n_workers=int(n_workers), threads_per_worker=threads, processes=True,
        dashboard_address=":0", memory_limit=0,  # any free port: never a clash
        env=blas,  # the nanny's environment for its worker, over its pre-spawn default
    )
    return distributed.Client(cluster)
