""".vtkhdf field files edited with h5py (issue #24 item 7).

Before: HDF5 external storage was followed (a field read /etc/passwd as its coordinates,
and deform exited 0), external links too, a soft-link loop ended in a traceback, junk,
infinite or 1e300 coordinates passed info and deform (only NaN was checked), a 2D file
given cage_faces raised LinAlgError, and a moved origin was reported as "the grid (69,
66, 1) ... (expected (69, 66, 1))". Each case runs through the real command line
(``hcvis deform --field`` and ``hcvis info``) and must end in one line, exit status 2,
no output written, and say what is wrong.
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

import hcvis
from test_hostile_files import _clean, _run

h5py = pytest.importorskip("h5py")

TRIANGLE = "0, 0\n2, 0\n0.5, 1.5\n"


def _edited(base, path, edit) -> str:
    shutil.copy(base, path)
    with h5py.File(path, "r+") as fh:
        edit(fh)
    return str(path)


def _set_inside(value):
    def edit(fh):
        coords = fh["VTKHDF/PointData/coordinates"]
        inside = fh["VTKHDF/PointData/label"][...] != 0
        data = coords[...]
        if value == "junk":
            data[inside] = np.random.default_rng(24).random(data[inside].shape)
        else:
            rows = data[inside]
            rows[len(rows) // 2, 0] = value
            data[inside] = rows
        coords[...] = data
    return edit


def _external_storage(fh):
    coords = fh["VTKHDF/PointData/coordinates"]
    shape, dtype = coords.shape, coords.dtype
    del fh["VTKHDF/PointData/coordinates"]
    fh["VTKHDF/PointData"].create_dataset(
        "coordinates", shape=shape, dtype=dtype, external=[("/etc/passwd", 0, h5py.h5f.UNLIMITED)])


def _soft_link_loop(fh):
    del fh["VTKHDF/PointData/coordinates"]
    fh["VTKHDF/PointData/coordinates"] = h5py.SoftLink("/VTKHDF/PointData/loop")
    fh["VTKHDF/PointData/loop"] = h5py.SoftLink("/VTKHDF/PointData/coordinates")


def _moved_origin(fh):
    fh["VTKHDF"].attrs["Origin"] = fh["VTKHDF"].attrs["Origin"] + np.array([0.25, 0, 0])


def test_edited_vtkhdf_fields_are_refused_with_what_is_wrong(tmp_path):
    (tmp_path / "tri.csv").write_text(TRIANGLE)
    (tmp_path / "pts.csv").write_text("0.4, 0.3\n0.6, 0.5\n")
    base = tmp_path / "field.vtkhdf"
    hcvis.harmonic_field(hcvis.Cage(np.array([[0, 0], [2, 0], [0.5, 1.5]])), level=5).save(base)
    other = tmp_path / "other.vtkhdf"
    shutil.copy(base, other)

    def external_link(fh):
        del fh["VTKHDF/PointData/coordinates"]
        fh["VTKHDF/PointData/coordinates"] = h5py.ExternalLink(str(other), "VTKHDF/PointData/coordinates")

    def cage_faces(fh):
        fh["VTKHDF/FieldData"].create_dataset("cage_faces", data=np.array([[0, 1, 2]], np.int64))

    edits = {
        "external storage (/etc/passwd)": (_external_storage, "external file"),
        "external link": (external_link, "external link"),
        "soft-link loop": (_soft_link_loop, "soft link"),
        "junk coordinates": (_set_inside("junk"), "partition of unity"),
        "an infinite coordinate": (_set_inside(np.inf), "infinite"),
        "a coordinate of 1e300": (_set_inside(1e300), "the values were changed"),
        "a 2D file with cage_faces": (cage_faces, "cage_faces"),
        "a moved origin": (_moved_origin, "the grid's origin is"),
    }
    cases = []
    for k, (name, (edit, _)) in enumerate(edits.items()):
        field = _edited(base, tmp_path / f"edited{k}.vtkhdf", edit)
        out = str(tmp_path / f"out{k}.csv")
        cases.append({"name": name, "output": out, "argv": [
            "deform", str(tmp_path / "tri.csv"), str(tmp_path / "pts.csv"),
            "--moved", str(tmp_path / "tri.csv"), "--field", field, "-o", out]})
        cases.append({"name": name + " (info)", "output": None, "argv": ["info", field]})
    out = str(tmp_path / "good.csv")
    cases.append({"name": "the unedited file", "output": out, "argv": [
        "deform", str(tmp_path / "tri.csv"), str(tmp_path / "pts.csv"), "--moved",
        str(tmp_path / "tri.csv"), "--field", str(base), "-o", out]})
    results = {r["name"]: r for r in _run(tmp_path, cases)}
    assert results["the unedited file"]["status"] == 0, results["the unedited file"]["stderr"]
    for name, (_, words) in edits.items():
        for case in (name, name + " (info)"):
            r = results[case]
            assert r["status"] == 2 and _clean(r), (case, r["status"], r["stderr"][-500:])
            assert words in r["stderr"], (case, r["stderr"])
    said = results["a moved origin"]["stderr"]
    assert "the grid's origin is" in said and "nodes" not in said, said
