"""Pose sequences: the cost of a frame, and of writing 100 frames of the character.

Run:  python benchmarks/bench_animation.py              (about 3 minutes on 2 cores)
      python benchmarks/bench_animation.py --quick      (no 1M-point mesh, no movies)

Setup: the character-like model of ``tests/character.py`` (about 15,000 vertices, a
116-vertex cage), its harmonic field at ``--level`` (default 6), three keyframes (rest,
right arm raised 35 degrees, rest again), 100 frames, Catmull-Rom between the keyframes.
And a 1,000,000-point mesh: the character's vertices drawn at random and jittered by
0.01 (a dense point cloud of the same body).

Per-frame cost (median over the 100 frames, five rounds interleaved so that a shared
machine's load hits all alike; wall time, and the process's CPU time, which a busy machine
inflates less):

* baseline: a plain loop ``deformer.deform(cage)`` over the 100 frames' cages, computed
  beforehand (what a user writes without hcvis.animation);
* ``deform_sequence(..., out=buffer)``: the interpolation of each frame's cage and its
  deformation in place;
* ``deform_sequence(...)``: the same with a new array per frame (the default).

Export: the wall time of each writer of :mod:`hcvis.export` and :mod:`hcvis.movie` for the
100 frames of the character (``hcvis animate``'s work after the field and the binding).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))


def per_frame_costs(deformer, sequence, at, rounds: int = 5) -> dict[str, tuple[float, float]]:
    """(median wall, median CPU) seconds a frame of each way, rounds interleaved."""
    from hcvis.animation import deform_sequence

    cages = sequence.cages_at(at)
    out = np.empty((deformer.n_points, deformer.dim))
    results: dict[str, list[tuple[float, float]]] = {
        "baseline deform loop": [], "deform_sequence(out=)": [], "deform_sequence()": []}

    def baseline():
        for cage in cages:
            deformer.deform(cage)

    def in_place():
        for _ in deform_sequence(deformer, sequence, frames=at, out=out):
            pass

    def fresh():
        for _ in deform_sequence(deformer, sequence, frames=at):
            pass

    for _ in range(rounds):
        for name, function in (("baseline deform loop", baseline),
                               ("deform_sequence(out=)", in_place),
                               ("deform_sequence()", fresh)):
            start, cpu = time.perf_counter(), time.process_time()
            function()
            results[name].append(((time.perf_counter() - start) / len(at),
                                  (time.process_time() - cpu) / len(at)))
    return {name: (statistics.median(v[0] for v in values), statistics.median(v[1] for v in values))
            for name, values in results.items()}


def _print_costs(costs: dict[str, tuple[float, float]]) -> None:
    base_wall, base_cpu = costs["baseline deform loop"]
    for name, (wall, cpu) in costs.items():
        print(f"  per frame, {name:<24} {1e3 * wall:8.2f} ms wall ({wall / base_wall:.2f} x baseline),"
              f" {1e3 * cpu:8.2f} ms CPU ({cpu / base_cpu:.2f} x)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", type=int, default=6)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

    import hcvis
    from character import character_cage, character_mesh, raised_arm
    from hcvis import export
    from hcvis.animation import PoseSequence
    from hcvis.model import Model
    from hcvis.movie import render_movie

    print(f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (1, 5 min)")
    cage = character_cage()
    mesh = character_mesh()
    start = time.perf_counter()
    field = hcvis.harmonic_field(cage, level=args.level)
    print(f"field: {cage.n_vertices} cage vertices, level {args.level}, "
          f"{time.perf_counter() - start:.1f} s")
    rest = np.asarray(cage.vertices)
    sequence = PoseSequence.make(cage, [rest, raised_arm(cage, 35.0), rest], times=[0, 2, 4],
                                 interpolation="catmull-rom")
    at = sequence.frame_times(100)

    start = time.perf_counter()
    deformer = hcvis.Deformer(field, mesh)
    print(f"character: {deformer.n_points} vertices, {mesh.n_cells} triangles, bound in "
          f"{time.perf_counter() - start:.2f} s")
    costs = per_frame_costs(deformer, sequence, at)
    _print_costs(costs)

    if not args.quick:
        rng = np.random.default_rng(0)
        surface = np.asarray(mesh.points)
        points = surface[rng.integers(0, len(surface), 1_000_000)]
        points = points + 0.01 * rng.standard_normal(points.shape)
        start = time.perf_counter()
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            big = hcvis.Deformer(field, points)
        print(f"1M-point mesh: {big.n_points} points, bound in {time.perf_counter() - start:.1f} s")
        _print_costs(per_frame_costs(big, sequence, at[::5], rounds=3))
        del big

    print("export of 100 frames of the character (seconds, one run each):")
    with tempfile.TemporaryDirectory() as folder:
        jobs = [
            ("glb, 3 keyframe targets", lambda: export.write_glb(
                os.path.join(folder, "walk.glb"), deformer, sequence, frame_times=at)),
            ("glb, 100 frame targets", lambda: export.write_glb(
                os.path.join(folder, "frames.glb"), deformer, sequence, frame_times=at,
                per_frame=True)),
            ("pvd + 100 vtp", lambda: export.write_pvd(
                os.path.join(folder, "walk.pvd"), deformer, sequence, at)),
            ("100 obj frames", lambda: export.write_frame_sequence(
                os.path.join(folder, "walk.obj"), deformer, sequence, at)),
            ("sparse weights k=8 + npz", lambda: export.write_weights_npz(
                os.path.join(folder, "w.npz"), export.sparse_weights(deformer, 8))),
        ]
        if not args.quick:
            model = Model(cage, mesh)
            model.set_field(field, deformer=deformer)
            cages = sequence.cages_at(at)
            jobs += [(f"{ext} 800x600", (lambda ext=ext: render_movie(
                model, cages, os.path.join(folder, f"walk{ext}"), fps=25, size=(800, 600))))
                for ext in (".gif", ".mp4")]
        for name, job in jobs:
            start = time.perf_counter()
            job()
            print(f"  {name:<26} {time.perf_counter() - start:7.2f} s")
    print(f"load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
