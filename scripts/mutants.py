"""Plant small errors in hcvis, one at a time, and report which ones the tests miss.

Command (from the repository root; about 15 minutes on 2 cores, so through the lock):

    /work/notes/bin/quiet share python3 scripts/mutants.py          # every mutant
    python3 scripts/mutants.py --list                               # what is planted
    python3 scripts/mutants.py --only store-no-clip,obj-negative-all

Each mutant is an exact text replacement in one module (it must match exactly once,
so a mutant that no longer applies is reported as such, not silently skipped). The
checkout is never changed: the project (hcvis/, tests/, scripts/, data/, pyproject.toml)
is copied once into a temporary folder, each mutant is applied there, the tests named
for it run against that copy (``python -m pytest -x -q`` with the copy first on
``sys.path``), and the file is restored. A mutant is *caught* when the tests fail; it
*survives* when they pass. Exit status 0 when every mutant is caught, 1 otherwise.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@dataclass(frozen=True)
class Mutant:
    name: str
    path: str          # module, relative to the repository
    old: str           # exact text, once in the file
    new: str
    tests: tuple[str, ...]  # pytest node ids or files
    why: str = ""      # what the error is


ENGINE_TESTS = ("tests/test_exact_raw.py", "tests/test_solve_figures.py")
M = Mutant
MUTANTS = [
    # -- engine: assembly ------------------------------------------------------------
    M("theta-1pct", "hcvis/_engine/lattice.py",
      "theta = np.maximum(c_theta[pos_c[r]], 1e-12)",
      "theta = np.maximum(c_theta[pos_c[r]] * 1.01, 1e-12)",
      ("tests/test_exact_raw.py",), "crossing fractions 1% too large"),
    M("theta-10pct", "hcvis/_engine/lattice.py",
      "theta = np.maximum(c_theta[pos_c[r]], 1e-12)",
      "theta = np.maximum(c_theta[pos_c[r]] * 1.1, 1e-12)",
      ("tests/test_reference.py",), "crossing fractions 10% too large (the FEM reference)"),
    M("regular-diag", "hcvis/_engine/lattice.py",
      "            diag[regular] += 1.0",
      "            diag[regular] += 1.001",
      ENGINE_TESTS, "a regular arm's diagonal weight off by 0.1%"),
    M("on-cage-neighbour", "hcvis/_engine/lattice.py",
      "            diag[r] += 1.0\n            near[r] = True\n            o = on_index",
      "            diag[r] += 2.0\n            near[r] = True\n            o = on_index",
      ("tests/test_exact_raw.py::test_rectangle_raw_solve_and_weights_are_bilinear",
       "tests/test_exact_raw.py::test_box_raw_solve_reproduces_linear_functions"),
      "a neighbour on the cage weighted as at theta = 1/2"),
    M("solve-random", "hcvis/_engine/lattice.py",
      "        store.values[rows_unknown] = X\n",
      "        store.values[rows_unknown] = np.random.default_rng(0).random(X.shape)\n",
      ("tests/test_exact_raw.py::test_triangle_raw_solve_is_barycentric",),
      "the 2D solve replaced by random positive numbers"),
    M("solve-noise", "hcvis/_engine/lattice.py",
      "        store.values[rows_unknown] = X\n",
      "        store.values[rows_unknown] = X + 1e-6 * (np.arange(X.size).reshape(X.shape) % 3)\n",
      ("tests/test_exact_raw.py", "tests/test_solve_figures.py"),
      "1e-6 of error in the 2D solve"),
    # -- engine: the store's correction and figures -------------------------------------
    M("store-no-clip", "hcvis/_engine/store.py",
      "                np.maximum(block, 0, out=block)\n                rows = np.maximum(written, 0.0)",
      "                rows = written",
      ("tests/test_survivors.py::test_the_store_clips_negative_solve_values_at_zero",),
      "no clipping at 0 in the store"),
    M("store-least-norm", "hcvis/_engine/store.py",
      "        return np.where(weighted, raw * change, change)",
      "        return change",
      ("tests/test_survivors.py::test_the_store_clips_negative_solve_values_at_zero",
       "tests/test_3d_scale.py"),
      "the weighted row change replaced by the least-norm one"),
    M("figures-raw-after-correction", "hcvis/_engine/store.py",
      "        self.figures = SolveFigures(raw_pou, raw_lin, largest_change)",
      "        self.figures = SolveFigures(0.0, 0.0, 0.0)",
      ("tests/test_solve_figures.py",), "the solve's figures always 0"),
    M("residual-zero", "hcvis/_engine/lattice.py",
      "    store.figures = store.figures.with_residual(residual)",
      "    store.figures = store.figures.with_residual(0.0)",
      ("tests/test_solve_figures.py",), "the residual always 0"),
    M("diagnostics-pou-zero", "hcvis/field.py",
      "                pou = max(pou, float(np.abs(values.sum(axis=1) - 1.0).max()))",
      "                pou = 0.0",
      ("tests/test_survivors.py::test_diagnostics_report_a_broken_partition_of_unity",),
      "diagnostics() reporting a partition of unity error of 0"),
    # -- engine: reading weights in cut cells -----------------------------------------
    M("cut-cell-blend", "hcvis/_engine/lattice.py",
      "            a = (d_hi[r] / total[r])[:, None]",
      "            a = (d_lo[r] / total[r])[:, None]",
      ("tests/test_exact_raw.py::test_rectangle_raw_solve_and_weights_are_bilinear",),
      "the cut-cell blend weights swapped"),
    # -- deform / distortion ----------------------------------------------------------
    M("fan-first-triangle", "hcvis/distortion.py",
      "    for j in range(1, faces.shape[1] - 1):\n        cross",
      "    for j in range(1, 2):\n        cross",
      ("tests/test_survivors.py::test_a_quad_with_one_corner_moved_doubles_its_area",),
      "polygon area from the first fan triangle only"),
    M("angle-mean", "hcvis/distortion.py",
      "change = np.abs(_corner_angles(posed, faces) - _corner_angles(rest, faces)).max(axis=1)",
      "change = np.abs(_corner_angles(posed, faces) - _corner_angles(rest, faces)).mean(axis=1)",
      ("tests/test_survivors.py::test_the_distortion_doctests_run",
       "tests/test_survivors.py::test_the_angle_distortion_is_the_largest_corner_change"),
      "the mean corner-angle change instead of the largest"),
    # -- cage checks --------------------------------------------------------------------
    M("collinear-accepted", "hcvis/_checks/polygon.py",
      "        hit |= collinear_hit",
      "        pass",
      ("tests/test_survivors.py::test_edges_folding_back_are_named_as_crossing",),
      "collinear overlapping cage edges accepted"),
    # -- files ----------------------------------------------------------------------------
    M("obj-negative-all", "hcvis/_files/obj.py",
      "        return np.cumsum(kinds == kind) - (kinds == kind)",
      "        return np.full(len(kinds), int(np.sum(kinds == kind)))",
      ("tests/test_survivors_files.py::test_negative_obj_indices_count_only_the_vertices_above_their_line",),
      "a negative OBJ index resolved against every v record"),
    M("field-no-range", "hcvis/_files/field_checks.py",
      'if family == "harmonic" and (rows.min() < -tolerance or rows.max() > 1 + tolerance):',
      "if False:",
      ("tests/test_survivors_files.py::test_a_value_outside_0_1_is_refused_by_the_range_check",),
      "the loaded field's [0, 1] check removed"),
    M("field-no-pou", "hcvis/_files/field_checks.py",
      "        if pou.max() > tolerance:",
      "        if False:",
      ("tests/test_survivors_files.py::test_a_row_off_partition_of_unity_is_refused_by_that_check",),
      "the loaded field's partition-of-unity check removed"),
    M("field-no-grid", "hcvis/_files/field_checks.py",
      "        if not (np.all(np.isfinite(got)) and np.all(np.abs(got - want)[:dim] <= GRID_TOLERANCE * size)):",
      "        if False:",
      ("tests/test_survivors_files.py::test_a_moved_or_scaled_grid_is_refused_by_the_grid_check",),
      "the loaded field's origin/spacing check removed"),
    M("atomic-no-file-fsync", "hcvis/_files/atomic.py",
      "            yield fd, tmp\n            os.fsync(fd)",
      "            yield fd, tmp",
      ("tests/test_survivors_files.py::test_the_writer_fsyncs_the_file_and_its_folder",),
      "the atomic writer without the file's fsync"),
    M("atomic-no-folder-fsync", "hcvis/_files/atomic.py",
      "    _fsync_folder(os.path.dirname(target))",
      "    pass",
      ("tests/test_survivors_files.py::test_the_writer_fsyncs_the_file_and_its_folder",),
      "the atomic writer without the folder's fsync"),
    M("atomic-no-size-check", "hcvis/_files/atomic.py",
      "        if written != size:",
      "        if False:",
      ("tests/test_survivors_files.py::test_a_short_write_is_refused_and_keeps_the_old_file",),
      "the atomic writer without the written-size check"),
    # -- the estimate (known survivors, see the note of issue 19: kept so the count stays
    #    honest) and the VTK guard ------------------------------------------------------
    M("memory-halved", "hcvis/_engine/memory.py",
      "    peak = int(max(assembly, solving, writing))",
      "    peak = int(max(assembly, solving, writing)) // 2",
      ("tests/test_survivors.py::test_the_memory_estimate_is_not_below_the_measured_peak",
       "tests/test_3d_scale.py"),
      "the memory estimate halved (the estimate is 2-6x the measured peak: survives)"),
    M("amg-share-halved", "hcvis/_engine/memory.py",
      "PER_UNKNOWN_AMG = 200",
      "PER_UNKNOWN_AMG = 100",
      ("tests/test_3d_scale.py",),
      "the multigrid's share of the estimate halved (level 7 only: survives)"),
    M("vtkguard-block-bytes", "hcvis/_files/vtkguard.py",
      "    if expected >= 0 and raw != expected:",
      "    if False:",
      ("tests/test_survivors_files.py::test_a_block_whose_bytes_do_not_fit_its_array_is_refused_first",),
      "a VTK data block's byte count not checked against its array"),
    M("vtkguard-short-ascii", "hcvis/_files/vtkguard.py",
      "        if 2 * numbers > len(content) + 1:",
      "        if False:",
      ("tests/test_survivors_files.py::test_a_short_ascii_array_is_refused_first",),
      "a short ASCII array not refused before VTK reads it"),
]


def copy_project(dest: str) -> None:
    for name in ("hcvis", "tests", "scripts", "data"):
        src = os.path.join(ROOT, name)
        if os.path.isdir(src):
            shutil.copytree(src, os.path.join(dest, name), symlinks=True,
                            ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "image_cache"))
    for name in ("pyproject.toml", "conftest.py"):
        if os.path.exists(os.path.join(ROOT, name)):
            shutil.copy2(os.path.join(ROOT, name), dest)
    cache = os.path.join(ROOT, "tests", "image_cache")
    if os.path.isdir(cache):  # image comparisons read it: a link, never written here
        os.symlink(cache, os.path.join(dest, "tests", "image_cache"))


def run_mutant(copy: str, mutant: Mutant, timeout: float) -> tuple[str, float, str]:
    """('caught' | 'survived' | 'stale' | 'timeout', seconds, last line of pytest)."""
    path = os.path.join(copy, mutant.path)
    with open(path, encoding="utf-8") as fh:
        original = fh.read()
    if original.count(mutant.old) != 1:
        return "stale", 0.0, f"text found {original.count(mutant.old)} times in {mutant.path}"
    try:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(original.replace(mutant.old, mutant.new))
        env = dict(os.environ, PYTHONPATH=copy, PYTHONDONTWRITEBYTECODE="1")
        start = time.perf_counter()
        try:
            # the cache in the copy (pytest-pyvista needs the cache plugin: without it
            # pytest exits 1 after passing tests, which must not count as caught)
            done = subprocess.run(
                [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:randomly",
                 *mutant.tests],
                cwd=copy, env=env, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return "timeout", time.perf_counter() - start, ""
        seconds = time.perf_counter() - start
        lines = [line for line in done.stdout.splitlines() if line.strip()]
        last = lines[-1] if lines else done.stderr.strip()[-200:]
        if done.returncode == 0:
            return "survived", seconds, last
        if done.returncode == 1 and " failed" in last:  # pytest's summary: a test failed
            return "caught", seconds, last
        return f"error {done.returncode}", seconds, last  # collection errors and the like
    finally:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(original)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--list", action="store_true", help="list the mutants and stop")
    parser.add_argument("--only", help="comma-separated mutant names")
    parser.add_argument("--timeout", type=float, default=900, help="seconds per mutant")
    args = parser.parse_args(argv)
    chosen = MUTANTS
    if args.only:
        names = set(args.only.split(","))
        unknown = names - {m.name for m in MUTANTS}
        if unknown:
            print(f"mutants.py: unknown mutant(s): {', '.join(sorted(unknown))}", file=sys.stderr)
            return 2
        chosen = [m for m in MUTANTS if m.name in names]
    if args.list:
        for m in chosen:
            print(f"{m.name:30s} {m.path:32s} {m.why}")
        return 0
    results = []
    with tempfile.TemporaryDirectory(prefix="hcvis-mutants-") as copy:
        copy_project(copy)
        for m in chosen:
            outcome, seconds, last = run_mutant(copy, m, args.timeout)
            results.append((m, outcome))
            print(f"{outcome:9s} {m.name:30s} {seconds:6.1f} s  {last}", flush=True)
    caught = sum(outcome == "caught" for _, outcome in results)
    survived = [m.name for m, outcome in results if outcome != "caught"]
    print(f"\n{len(results)} planted, {caught} caught, {len(survived)} not caught"
          + (f": {', '.join(survived)}" if survived else ""))
    return 0 if not survived else 1


if __name__ == "__main__":
    sys.exit(main())
