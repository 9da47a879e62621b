"""Fuzz suite, writing side (issue #11 items 1-4): every write either succeeds whole or
fails with one clean line (exit status 2, the user's path named, no traceback), the
previous output byte for byte intact and no temporary file left.

Cases are generated in code: every output format the commands write x free space on a
small file system (a 300 KB tmpfs, as root; skipped with the reason elsewhere), SIGTERM
and SIGINT in the middle of a write, output names of 238-256 characters, read-only and
non-file targets, and outputs that are one of the inputs (same path, another spelling,
a symbolic or a hard link).
"""

from __future__ import annotations

import os
import shutil
import signal
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from hcvis._files import atomic as _atomic
from hcvis.cli import main

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "data"
CAGE = str(DATA / "simple_cage.csv")
MESH = str(DATA / "simple_mesh.vtp")
MOVED = str(DATA / "simple_moved.csv")

#: (output extension, command line writing it); OUT is replaced by the output path.
WRITERS = {
    ".vti": ["compute", CAGE, "--level", "4", "-o", "OUT"],
    ".vtp": ["deform", CAGE, MESH, "--moved", MOVED, "--level", "4", "-o", "OUT"],
    ".vtk": ["deform", CAGE, MESH, "--moved", MOVED, "--level", "4", "-o", "OUT"],
    ".ply": ["deform", CAGE, MESH, "--moved", MOVED, "--level", "4", "-o", "OUT"],
    ".stl": ["deform", CAGE, MESH, "--moved", MOVED, "--level", "4", "-o", "OUT"],
    ".obj": ["deform", CAGE, MESH, "--moved", MOVED, "--level", "4", "-o", "OUT"],
    ".csv": ["deform", CAGE, str(DATA / "simple_outline.csv"), "--moved", MOVED,
             "--level", "4", "-o", "OUT"],
    ".json": ["deform", CAGE, str(DATA / "simple_outline.csv"), "--moved", MOVED,
              "--level", "4", "-o", "OUT"],
    ".png": ["render", str(DATA / "simple.json"), "--level", "4", "--size", "160x120",
             "-o", "OUT"],
}
PREVIOUS = b"previous output, which must survive\n" * 3


def _argv(ext: str, out: str) -> list[str]:
    return [out if a == "OUT" else a for a in WRITERS[ext]]


def _temp_files(folder) -> list[str]:
    return [n for n in os.listdir(folder) if n.startswith(".hcvis-") or ".tmp" in n]


def _assert_clean_error(status: int, err: str, *, names: str | None = None) -> None:
    lines = err.strip().splitlines()
    assert status == 2, err
    assert len(lines) == 1, err
    assert "Traceback" not in err and lines[0].startswith("hcvis "), err
    if names is not None:
        assert names in lines[0], err
    assert ".hcvis-" not in err, f"the temporary file is named: {err}"


# -- a small file system ----------------------------------------------------------------
@pytest.fixture(scope="module")
def small_fs(tmp_path_factory):
    """A 300 KB tmpfs (``mount -t tmpfs -o size=300k``, see TESTING.md)."""
    if os.geteuid() != 0 or not shutil.which("mount"):
        pytest.skip("mounting a tmpfs needs root (disk-full cases)")
    where = tmp_path_factory.mktemp("small_fs")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=300k", "tmpfs", str(where)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


def _fill(folder: Path, free: int) -> None:
    """Leave about ``free`` bytes free on ``folder``'s file system."""
    for name in os.listdir(folder):
        os.unlink(folder / name)
    (folder / "previous").write_bytes(PREVIOUS)
    avail = os.statvfs(folder).f_bavail * os.statvfs(folder).f_frsize
    with open(folder / "fill", "wb") as fh:
        fh.write(b"\0" * max(0, avail - free))
    # tmpfs counts whole pages: top up with small files until at most `free` is left
    while os.statvfs(folder).f_bavail * os.statvfs(folder).f_frsize > free:
        try:
            with open(folder / f"fill{len(os.listdir(folder))}", "wb") as fh:
                fh.write(b"\0" * 4096)
        except OSError:
            break


FREE_SPACE = (0, 4096, 8192, 65536)


@pytest.mark.parametrize("ext", list(WRITERS), ids=[e[1:] for e in WRITERS])
def test_full_disk_never_leaves_a_truncated_file(run_cli, small_fs, ext):
    """With 0, 4, 8 and 64 KB free: a whole file, or a clean error and the old file."""
    for free in FREE_SPACE:
        _full_disk_case(run_cli, small_fs, ext, free)


def _full_disk_case(run_cli, small_fs, ext, free):
    _fill(small_fs, free)
    out = small_fs / f"out{ext}"
    os.rename(small_fs / "previous", out)
    status, _, err = run_cli(*_argv(ext, str(out)))
    assert _temp_files(small_fs) == []
    if status == 0:  # it fitted: the file must be whole and readable
        assert out.read_bytes() != PREVIOUS
        _check_readable(out)
    else:
        _assert_clean_error(status, err, names=str(out))
        assert "No space left on device" in err
        assert out.read_bytes() == PREVIOUS


def _check_readable(path: Path) -> None:
    ext = path.suffix
    if ext == ".png":
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        from PIL import Image

        with Image.open(path) as image:
            image.load()
    elif ext in (".csv", ".json"):
        from hcvis.io import read_points

        assert len(read_points(str(path))) > 3
    elif ext == ".vti":
        from hcvis import CoordinateField

        CoordinateField.load(str(path))
    else:
        from hcvis.io import read_mesh

        assert read_mesh(str(path)).n_points > 0


def test_deform_vtp_with_4_kb_free_in_a_subprocess(small_fs):
    """The issue's crash (a segfault, a temp file left): a real process, a clean line."""
    _fill(small_fs, 4096)
    out = small_fs / "x.vtp"
    os.rename(small_fs / "previous", out)
    done = subprocess.run([sys.executable, "-m", "hcvis", *_argv(".vtp", str(out))],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    _assert_clean_error(done.returncode, done.stderr, names=str(out))
    assert out.read_bytes() == PREVIOUS and _temp_files(small_fs) == []


def test_full_disk_in_the_library_raises_oserror_naming_the_path(small_fs):
    import hcvis

    _fill(small_fs, 0)
    field = hcvis.harmonic_field(hcvis.Cage([[0, 0], [1, 0], [1, 1], [0, 1]]), level=4)
    out = small_fs / "f.vti"
    with pytest.raises(OSError) as info:
        field.save(out)
    assert info.value.filename == str(out) and "No space" in str(info.value)
    assert not out.exists() and _temp_files(small_fs) == []


# -- signals in the middle of a write -----------------------------------------------------
_SIGNAL_DRIVER = textwrap.dedent("""
    # One process runs every case: hcvis.cli.main with the signal sent (by the OS, as
    # from `kill`) after half of the file's bytes are written; prints one JSON line a case.
    import contextlib, io, json, os, signal, sys
    import hcvis._files.atomic as atomic
    from hcvis.cli import main

    real_write_all = atomic._write_all
    pending = []

    def write_then_signal(fd, data):
        view = memoryview(data).cast("B")
        half = max(1, len(view) // 2)
        real_write_all(fd, view[:half])
        if pending:
            os.kill(os.getpid(), getattr(signal, pending.pop()))
        return half + real_write_all(fd, view[half:])

    atomic._write_all = write_then_signal
    for line in sys.stdin:
        case = json.loads(line)
        pending[:] = [case["signal"]]
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            try:
                status = main(case["argv"])
            except BaseException as exc:  # must not happen: reported as a failure
                status = f"escaped: {type(exc).__name__}"
        print(json.dumps({"id": case["id"], "status": status, "stderr": err.getvalue(),
                          "signal_sent": not pending}), flush=True)
""")

SIGNAL_CASES = [(ext, sig) for ext in (".vti", ".vtp", ".csv", ".png")
                for sig in ("SIGTERM", "SIGINT", "SIGHUP")]


@pytest.fixture(scope="module")
def signal_results(tmp_path_factory):
    """Run every signal case in one subprocess: {case id: (folder, result)}."""
    import json

    cases, folders = [], {}
    for ext, sig in SIGNAL_CASES:
        case_id = f"{ext[1:]}-{sig}"
        folder = tmp_path_factory.mktemp(f"signal-{case_id}")
        out = folder / f"out{ext}"
        out.write_bytes(PREVIOUS)
        folders[case_id] = folder
        cases.append(json.dumps({"id": case_id, "signal": sig, "argv": _argv(ext, str(out))}))
    done = subprocess.run([sys.executable, "-c", _SIGNAL_DRIVER], input="\n".join(cases),
                          capture_output=True, text=True, timeout=600, cwd=ROOT)
    results = {r["id"]: r for r in map(json.loads, done.stdout.splitlines())}
    assert done.returncode == 0 and len(results) == len(cases), done.stderr[-2000:]
    return {case_id: (folders[case_id], results[case_id]) for case_id in results}


@pytest.mark.parametrize(("ext", "sig"), SIGNAL_CASES,
                         ids=[f"{e[1:]}-{s}" for e, s in SIGNAL_CASES])
def test_a_signal_mid_write_leaves_no_temp_file_and_the_old_file(signal_results, ext, sig):
    folder, result = signal_results[f"{ext[1:]}-{sig}"]
    assert result["signal_sent"], "the write never started"
    number = getattr(signal, sig)
    assert result["status"] == (130 if sig == "SIGINT" else 128 + number), result
    err = result["stderr"]
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert (folder / f"out{ext}").read_bytes() == PREVIOUS
    assert _temp_files(folder) == []


def test_sigterm_from_outside_during_a_long_run_leaves_nothing(tmp_path):
    """A real `kill -TERM` while a level-9 field is computed and written."""
    import time

    out = tmp_path / "big.vti"
    out.write_bytes(PREVIOUS)
    # the signal must come after start-up (imports), when the command's handler is in
    # place: a fixed 3 s was shorter than start-up on a loaded machine (exit -15). Start-up
    # measured here, on this machine, now; then one second into the work.
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "hcvis", "compute", "--help"], capture_output=True,
                   cwd=ROOT, check=True)
    startup = time.perf_counter() - t
    proc = subprocess.Popen(
        [sys.executable, "-m", "hcvis", "compute", str(DATA / "figure_cage.csv"),
         "--level", "9", "-o", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
    )
    time.sleep(startup + 1.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    if proc.returncode == 0:  # finished before the signal: a whole field
        from hcvis import CoordinateField

        assert CoordinateField.load(str(out)).level == 9
    else:
        assert proc.returncode == 128 + signal.SIGTERM, err
        assert "Traceback" not in err
        if out.read_bytes() != PREVIOUS:
            # the signal came after the rename (while the command summed up): the new
            # file is whole, never half of one (seen once in CI's run at 02:29)
            from hcvis import CoordinateField

            assert CoordinateField.load(str(out)).level == 9
    assert _temp_files(tmp_path) == []


# -- long names ---------------------------------------------------------------------------
LONG_NAMES = (238, 250, 255)


@pytest.mark.parametrize("ext", [".vti", ".vtp", ".ply", ".csv", ".png"])
def test_output_names_up_to_255_characters_work(run_cli, tmp_path, ext):
    for length in LONG_NAMES:
        out = tmp_path / ("n" * (length - len(ext)) + ext)
        assert len(out.name) == length
        out.write_bytes(PREVIOUS)
        status, _, err = run_cli(*_argv(ext, str(out)))
        assert status == 0, (length, err)
        _check_readable(out)
        assert _temp_files(tmp_path) == []


@pytest.mark.parametrize("ext", [".vti", ".csv"])
def test_a_name_over_the_limit_is_one_clean_line(run_cli, tmp_path, ext):
    out = tmp_path / ("n" * (256 - len(ext)) + ext)
    status, _, err = run_cli(*_argv(ext, str(out)))
    _assert_clean_error(status, err)
    assert "name too long" in err.lower() and _temp_files(tmp_path) == []


# -- targets that must not be replaced ------------------------------------------------------
READ_ONLY_MODES = (0o444, 0o400, 0o555)


@pytest.mark.parametrize("ext", [".vti", ".vtp", ".csv", ".png"])
def test_a_read_only_target_is_refused_not_replaced(run_cli, tmp_path, ext):
    for mode in READ_ONLY_MODES:
        out = tmp_path / f"out{mode:o}{ext}"
        out.write_bytes(PREVIOUS)
        out.chmod(mode)
        status, _, err = run_cli(*_argv(ext, str(out)))
        _assert_clean_error(status, err, names=str(out))
        assert "read-only" in err
        assert out.read_bytes() == PREVIOUS and stat.S_IMODE(out.stat().st_mode) == mode
        assert _temp_files(tmp_path) == []


def _special_target(tmp_path: Path, kind: str) -> Path:
    if kind == "folder":
        target = tmp_path / "out.vti"
        target.mkdir()
    elif kind == "fifo":
        target = tmp_path / "out.vti"
        os.mkfifo(target)
    elif kind == "missing folder":
        target = tmp_path / "no" / "such" / "out.vti"
    else:  # a folder we may not write in (root may: only checked for other users)
        folder = tmp_path / "locked"
        folder.mkdir()
        folder.chmod(0o555)
        target = folder / "out.vti"
    return target


@pytest.mark.parametrize("kind", ["folder", "fifo", "missing folder", "locked folder"])
def test_targets_that_are_not_files_are_refused(run_cli, tmp_path, kind):
    target = _special_target(tmp_path, kind)
    status, _, err = run_cli(*_argv(".vti", str(target)))
    if kind == "locked folder" and os.geteuid() == 0:
        assert status == 0  # root writes anywhere: still atomic, still whole
        _check_readable(target)
    else:
        _assert_clean_error(status, err, names=str(target))
    assert kind != "fifo" or stat.S_ISFIFO(target.stat().st_mode)


def test_an_existing_file_keeps_its_mode_and_a_symlink_stays_a_link(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old\n")
    real.chmod(0o640)
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    _atomic.atomic_write_text(link, "new\n")
    assert link.is_symlink() and real.read_text() == "new\n"
    assert stat.S_IMODE(real.stat().st_mode) == 0o640


# -- outputs that are inputs ----------------------------------------------------------------
def _input_copies(tmp_path: Path) -> dict[str, Path]:
    copies = {}
    for role, source in (("CAGE", CAGE), ("MESH", MESH), ("--moved", MOVED)):
        copies[role] = tmp_path / f"{role.strip('-')}{Path(source).suffix}"
        shutil.copy(source, copies[role])
    return copies


SPELLINGS = ("same", "dotted", "symlink", "hardlink")


@pytest.mark.parametrize("role", ["CAGE", "MESH", "--moved", "--field"])
def test_an_input_is_never_overwritten(run_cli, tmp_path, role):
    """The output is the input by its own path, another spelling, a symlink, a hard link."""
    for spelling in SPELLINGS:
        folder = tmp_path / spelling
        folder.mkdir()
        _overwrite_case(run_cli, folder, role, spelling)


def _overwrite_case(run_cli, tmp_path, role, spelling):
    files = _input_copies(tmp_path)
    argv_field = []
    if role == "--field":
        files["--field"] = tmp_path / "field.vti"
        assert main(["compute", str(files["CAGE"]), "--level", "4", "-q",
                     "-o", str(files["--field"])]) == 0
        argv_field = ["--field", str(files["--field"])]
    victim = files[role]
    if spelling == "same":
        out = str(victim)
    elif spelling == "dotted":
        out = str(victim.parent / "." / ".." / victim.parent.name / victim.name)
    elif spelling == "symlink":
        out = str(tmp_path / f"alias{victim.suffix}")
        os.symlink(victim, out)
    else:
        out = str(tmp_path / f"alias{victim.suffix}")
        os.link(victim, out)
    before = victim.read_bytes()
    argv = ["deform", str(files["CAGE"]), str(files["MESH"]), "--moved", str(files["--moved"]),
            *(argv_field or ["--level", "4"]), "-o", out]
    status, _, err = run_cli(*argv)
    _assert_clean_error(status, err, names=out)
    assert "input" in err and victim.read_bytes() == before


def test_check_writable_names_the_users_path():
    with pytest.raises(FileNotFoundError) as info:
        _atomic.atomic_write_bytes("/nonexistent-folder-hcvis/x.csv", b"x")
    assert info.value.filename == "/nonexistent-folder-hcvis/x.csv"


def test_atomic_vtk_output_is_byte_identical_to_pyvista_save(tmp_path):
    import pyvista as pv

    sphere = pv.Sphere(theta_resolution=8, phi_resolution=8)
    image = pv.ImageData(dimensions=(4, 5, 1))
    image.point_data["a"] = np.arange(20.0)
    for dataset, ext in ((sphere, ".vtp"), (sphere, ".ply"), (sphere, ".stl"),
                         (sphere, ".obj"), (sphere, ".vtk"), (image, ".vti"), (image, ".vtk")):
        by_pyvista, by_us = tmp_path / f"a{ext}", tmp_path / f"b{ext}"
        dataset.save(by_pyvista)
        _atomic.atomic_write_vtk(dataset, by_us)
        assert by_us.read_bytes() == by_pyvista.read_bytes(), ext
    assert _temp_files(tmp_path) == []
