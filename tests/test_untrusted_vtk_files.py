"""Crafted VTK files that crashed, hung or fooled VTK's readers (issue #24 item 7).

VTK's XML and legacy readers died (SIGSEGV, std::bad_alloc) on polyhedron cells, XML
nested 200,000 deep, huge offsets, ``<Array type="String">`` and legacy binary counts
that lie, whatever the header checks before them caught. Now VTK reads untrusted bytes
only in a child process with resource limits (hcvis/_files/vtk_child.py): each case,
run through the real command line, ends in one line and exit status 2, and no output.
All cases run in one runner process (tests/hostile_runner.py): a crash there fails the
test with the case's name instead of killing pytest.
"""

from __future__ import annotations

import numpy as np
import pyvista as pv

from test_hostile_files import _clean, _mutants, _run


def xml_ug(types, conn, offsets, extra_cells="", n_points=4):
    pts = " ".join(["0 0 0", "1 0 0", "0 1 0", "0 0 1"][:n_points])
    return f"""<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <UnstructuredGrid>
    <Piece NumberOfPoints="{n_points}" NumberOfCells="{len(types)}">
      <Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">{pts}</DataArray></Points>
      <Cells>
        <DataArray type="Int64" Name="connectivity" format="ascii">{' '.join(map(str, conn))}</DataArray>
        <DataArray type="Int64" Name="offsets" format="ascii">{' '.join(map(str, offsets))}</DataArray>
        <DataArray type="UInt8" Name="types" format="ascii">{' '.join(map(str, types))}</DataArray>
        {extra_cells}
      </Cells>
    </Piece>
  </UnstructuredGrid>
</VTKFile>
""".encode()


def crafted() -> dict[str, bytes]:
    """name -> the bytes of a crafted file (the name ends in its extension)."""
    c = {}
    c["xml polyhedron, no faces.vtu"] = xml_ug([42], [0, 1, 2, 3], [4])
    c["xml polyhedron, crafted faces.vtu"] = xml_ug([42], [0, 1, 2, 3], [4], extra_cells=
        '<DataArray type="Int64" Name="faces" format="ascii">4000000 3 0 1 2 3 0 1 3</DataArray>'
        '<DataArray type="Int64" Name="faceoffsets" format="ascii">9</DataArray>')
    c["xml cell type 255.vtu"] = xml_ug([255], [0, 1, 2], [3])
    c["legacy 5.1 polyhedron.vtk"] = (
        "# vtk DataFile Version 5.1\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n"
        "0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 2 4\nOFFSETS vtktypeint64\n0 4\nCONNECTIVITY vtktypeint64\n0 1 2 3\n"
        "CELL_TYPES 1\n42\n").encode()
    c["legacy polyhedron v4.vtk"] = (
        "# vtk DataFile Version 4.2\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n"
        "0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 6\n5 900000 3 0 1 2\n"
        "CELL_TYPES 1\n42\n").encode()
    c["xml nested 200k deep.vtp"] = ('<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0">'
                                     + "<a>" * 200000 + "</a>" * 200000 + "</VTKFile>\n").encode()
    c["xml single-quoted attributes.vtp"] = ("""<?xml version="1.0"?>
<VTKFile type='PolyData' version='1.0' byte_order='LittleEndian'>
<PolyData><Piece NumberOfPoints='3' NumberOfPolys='900000000000'>
<Points><DataArray type='Float32' NumberOfComponents='3' format='ascii'>0 0 0 1 0 0 0 1 0</DataArray></Points>
<Polys><DataArray type='Int32' Name='connectivity' format='ascii'>0 1 2</DataArray>
<DataArray type='Int32' Name='offsets' format='ascii'>3</DataArray></Polys>
</Piece></PolyData></VTKFile>
""").encode()
    c["xml huge Polys offsets.vtp"] = ("""<?xml version="1.0"?>
<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian">
<PolyData><Piece NumberOfPoints="3" NumberOfPolys="1">
<Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0</DataArray></Points>
<Polys><DataArray type="Int64" Name="connectivity" format="ascii">0 1 2</DataArray>
<DataArray type="Int64" Name="offsets" format="ascii">900000000000</DataArray></Polys>
</Piece></PolyData></VTKFile>
""").encode()
    c["xml String array.vtp"] = ("""<?xml version="1.0"?>
<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian">
<PolyData><Piece NumberOfPoints="3" NumberOfPolys="1">
<PointData><Array type="String" Name="s" NumberOfTuples="900000000000" format="ascii">65 0</Array></PointData>
<Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0</DataArray></Points>
<Polys><DataArray type="Int64" Name="connectivity" format="ascii">0 1 2</DataArray>
<DataArray type="Int64" Name="offsets" format="ascii">3</DataArray></Polys>
</Piece></PolyData></VTKFile>
""").encode()
    # legacy binary: polygon counts that lie
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], ">f4").tobytes()
    polys = np.array([200000000, 0, 1, 2], ">i4").tobytes()
    c["legacy binary lying polygon count.vtk"] = (b"# vtk DataFile Version 3.0\nx\nBINARY\nDATASET POLYDATA\nPOINTS 3 float\n"
        + pts + b"\nPOLYGONS 1 4\n" + polys + b"\n")
    c["legacy huge field tuples.vtk"] = (b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n"
        b"0 0 0 1 0 0 0 1 0\nPOLYGONS 1 4\n3 0 1 2\nFIELD FieldData 1\nf 1 900000000000 double\n1 2 3\n")
    c["legacy huge cell count.vtk"] = (b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 3 float\n"
        b"0 0 0 1 0 0 0 1 0\nCELLS 900000000 4\n3 0 1 2\nCELL_TYPES 900000000\n5\n")
    return c



def _cases(tmp_path) -> list[dict]:
    cases = []
    for k, (name, data) in enumerate(crafted().items()):
        path = tmp_path / name.replace(" ", "_").replace(",", "")
        path.write_bytes(data)
        out = str(tmp_path / f"out{k}.vti")
        cases.append({"name": name, "output": out,
                      "argv": ["compute", str(path), "--level", "2", "-o", out]})
        cases.append({"name": name + " (info)", "output": None, "argv": ["info", str(path)]})
    cube = pv.Cube().triangulate().clean()
    for binary in (True, False):
        valid = tmp_path / f"cube_{binary}.vtk"
        cube.save(str(valid), binary=binary)
        for k, mutant in enumerate(_mutants(valid.read_bytes(), 24, seed=24 + binary, header=400)):
            path = tmp_path / f"mutant{k}_{binary}.vtk"
            path.write_bytes(mutant)
            out = str(tmp_path / f"mutant{k}_{binary}.vti")
            cases.append({"name": f"legacy {'binary' if binary else 'ascii'} mutant {k}",
                          "output": out, "argv": ["compute", str(path), "--level", "2", "-o", out]})
    return cases


def test_crafted_vtk_files_end_in_one_line_and_exit_status_2(tmp_path):
    cases = _cases(tmp_path)
    results = _run(tmp_path, cases)
    assert len(results) == len(cases)
    unclean = [(r["name"], r["status"], r["stderr"][:300]) for r in results if not _clean(r)]
    assert not unclean, unclean
    by_name = {r["name"]: r for r in results}
    for name in crafted():
        for case in (name, name + " (info)"):
            assert by_name[case]["status"] == 2, (case, by_name[case]["stderr"])
    said = {name: by_name[name]["stderr"] for name in crafted()}
    assert "cell type 42 (polyhedron) is not supported" in said["xml polyhedron, no faces.vtu"]
    assert "cell type 255 is not supported" in said["xml cell type 255.vtu"]
    assert "900000000000" in said["xml single-quoted attributes.vtp"]
