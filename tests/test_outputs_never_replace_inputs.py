"""Data loss and option values found by the hostile-input trial of issue #24 (item 7).

* ``hcvis cage MESH -o MESH`` replaced the mesh with its cage and exited 0, also when
  the output was a symbolic or a hard link to the mesh (deform and compute refused it).
* ``hcvis demo`` on a nearly full disk replaced the old ``.vti``, then failed on the
  ``.png`` and said nothing was written: now both files are written, or neither.
* ``compute --memory inf``, ``--scheduler ucx://...`` and ``tls://...`` ended in
  tracebacks.

Everything runs through the real command line (``python -m hcvis`` in a subprocess).
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"


def _one_line_error(done, *, words: str = "") -> None:
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert words in lines[0], done.stderr


@pytest.mark.parametrize("how", ["the same path", "a symbolic link", "a hard link"])
def test_cage_refuses_to_write_over_its_mesh(hcvis_process, tmp_path, how):
    mesh = tmp_path / "mesh.vtp"
    shutil.copy(DATA / "figure_mesh.vtp", mesh)
    before = mesh.read_bytes()
    output = {"the same path": mesh, "a symbolic link": tmp_path / "link.vtp",
              "a hard link": tmp_path / "hard.vtp"}[how]
    if how == "a symbolic link":
        os.symlink(mesh, output)
    elif how == "a hard link":
        os.link(mesh, output)
    done = hcvis_process("cage", mesh, "-o", output, "--vertices", "20", display=False)
    _one_line_error(done, words="is the input MESH")
    assert mesh.read_bytes() == before


# -- the demo on a nearly full disk ----------------------------------------------------------
@pytest.fixture
def small_disk(tmp_path):
    """A 1 MB tmpfs (``mount -t tmpfs -o size=1m``, see TESTING.md)."""
    if os.geteuid() != 0 or not shutil.which("mount"):
        pytest.skip("mounting a tmpfs needs root (disk-full cases)")
    where = tmp_path / "disk"
    where.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(where)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


def _leave_free(folder: Path, free: int) -> None:
    with open(folder / "fill", "wb") as fh:
        fh.write(b"\0" * max(0, os.statvfs(folder).f_bavail * os.statvfs(folder).f_frsize - free))


def test_the_demo_on_a_nearly_full_disk_writes_both_files_or_neither(hcvis_process, small_disk):
    """At level 4 the field is about 22 KB and the picture about 110 KB: with 64 KB free
    the field fits and the picture does not."""
    old_field, old_picture = b"the previous field\n", b"the previous picture\n"
    (small_disk / "hcvis-demo.vti").write_bytes(old_field)
    (small_disk / "hcvis-demo.png").write_bytes(old_picture)
    _leave_free(small_disk, 64 * 1024)
    done = hcvis_process("demo", "--no-window", "--level", "4", "-o", small_disk, display=False)
    _one_line_error(done, words="hcvis-demo.png")
    assert (small_disk / "hcvis-demo.vti").read_bytes() == old_field
    assert (small_disk / "hcvis-demo.png").read_bytes() == old_picture
    assert [n for n in os.listdir(small_disk) if n.startswith(".hcvis-")] == []
    os.unlink(small_disk / "fill")
    done = hcvis_process("demo", "--no-window", "--level", "4", "-o", small_disk, display=False)
    assert done.returncode == 0, done.stderr
    assert (small_disk / "hcvis-demo.png").read_bytes()[:4] == b"\x89PNG"
    assert (small_disk / "hcvis-demo.vti").read_bytes() != old_field


# -- option values ---------------------------------------------------------------------------
@pytest.mark.parametrize("option", [
    ("--memory", "inf", "finite"),
    ("--scheduler", "ucx://127.0.0.1:1", "cannot connect"),
    ("--scheduler", "tls://127.0.0.1:1", "cannot connect"),
], ids=["memory inf", "scheduler ucx", "scheduler tls"])
def test_option_values_that_raised_end_in_one_line(hcvis_process, tmp_path, option):
    name, value, words = option
    if name == "--scheduler":
        pytest.importorskip("distributed", reason="--scheduler needs the dask extra")
    out = tmp_path / "f.vti"
    done = hcvis_process("compute", DATA / "3d" / "character_cage.obj", "--level", "3",
                         name, value, "-o", out, display=False, timeout=120)
    _one_line_error(done, words=words)
    assert not out.exists()


@pytest.mark.parametrize("mesh, offset, words", [
    ("3d/limbs_character.obj", "1e-300", "smaller than a cell"),
    ("figure_mesh.vtp", "1e-300", "smaller than a cell"),
    ("3d/limbs_character.obj", "1e308", "larger than the mesh's diagonal"),
], ids=["3D 1e-300", "2D 1e-300", "3D 1e308"])
def test_cage_offsets_the_voxel_grid_cannot_hold_are_refused_at_once(hcvis_process, tmp_path,
                                                                    mesh, offset, words):
    """--offset 1e-300 ran for minutes (and SIGTERM waited for VTK), 1e308 in 3D raised
    'negative dimensions are not allowed' (#24): both are refused before any voxel work,
    naming an offset that fits."""
    out = tmp_path / ("cage.obj" if mesh.endswith(".obj") else "cage.csv")
    done = hcvis_process("cage", DATA / mesh, "-o", out, "--offset", offset, display=False,
                         timeout=120)
    _one_line_error(done, words=words)
    assert "use --offset" in done.stderr and not out.exists()
