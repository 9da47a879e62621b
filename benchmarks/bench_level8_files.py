#!/usr/bin/env python
"""The commands a user runs on a level-8 ``.vtkhdf`` field, timed, with their peak memory.

    python benchmarks/bench_level8_files.py [--workdir DIR] [--level 8] [--repeat 3]

Makes, in ``--workdir``: the 110-vertex character-like cage of ``bench_3d.character_cage``
(``cage.obj``), a character mesh inside it (the same capsules' surface 0.03 inside the
cage's, ``mesh.ply``), a posed cage (the right arm, every vertex with x > 0.35, turned
30 degrees up about the shoulder, ``posed.obj``). Then runs, each as its own process
(``python -m hcvis ...``, wall time and the process's peak resident memory from
``wait4``), the compute once and the others ``--repeat`` times (medians):

    hcvis compute cage.obj --level 8 -o f.vtkhdf
    hcvis info f.vtkhdf
    hcvis render f.vtkhdf --mesh mesh.ply --moved posed.obj --up z --vertex K -o render.png
    hcvis deform cage.obj mesh.ply --moved posed.obj --field f.vtkhdf -o posed.ply
    hcvis gui f.vtkhdf mesh.ply --screenshot window.png     (needs a display)
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(1, os.path.join(HERE, ".."))


def make_files(workdir: str) -> dict:
    import numpy as np
    import pyvista as pv

    import bench_3d

    cage = bench_3d.character_cage()
    cage_path = os.path.join(workdir, "cage.obj")
    pv.PolyData.from_regular_faces(np.asarray(cage.vertices), np.asarray(cage.faces)).save(cage_path)
    parts = [
        ((0, 0, -0.05), (0, 0, 0.55), 0.24), ((0, 0, 0.78), (0, 0, 0.86), 0.15),
        ((-0.2, 0, 0.5), (-0.85, 0.1, 0.3), 0.075), ((0.2, 0, 0.5), (0.8, -0.35, 0.45), 0.075),
        ((-0.12, 0, -0.1), (-0.3, 0.3, -1.0), 0.09), ((0.12, 0, -0.1), (0.25, -0.25, -1.0), 0.09),
    ]
    lower, upper = np.array([-1.1, -0.6, -1.2]), np.array([1.05, 0.55, 1.1])
    image = pv.ImageData(dimensions=(110, 60, 115), origin=lower, spacing=(upper - lower) / [109, 59, 114])
    points = np.asarray(image.points)
    image.point_data["d"] = np.min([bench_3d._capsule_distance(points, *p) for p in parts], axis=0)
    mesh = image.contour([-0.03], scalars="d").triangulate().clean()
    mesh = pv.PolyData(np.asarray(mesh.points), mesh.faces)
    mesh_path = os.path.join(workdir, "mesh.ply")
    mesh.save(mesh_path)
    # posed: the right arm (x > 0.35) turned 30 degrees up about the shoulder, y axis
    v = np.asarray(cage.vertices, dtype=float).copy()
    shoulder = np.array([0.2, 0.0, 0.5])
    arm = v[:, 0] > 0.35
    a = np.radians(30)
    rot = np.array([[np.cos(a), 0, -np.sin(a)], [0, 1, 0], [np.sin(a), 0, np.cos(a)]])
    v[arm] = (v[arm] - shoulder) @ rot.T + shoulder
    posed_path = os.path.join(workdir, "posed.obj")
    pv.PolyData.from_regular_faces(v, np.asarray(cage.faces)).save(posed_path)
    # the vertex shown: the cage vertex farthest along the raised arm
    vertex = int(np.argmax(np.where(arm, np.asarray(cage.vertices)[:, 0], -np.inf)))
    return {"cage": cage_path, "mesh": mesh_path, "posed": posed_path, "vertex": vertex,
            "n_vertices": cage.n_vertices, "mesh_points": mesh.n_points}


def timed(command: list[str], env: dict | None = None) -> dict:
    """Run ``command``; wall seconds, peak resident GB (wait4), exit status, last line."""
    start = time.perf_counter()
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            env=env, text=True)
    output = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    seconds = time.perf_counter() - start
    lines = [line for line in output.splitlines() if line.strip()]
    return {"seconds": seconds, "peak_gb": usage.ru_maxrss * 1024 / 1e9,
            "cpu": usage.ru_utime + usage.ru_stime, "status": proc.returncode,
            "last": lines[-1] if lines else ""}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workdir", default=None)
    parser.add_argument("--level", type=int, default=8)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-window", action="store_true")
    args = parser.parse_args(argv)
    workdir = args.workdir or tempfile.mkdtemp(prefix="hcvis-level8-")
    os.makedirs(workdir, exist_ok=True)
    env = dict(os.environ, PYTHONPATH=os.path.join(HERE, ".."))
    env.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    files = make_files(workdir)
    field = os.path.join(workdir, "f.vtkhdf")
    py = [sys.executable, "-m", "hcvis"]
    print(f"level-{args.level} files, {time.strftime('%Y-%m-%d %H:%M')}, load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; workdir {workdir}")
    print(f"cage {files['n_vertices']} vertices, mesh {files['mesh_points']:,} points, "
          f"vertex {files['vertex']} shown")
    commands = [
        ("compute", py + ["compute", files["cage"], "--level", str(args.level), "-o", field], 1),
        ("info", py + ["info", field], args.repeat),
        ("render", py + ["render", field, "--mesh", files["mesh"], "--moved", files["posed"],
                         "--up", "z", "--vertex", str(files["vertex"]), "-o",
                         os.path.join(workdir, "render.png")], args.repeat),
        ("deform", py + ["deform", files["cage"], files["mesh"], "--moved", files["posed"],
                         "--field", field, "-o", os.path.join(workdir, "posed.ply")], args.repeat),
    ]
    if not args.no_window:
        window_env = dict(env, QT_QPA_PLATFORM="xcb", VTK_DEFAULT_OPENGL_WINDOW="vtkXOpenGLRenderWindow")
        commands.append(("window", py + ["gui", field, files["mesh"], "--screenshot",
                                         os.path.join(workdir, "window.png")], args.repeat))
    print("| command | time (median) | CPU | peak memory | exit | last line |")
    print("|---|---|---|---|---|---|")
    for name, command, repeat in commands:
        run_env = window_env if name == "window" else env
        runs = [timed(command, run_env) for _ in range(repeat)]
        med = lambda key: statistics.median(r[key] for r in runs)  # noqa: E731
        times = ", ".join(f"{r['seconds']:.1f}" for r in runs)
        print(f"| {name} | {med('seconds'):.1f} s ({times}) | {med('cpu'):.1f} s | "
              f"{max(r['peak_gb'] for r in runs):.2f} GB | "
              f"{','.join(str(r['status']) for r in runs)} | {runs[-1]['last'][:150]} |",
              flush=True)
        if name == "compute":
            print(f"|  file | {os.path.getsize(field) / 1e9:.2f} GB | | | | |")
    print(f"(load average {os.getloadavg()[0]:.1f} at the end)")
    print("command lines:")
    for name, command, _ in commands:
        print(" ", " ".join(os.path.relpath(c, workdir) if c.startswith(workdir) else c
                            for c in command[1:]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
