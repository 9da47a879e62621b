"""Deforming a bound mesh: hcvis.Deformer against a dense weight-matrix product.

Run:  python benchmarks/bench_deform.py            (about a minute on 2 cores)
      python benchmarks/bench_deform.py --quick    (fewer repeats, 1e5 points only)

Setup: a 64-vertex star-shaped concave cage, its harmonic field at level 8 (and 7, 9 for
comparison), M random points inside the cage (M = 100,000 and 1,000,000). Both methods
deform the same points for the same moved cages:

* dense baseline: ``W @ moved`` with ``W`` the (M, 64) float64 weights (numpy / BLAS);
* dense, blocked: the same product in blocks of 4096 rows (OpenBLAS then stays on one
  thread, which on a busy 2-core machine is much faster than its threaded product);
* hcvis: ``Deformer.deform(moved)``, the grid-node store (see ``hcvis/deform.py``), for
  moves of every vertex at once;
* hcvis drag: the same, but each call moves one vertex further, as a drag does (the
  deformer then updates its last result from that vertex's column).

Times are wall-clock medians over many calls (``hcvis cpu``: the median CPU time of the
same calls, which leaves out waiting for a core on a loaded machine): five rounds, each calling every method a number of
times in a row (warm caches, as during a drag), so that the load of a shared machine
hits all methods alike. The accuracy columns check the identities on
the same run: the largest difference from ``field.weights(p) @ moved`` for a random move (on 20,000 of
the points), and the
error of a rotated + scaled + translated cage against the same transform of the points.
Targets (issue 3): 1e5 points <= 3 ms, 1e6 points <= 30 ms, identities to 1e-9.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def star_cage(n_vertices: int = 64, inner: float = 0.6):
    """A star-shaped concave polygon with ``n_vertices`` vertices (alternating radii)."""
    angle = np.linspace(0, 2 * np.pi, n_vertices, endpoint=False)
    radius = np.where(np.arange(n_vertices) % 2 == 0, 1.0, inner)
    return np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)


def points_inside(cage, n: int, seed: int = 0):
    from hcvis._engine.polygon import contains

    rng = np.random.default_rng(seed)
    found = []
    total = 0
    while total < n:
        candidates = rng.uniform(-1, 1, (2 * n, 2))
        candidates = candidates[contains(cage, candidates)]
        found.append(candidates)
        total += len(candidates)
    return np.concatenate(found)[:n]


def interleaved_medians(functions, repeats: int, *, rounds: int = 5):
    """Median wall time and median CPU time of each function.

    ``rounds`` rounds, each running every function ``repeats // rounds`` times in a row
    (warm, as on a drag), so that the load of a shared machine is spread over all of
    them alike. CPU time (this process, all threads) leaves out the time the process
    waited for a core, but counts the spinning of idle BLAS threads.
    """
    wall = [[] for _ in functions]
    cpu = [[] for _ in functions]
    for _ in range(rounds):
        for k, f in enumerate(functions):
            f()  # warm up after the other functions ran
            for _ in range(max(1, repeats // rounds)):
                start, start_cpu = time.perf_counter(), time.process_time()
                f()
                cpu[k].append(time.process_time() - start_cpu)
                wall[k].append(time.perf_counter() - start)
    return [float(np.median(t)) for t in wall], [float(np.median(t)) for t in cpu]


def main() -> None:
    import warnings

    import hcvis
    try:
        from hcvis._engine.carried import blocked_product
    except ImportError:  # an older --tree baseline
        from hcvis.deform import blocked_product

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats, 1e5 points only")
    args = parser.parse_args()
    sizes = [100_000] if args.quick else [100_000, 1_000_000]
    levels = [8] if args.quick else [7, 8, 9]

    cage = hcvis.Cage(star_cage())
    rng = np.random.default_rng(1)
    moves = [cage.vertices + rng.normal(scale=0.05, size=cage.vertices.shape) for _ in range(8)]
    angle, scale, shift = 0.7, 1.3, np.array([0.4, -0.2])
    rotation = scale * np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    similar = cage.vertices @ rotation.T + shift

    print(f"cage: {cage.n_vertices}-vertex star; points uniformly random inside it; "
          f"speed-up against the faster dense variant; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    header = (
        f"{'level':>5} {'points':>9} {'dense ms':>9} {'blocked ms':>10} {'hcvis ms':>9} {'hcvis cpu':>9} {'drag ms':>9} {'speed-up':>8} "
        f"{'stored rows':>11} {'MB dense':>8} {'MB hcvis':>8} {'bind s':>7} "
        f"{'|hcvis-dense|':>13} {'similarity err':>14}"
    )
    print(header)
    print("-" * len(header))
    all_points = points_inside(cage, max(sizes))
    for level in levels:
        field = hcvis.harmonic_field(cage, level=level)
        for m in sizes:
            points = all_points[:m]
            start = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # every point is inside: no warning expected
                deformer = hcvis.Deformer(field, points)
            bind_seconds = time.perf_counter() - start
            dense_weights = np.ascontiguousarray(deformer.weights())  # (M, 64) float64
            repeats = (60 if m <= 100_000 else 20) // (3 if args.quick else 1)
            state = {"k": 0}

            def dense():
                dense_weights @ moves[state["k"] % len(moves)]

            def dense_blocked():
                blocked_product(dense_weights, moves[state["k"] % len(moves)])

            def ours():
                deformer.deform(moves[state["k"] % len(moves)])
                state["k"] += 1

            dragged = np.array(moves[0])

            def drag():
                k = state["k"] = state["k"] + 1
                dragged[5] = moves[0][5] + 0.05 * np.array([np.cos(0.1 * k), np.sin(0.1 * k)])
                deformer.deform(dragged)

            (t_dense, t_blocked, t_ours, t_drag), cpu = interleaved_medians(
                [dense, dense_blocked, ours, drag], repeats
            )
            # against the field itself (not the deformer's own store), on 20,000 points
            check = slice(0, 20_000)
            field_weights = field.weights(points[check])
            diff = max(
                float(np.abs(deformer.deform(mv)[check] - field_weights @ mv).max())
                for mv in moves[:2]
            )
            similarity_error = float(
                np.abs(deformer.deform(similar) - (points @ rotation.T + shift)).max()
            )
            store_mb = (
                deformer.node_weights.nbytes
                + deformer.interpolation.data.nbytes
                + deformer.interpolation.indices.nbytes
                + deformer.interpolation.indptr.nbytes
            ) / 1e6
            print(
                f"{level:>5} {m:>9,} {t_dense * 1e3:>9.2f} {t_blocked * 1e3:>10.2f} "
                f"{t_ours * 1e3:>9.2f} {cpu[2] * 1e3:>9.2f} {t_drag * 1e3:>9.2f} "
                f"{min(t_dense, t_blocked) / t_ours:>7.1f}x "
                f"{deformer.n_stored_rows:>11,} "
                f"{dense_weights.nbytes / 1e6:>8.0f} {store_mb:>8.1f} {bind_seconds:>7.2f} "
                f"{diff:>13.1e} {similarity_error:>14.1e}",
                flush=True,
            )
            del dense_weights, deformer


if __name__ == "__main__":
    main()
