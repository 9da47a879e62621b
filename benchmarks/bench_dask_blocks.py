"""How a solved column block gets from a Dask worker to the client: returned, or through
the zarr store (hcvis._engine.dask.BlockStore). Chooses hcvis._engine.dask.ZARR_THRESHOLD.

    python benchmarks/bench_dask_blocks.py [--sizes MB ...] [--repeat 3]

Each case runs in a fresh process with a fresh LocalCluster of one worker (one thread).
The worker makes a float32 block of the given size (n x 16 columns, as a multigrid
block), then either returns it or writes it into a BlockStore; the client writes it into
a store array through a row index, as the solve does. Measured: the time from the end
of the block's arithmetic to the block being in the client's store (the worker's write
and the client's read for zarr; serialisation, the transfer and deserialisation for a
returned block), and the growth of the worker's and the client's peak resident memory
(ru_maxrss) over what they held before the block.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

COLUMNS = 16
HERE = os.path.dirname(os.path.abspath(__file__))


def _worker_block(n: int, k: int, store) -> tuple:
    import numpy as np

    before = _resident()
    # values that do not compress (Dask may lz4 its messages), as a solve's hardly do
    X = np.random.default_rng(0).random((n, k), dtype=np.float32)
    done = time.time()
    if store is None:
        return done, before, X
    store.write(0, X)
    return done, before, None


def _resident() -> int:
    with open("/proc/self/statm", encoding="ascii") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _peak() -> int:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def child(way: str, megabytes: float, directory: str) -> dict:
    import numpy as np
    from distributed import Client, LocalCluster

    from hcvis._engine.dask import BlockStore

    n = int(megabytes * 1e6 / 4 / COLUMNS)
    out = np.full((n, COLUMNS), np.nan, dtype=np.float32)  # the client's store, touched
    rows = np.arange(n)
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                           dashboard_address=":0", memory_limit=0)
    client = Client(cluster)
    try:
        store = (BlockStore.create(directory, (n, COLUMNS), COLUMNS, np.float32)
                 if way == "zarr" else None)
        client_before = _resident()
        future = client.submit(_worker_block, n, COLUMNS, store, pure=False)
        done, worker_before, X = future.result()
        if X is None:
            store.read_into(out, rows, 0, COLUMNS)
        else:
            out[rows, 0:COLUMNS] = X
        seconds = time.time() - done
        del X
        future.release()
        client_after = _peak()
        worker_after = client.run(_peak)
        worker_peak = list(worker_after.values())[0]
        assert not np.isnan(out).any()
        if store is not None:
            store.remove()
    finally:
        client.close()
        cluster.close()
    return {"way": way, "mb": megabytes, "seconds": seconds,
            "worker_growth_mb": (worker_peak - worker_before) / 1e6,
            "client_growth_mb": (client_after - client_before) / 1e6}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="*", type=float, default=[16, 64, 256, 1024, 2048],
                        metavar="MB")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--directory", default=tempfile.gettempdir())
    parser.add_argument("--child", nargs=2, metavar=("WAY", "MB"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.child[0], float(args.child[1]), args.directory)))
        return 0
    print(f"bench_dask_blocks, {time.strftime('%Y-%m-%d %H:%M')}, load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; medians of {args.repeat}")
    print("| block | way | block to store | worker peak growth | client peak growth |")
    print("|---|---|---|---|---|")
    for mb in args.sizes:
        for way in ("return", "zarr"):
            runs = []
            for _ in range(args.repeat):
                res = subprocess.run(
                    [sys.executable, __file__, "--child", way, str(mb),
                     "--directory", args.directory],
                    capture_output=True, text=True, check=False,
                    env=dict(os.environ, PYTHONPATH=os.path.join(HERE, "..")))
                if res.returncode:
                    print(res.stderr[-2000:], file=sys.stderr)
                    return 1
                runs.append(json.loads(res.stdout.strip().splitlines()[-1]))
            med = lambda key: statistics.median(r[key] for r in runs)  # noqa: E731
            print(f"| {mb:.0f} MB | {way} | {med('seconds'):.2f} s | "
                  f"{med('worker_growth_mb'):.0f} MB | {med('client_growth_mb'):.0f} MB |",
                  flush=True)
    print(f"(load average {os.getloadavg()[0]:.1f} at the end)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
