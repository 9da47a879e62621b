"""Binding a 1,000,000-point mesh, and one 3D drag update of it: today's code against a
baseline revision of hcvis, measured in the same run.

Run:  python benchmarks/bench_bind.py                      (about 5 minutes on 2 cores)
      python benchmarks/bench_bind.py --quick              (one round)
      python benchmarks/bench_bind.py --baseline REV       (default f341007, the code
                                                             before issue 10)

The baseline is the ``hcvis`` package of git revision REV, extracted to a temporary
folder (``git archive``); each measurement runs in a child process that imports either
that copy or this checkout, in alternating rounds, so that the load of a shared machine
hits both alike. Medians over the rounds; CPU time (the child's, all threads) beside the
wall time.

Cases (targets of issue 10, item 5):

* ``2d``: the 64-vertex star cage of ``bench_deform.py`` at level 8, 1,000,000 random
  points inside it. Binding <= 3 s.
* ``3d``: a 162-vertex icosphere cage (``pyvista.Icosphere(nsub=2)``) at level 6, a
  1,000,000-vertex triangulated ellipsoid inside it reaching close to the cage.
  Binding <= 3 s; one drag update (``Model.move_vertex`` inside a drag, with a
  :class:`hcvis.scene.Scene` drawing the mesh off screen: the deformer's work and the
  scene's writing of the new points, no render) <= 30 ms.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

CHILD = textwrap.dedent(
    r"""
    import json, os, sys, time, warnings
    sys.path.insert(0, sys.argv[1])
    sys.path.insert(1, sys.argv[2])  # benchmarks/, for star_cage
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import numpy as np
    import pyvista as pv
    import hcvis
    assert hcvis.__file__.startswith(sys.argv[1]), hcvis.__file__
    case = sys.argv[3]
    out = {}
    if case == "2d":
        from bench_deform import points_inside, star_cage
        cage = hcvis.Cage(star_cage())
        field = hcvis.harmonic_field(cage, level=8)
        mesh = points_inside(cage, 1_000_000)
    else:
        ico = pv.Icosphere(nsub=2)
        cage = hcvis.Cage(np.asarray(ico.points), ico.regular_faces)
        field = hcvis.harmonic_field(cage, level=6)
        mesh = pv.ParametricEllipsoid(0.96, 0.7, 0.6, u_res=1000, v_res=1000)
        mesh = mesh.triangulate().clean()
    t0, c0 = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        deformer = hcvis.Deformer(field, mesh)
    out["bind_s"] = time.perf_counter() - t0
    out["bind_cpu_s"] = time.process_time() - c0
    out["n_points"] = int(deformer.n_points)
    out["outside"] = int(deformer.outside.size)
    if case == "3d":
        from hcvis.model import Model
        from hcvis.scene import Scene
        model = Model(cage, mesh, level=6)
        model.set_field(field)
        pl = pv.Plotter(off_screen=True, window_size=(800, 600))
        scene = Scene(pl, model)
        pl.show(auto_close=False, interactive=False)
        handle = 3
        start = cage.vertices[handle].copy()
        times, cpu = [], []
        model.begin_drag()
        for k in range(40):
            angle = np.pi * k / 40
            target = start + 0.05 * np.array([np.cos(angle) - 1, np.sin(angle), 0.0])
            t0, c0 = time.perf_counter(), time.process_time()
            model.move_vertex(handle, target)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        model.end_drag()
        out["drag_ms"] = 1e3 * float(np.median(times[5:]))
        out["drag_cpu_ms"] = 1e3 * float(np.median(cpu[5:]))
        pl.close()
    print("RESULT " + json.dumps(out))
    """
)


def _run(code_root: str, case: str) -> dict:
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, code_root, str(ROOT / "benchmarks"), case],
        capture_output=True,
        text=True,
        timeout=1800,
    )
    for line in proc.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[len("RESULT ") :])
    raise RuntimeError(f"child ({code_root}, {case}) failed:\n{proc.stderr[-3000:]}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="f341007", help="git revision of the baseline")
    parser.add_argument("--quick", action="store_true", help="one round instead of three")
    parser.add_argument("--cases", nargs="+", default=["2d", "3d"], choices=["2d", "3d"])
    args = parser.parse_args(argv)
    rounds = 1 if args.quick else 3
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", args.baseline, "hcvis"],
            capture_output=True,
            check=True,
        ).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        roots = {"baseline": tmp, "today": str(ROOT)}
        print(f"baseline: hcvis at {args.baseline}; today: {ROOT}; {rounds} round(s); "
              f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
        for case in args.cases:
            results: dict[str, list[dict]] = {"baseline": [], "today": []}
            for _ in range(rounds):
                for name in ("baseline", "today"):
                    results[name].append(_run(roots[name], case))
            med = {
                name: {key: float(np.median([r[key] for r in runs])) for key in runs[0]}
                for name, runs in results.items()
            }
            b, t = med["baseline"], med["today"]
            print(f"\n{case}: {int(t['n_points']):,} points ({int(t['outside'])} outside)")
            print(f"  {'':>14} {'baseline':>10} {'today':>10} {'ratio':>7} {'target':>8}")
            print(f"  {'bind s':>14} {b['bind_s']:>10.2f} {t['bind_s']:>10.2f} "
                  f"{b['bind_s'] / t['bind_s']:>6.1f}x {'<= 3':>8}")
            print(f"  {'bind cpu s':>14} {b['bind_cpu_s']:>10.2f} {t['bind_cpu_s']:>10.2f} "
                  f"{b['bind_cpu_s'] / t['bind_cpu_s']:>6.1f}x")
            if "drag_ms" in t:
                print(f"  {'drag ms':>14} {b['drag_ms']:>10.1f} {t['drag_ms']:>10.1f} "
                      f"{b['drag_ms'] / t['drag_ms']:>6.1f}x {'<= 30':>8}")
                print(f"  {'drag cpu ms':>14} {b['drag_cpu_ms']:>10.1f} {t['drag_cpu_ms']:>10.1f} "
                      f"{b['drag_cpu_ms'] / t['drag_cpu_ms']:>6.1f}x")
        print(f"\nload average at the end {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
