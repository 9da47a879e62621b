"""Messages of issue #24 (item 8), through the real command line."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_render_help_lists_the_3d_cage_formats(hcvis_process):
    done = hcvis_process("render", "--help", display=False)
    assert done.returncode == 0, done.stderr
    text = " ".join(done.stdout.split())
    for ext in (".obj", ".ply", ".stl", ".off"):
        assert ext in text, text


def test_a_field_of_another_cage_with_as_many_vertices_names_the_vertex_that_differs(
        hcvis_process, tmp_path):
    """It said "another cage (3 vertices) than cage.csv (3 vertices)"."""
    (tmp_path / "cage.csv").write_text("0, 0\n2, 0\n0.5, 1.5\n")
    (tmp_path / "other.csv").write_text("0, 0\n2, 0\n0.6, 1.5\n")
    (tmp_path / "pts.csv").write_text("0.4, 0.3\n")
    done = hcvis_process("compute", tmp_path / "other.csv", "--level", "3", "-o",
                         tmp_path / "f.vti", display=False)
    assert done.returncode == 0, done.stderr
    done = hcvis_process("deform", tmp_path / "cage.csv", tmp_path / "pts.csv", "--moved",
                         tmp_path / "cage.csv", "--field", tmp_path / "f.vti", "-o",
                         tmp_path / "out.csv", display=False)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "vertex 2 is at (0.6, 1.5) in the field's cage and at (0.5, 1.5)" in lines[0], lines[0]
    assert not (tmp_path / "out.csv").exists()
