"""Harmonic, mean value and Green coordinates on the same pose: cost and what they do.

For the 2D horseshoe (its right half turned 30 degrees about the top, opening the C) and
the 3D character of data/3d (its posed cage raises the right arm), per family:

* field: ``hcvis.coordinate_field`` at the level given (median of --repeat runs);
* bind: ``hcvis.Deformer(field, mesh)`` (median);
* drag: one ``Deformer.deform`` per step of a handle dragged in 40 small steps after the
  pose (median, milliseconds);
* negative: share of the bound mesh points' weights below -1e-6 (Green: the vertex
  coordinates phi), and the smallest weight;
* angles: the posed mesh's largest and mean change of a triangle's corner angle
  (hcvis.distortion, degrees).

Harmonic coordinates are the baseline measured in the same run; ratios are against it.
Run it under the quiet lock: ``/work/notes/bin/quiet run python3 benchmarks/bench_families.py``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import hcvis  # noqa: E402
import hcvis.examples  # noqa: E402
import hcvis.io  # noqa: E402

FAMILIES = ("harmonic", "mean-value", "green")
DATA = os.path.join(os.path.dirname(__file__), "..", "data", "3d")


def open_horseshoe(cage: hcvis.Cage, degrees: float = 30.0) -> np.ndarray:
    """(N, 2): the horseshoe with its right half (x > 0.05) turned about (0, 0.76)."""
    moved = np.array(cage.vertices, dtype=np.float64)
    right = moved[:, 0] > 0.05
    angle = np.radians(degrees)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    moved[right] = (moved[right] - [0.0, 0.76]) @ rotation.T + [0.0, 0.76]
    return moved


def cases(level_2d: int, level_3d: int):
    horseshoe = hcvis.examples.load("horseshoe")
    yield "2D horseshoe", horseshoe.cage, horseshoe.mesh, open_horseshoe(horseshoe.cage), level_2d
    cage = hcvis.io.read_cage(os.path.join(DATA, "character_cage.obj"))
    mesh = hcvis.io.read_mesh(os.path.join(DATA, "character_mesh.obj"))
    posed = hcvis.io.read_moved_cage(os.path.join(DATA, "character_posed_cage.obj"), cage)
    yield "3D character", cage, mesh, posed, level_3d


def timed(function, repeat: int):
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def measure(cage, mesh, posed, level: int, family: str, repeat: int) -> dict[str, float]:
    field_time, field = timed(lambda: hcvis.coordinate_field(cage, family=family, level=level), repeat)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # points outside stay put: reported by the row
        bind_time, deformer = timed(lambda: hcvis.Deformer(field, mesh), repeat)
    deformer.deform(posed)
    handle = int(np.argmax(np.linalg.norm(posed - cage.vertices, axis=1)))
    size = float(np.ptp(cage.vertices, axis=0).max())
    moved = posed.copy()
    steps = []
    for k in range(40):
        moved[handle] += 1e-3 * size * np.sin([k, k + 1.0, k + 2.0][: cage.dim])
        start = time.perf_counter()
        deformer.deform(moved)
        steps.append(time.perf_counter() - start)
    weights = deformer.weights()[deformer.inside]
    posed_mesh = deformer.deformed_mesh(posed)
    summary = deformer.last_distortion
    return {
        "field_s": field_time,
        "bind_s": bind_time,
        "drag_ms": 1e3 * statistics.median(steps),
        "negative": float(np.mean(weights < -1e-6)),
        "smallest": float(weights.min()),
        "max_angle": float(summary.max_angle_distortion),
        "mean_angle": float(summary.mean_angle_distortion),
        "points": posed_mesh.n_points,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level-2d", type=int, default=7)
    parser.add_argument("--level-3d", type=int, default=5)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(f"load {os.getloadavg()[0]:.2f} at start; medians of {args.repeat} (field, bind), "
          f"of 40 steps (drag)")
    for name, cage, mesh, posed, level in cases(args.level_2d, args.level_3d):
        print(f"\n{name}: {cage.n_vertices} cage vertices, {mesh.n_points} mesh points, level {level}")
        print(f"{'family':<11} {'field s':>8} {'bind s':>8} {'drag ms':>8} {'x harm.':>8} "
              f"{'w<0':>7} {'min w':>8} {'max deg':>8} {'mean deg':>8}")
        base = None
        for family in FAMILIES:
            row = measure(cage, mesh, posed, level, family, args.repeat)
            base = base or row
            print(f"{family:<11} {row['field_s']:8.3f} {row['bind_s']:8.3f} {row['drag_ms']:8.3f} "
                  f"{row['drag_ms'] / base['drag_ms']:8.2f} {100 * row['negative']:6.1f}% "
                  f"{row['smallest']:8.4f} {row['max_angle']:8.2f} {row['mean_angle']:8.2f}")
    print(f"\nload {os.getloadavg()[0]:.2f} at end")


if __name__ == "__main__":
    main()
