"""Reading and writing cages, meshes, moved cages and scene files.

Formats (see ``DESIGN.md``):

* **2D cages, moved cages and mesh polygons**: ``.csv`` / ``.txt`` (one ``x, y`` per
  line, separated by a comma or white space, ``#`` starts a comment, one optional header
  line such as ``x, y``), ``.json`` (``{"vertices": [[x, y], ...]}``) and VTK polylines
  (``.vtp``, ``.vtk``; one closed polyline, or one polygon, in the ``z = 0`` plane).
* **3D cages and meshes**: VTK's own formats (``.vtp .vtk .vtu``, :data:`VTK_EXTENSIONS`),
  read by VTK once their headers were checked against the file, and ``.obj .ply .stl
  .off``, read without VTK with every vertex record kept in file order
  (:data:`MESH_EXTENSIONS` is all of them); a 3D cage's quads and polygons are
  triangulated.
* **Scene files**: JSON with ``"format": "hcvis-scene"`` and ``"version": 1``
  (:class:`SceneFile`, :func:`read_scene`, :func:`write_scene`). Never pickle.

Every error caused by a file is a :class:`hcvis.FileFormatError` (or a
:class:`hcvis.CageError` for a well-formed file holding an invalid cage) whose message
names the file and, for text formats, the line. Every write goes through
:mod:`hcvis._files.atomic`: a failed write leaves no file behind and never half a file.

The code lives in one module an idea, and this module gathers their public names:
:mod:`hcvis._files.point_files` (text and JSON point lists), :mod:`hcvis._files.cage_files` (cages,
moved cages, point lists), :mod:`hcvis._files.mesh_io` (meshes in every format) and
:mod:`hcvis._files.scene_file` (scene files).
"""

from __future__ import annotations

from ._files.cage_files import read_cage, read_moved_cage, read_points, write_cage, write_points
from ._files.mesh_io import MESH_EXTENSIONS, VTK_EXTENSIONS, polygon_mesh, read_mesh, read_note, write_mesh
from ._files.point_files import JSON_EXTENSIONS, SCENE_FORMAT, TEXT_EXTENSIONS
from ._files.scene_file import SCENE_VERSION, SceneFile, is_scene_file, read_scene, write_scene

__all__ = [
    "TEXT_EXTENSIONS",
    "JSON_EXTENSIONS",
    "VTK_EXTENSIONS",
    "MESH_EXTENSIONS",
    "SCENE_FORMAT",
    "SCENE_VERSION",
    "SceneFile",
    "read_cage",
    "read_mesh",
    "read_points",
    "read_moved_cage",
    "read_note",
    "polygon_mesh",
    "write_cage",
    "write_points",
    "write_mesh",
    "read_scene",
    "write_scene",
    "is_scene_file",
]

