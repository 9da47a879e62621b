"""glTF 2.0 binary (``.glb``) with morph targets: a posed mesh Blender and game engines open.

What a file holds (:func:`glb_bytes`):

* one mesh of one triangle primitive: the rest positions (``POSITION``), normals
  (``NORMAL``), UVs (``TEXCOORD_0``, when the mesh has them) and any custom vertex
  attributes (names starting with ``_``, as the glTF specification asks: hcvis writes its
  sparse cage weights as ``_HCVIS_CAGE_INDICES_j`` / ``_HCVIS_CAGE_WEIGHTS_j``);
* one morph target per pose: ``POSITION`` (and ``NORMAL``) displacements from the rest
  mesh, named in ``mesh.extras.targetNames`` (Blender names its shape keys after them);
* one animation whose only channel drives the node's morph ``weights``: at each input
  time, one weight per target, linearly interpolated between the times.

glTF vertices are per (point, UV) pair: a mesh point on a UV seam (an OBJ ``v`` record
whose face corners use two ``vt`` records) becomes two glTF vertices with the same
position and morph displacements (:func:`gltf_layout`). Polygons are fanned into
triangles. UVs are flipped to glTF's convention (``v`` down: ``1 - v``).

The JSON and the binary chunk are assembled by pygltflib (the ``animate`` extra).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = ["GltfLayout", "gltf_layout", "glb_bytes", "require_pygltflib"]

#: The prefix of hcvis's custom vertex attributes.
CUSTOM_PREFIX = "_HCVIS_"


def require_pygltflib() -> Any:
    """The pygltflib module, or a one-line error saying how to install it."""
    try:
        import pygltflib
    except ImportError:
        raise HcvisInputError(
            "writing .glb needs pygltflib: pip install 'hcvis[animate]'"
        ) from None
    return pygltflib


@dataclass(frozen=True)
class GltfLayout:
    """How a mesh's points become glTF vertices.

    Attributes
    ----------
    point_of_vertex : (G,) int
        The mesh point each glTF vertex is (G >= M when UV seams split points).
    texcoords : (G, 2) float or None
        Each glTF vertex's UV, in the mesh's convention (``v`` up).
    triangles : (T, 3) int
        Triangles over the glTF vertices (polygons fanned, in face order).
    """

    point_of_vertex: NDArray[np.int64]
    texcoords: NDArray[np.float64] | None
    triangles: NDArray[np.int64]

    @property
    def n_vertices(self) -> int:
        return int(len(self.point_of_vertex))

    def per_vertex(self, point_values: NDArray[Any]) -> NDArray[Any]:
        """(G, ...) from per-point values (M, ...)."""
        return np.asarray(point_values)[self.point_of_vertex]


def gltf_layout(mesh: "pv.PolyData") -> GltfLayout:
    """The glTF vertices and triangles of a polygon mesh (see the module's notes).

    UVs come from the OBJ records a mesh read from an OBJ carries (one per face corner,
    seams kept), else from the mesh's active texture coordinates (one per point).

    Raises
    ------
    hcvis.HcvisInputError
        If the mesh has no polygon faces (a glTF mesh here is made of triangles).
    """
    from . import obj as _obj
    from .mesh_files import fan_triangles, polygon_cells

    offsets, corners = polygon_cells(mesh)
    if len(offsets) < 2:
        raise HcvisInputError(
            "a .glb holds a surface: the mesh has no polygon faces (give a surface mesh)"
        )
    n_points = mesh.n_points
    fd = mesh.field_data
    corner_uv_index = None
    if _obj.TEXCOORDS_KEY in fd and _obj.CORNER_VT_KEY in fd:
        corner_vt = np.asarray(fd[_obj.CORNER_VT_KEY], dtype=np.int64)
        if len(corner_vt) == len(corners) and (corner_vt >= 0).all():
            corner_uv_index = corner_vt
            uv_table = np.asarray(fd[_obj.TEXCOORDS_KEY], dtype=np.float64)[:, :2]
    if corner_uv_index is not None:
        # one glTF vertex per distinct (point, vt) pair, in order of first use
        pairs = corners * (len(uv_table) + 1) + corner_uv_index
        unique, first, corner_vertex = np.unique(pairs, return_index=True, return_inverse=True)
        order = np.argsort(first, kind="stable")  # number vertices by first corner
        renumber = np.empty_like(order)
        renumber[order] = np.arange(len(order))
        corner_vertex = renumber[corner_vertex.ravel()]
        point_of_vertex = corners[first[order]]
        texcoords = uv_table[corner_uv_index[first[order]]]
        # points no face uses stay out of the glTF vertices
    else:
        point_of_vertex = np.arange(n_points, dtype=np.int64)
        corner_vertex = corners
        uv = mesh.point_data.active_texture_coordinates
        texcoords = None if uv is None or len(uv) != n_points else np.asarray(uv, np.float64)[:, :2]
    triangles = fan_triangles(offsets, corner_vertex)
    return GltfLayout(np.asarray(point_of_vertex, np.int64), texcoords, np.asarray(triangles, np.int64))


def glb_bytes(
    *,
    positions: NDArray[np.float64],
    normals: NDArray[np.float64] | None,
    texcoords: NDArray[np.float64] | None,
    triangles: NDArray[np.int64],
    target_positions: Sequence[NDArray[np.float64]],
    target_normals: Sequence[NDArray[np.float64]] | None,
    target_names: Sequence[str],
    times: NDArray[np.float64],
    weights: NDArray[np.float64],
    attributes: dict[str, NDArray[Any]] | None = None,
    name: str = "hcvis",
    extras: dict[str, Any] | None = None,
) -> bytes:
    """A ``.glb`` file's bytes (see the module's notes).

    Parameters
    ----------
    positions : (G, 3) float
        Rest positions of the glTF vertices.
    normals : (G, 3) float or None
    texcoords : (G, 2) float or None
        In the mesh's convention (``v`` up); written as ``(u, 1 - v)``.
    triangles : (T, 3) int
    target_positions : K arrays (G, 3) float
        Morph target displacements (posed minus rest), written as float32.
    target_normals : K arrays (G, 3) float, or None
    target_names : K str
    times : (F,) float
        The animation's input times (seconds), increasing.
    weights : (F, K) float
        The morph weights at each time.
    attributes : dict of name to (G,) or (G, c) array, optional
        Custom vertex attributes (names start with ``_``; float32, or uint16 / uint8
        integer arrays), c in 1..4.
    extras : dict, optional
        JSON put in the asset's ``extras``.
    """
    g = require_pygltflib()

    positions = np.ascontiguousarray(positions, dtype=np.float32)
    n_vertices = len(positions)
    blob = bytearray()
    buffer_views: list[Any] = []
    accessors: list[Any] = []

    def add(array: NDArray[Any], component: int, kind: str, *, target: int | None,
            bounds: bool = False) -> int:
        data = np.ascontiguousarray(array)
        while len(blob) % 4:
            blob.append(0)
        offset = len(blob)
        blob.extend(data.tobytes())
        buffer_views.append(g.BufferView(buffer=0, byteOffset=offset, byteLength=data.nbytes,
                                         target=target))
        flat = data.reshape(len(data), -1) if data.ndim > 1 else data.reshape(-1, 1)
        accessor = g.Accessor(bufferView=len(buffer_views) - 1, componentType=component,
                              count=len(data), type=kind)
        if bounds:
            accessor.min = [float(v) for v in flat.min(axis=0)] if len(flat) else [0.0] * flat.shape[1]
            accessor.max = [float(v) for v in flat.max(axis=0)] if len(flat) else [0.0] * flat.shape[1]
        accessors.append(accessor)
        return len(accessors) - 1

    attribute_ids = {"POSITION": add(positions, g.FLOAT, g.VEC3, target=g.ARRAY_BUFFER, bounds=True)}
    if normals is not None:
        attribute_ids["NORMAL"] = add(_unit(normals), g.FLOAT, g.VEC3, target=g.ARRAY_BUFFER)
    if texcoords is not None:
        uv = np.asarray(texcoords, dtype=np.float64)[:, :2]
        flipped = np.column_stack([uv[:, 0], 1.0 - uv[:, 1]]).astype(np.float32)
        attribute_ids["TEXCOORD_0"] = add(flipped, g.FLOAT, g.VEC2, target=g.ARRAY_BUFFER)
    for attribute, values in (attributes or {}).items():
        if not attribute.startswith("_"):
            raise ValueError(f"custom glTF attribute names start with '_': {attribute}")
        values = np.asarray(values)
        width = 1 if values.ndim == 1 else values.shape[1]
        kind = {1: g.SCALAR, 2: g.VEC2, 3: g.VEC3, 4: g.VEC4}[width]
        if values.dtype == np.uint16:
            component = g.UNSIGNED_SHORT
        elif values.dtype == np.uint8:
            component = g.UNSIGNED_BYTE
        else:
            values, component = values.astype(np.float32), g.FLOAT
        if component != g.FLOAT and width * values.itemsize % 4:
            raise ValueError(f"{attribute}: integer attributes must fill 4-byte rows")
        attribute_ids[attribute] = add(values, component, kind, target=g.ARRAY_BUFFER)
    triangles = np.asarray(triangles)
    index_type = np.uint16 if n_vertices < 65535 else np.uint32
    indices = add(triangles.astype(index_type).ravel(),
                  g.UNSIGNED_SHORT if index_type is np.uint16 else g.UNSIGNED_INT, g.SCALAR,
                  target=g.ELEMENT_ARRAY_BUFFER, bounds=True)
    targets = []
    for k, displacement in enumerate(target_positions):
        entry = {"POSITION": add(np.asarray(displacement, dtype=np.float32), g.FLOAT, g.VEC3,
                                 target=g.ARRAY_BUFFER, bounds=True)}
        if target_normals is not None:
            entry["NORMAL"] = add(np.asarray(target_normals[k], dtype=np.float32), g.FLOAT,
                                  g.VEC3, target=g.ARRAY_BUFFER)
        targets.append(entry)
    times = np.asarray(times, dtype=np.float32)
    weights = np.asarray(weights, dtype=np.float32)
    time_accessor = add(times, g.FLOAT, g.SCALAR, target=None, bounds=True)
    weight_accessor = add(weights.ravel(), g.FLOAT, g.SCALAR, target=None)

    primitive = g.Primitive(attributes=g.Attributes(**attribute_ids), indices=indices,
                            mode=g.TRIANGLES, targets=targets)
    mesh = g.Mesh(name=name, primitives=[primitive], weights=[0.0] * len(targets),
                  extras={"targetNames": list(target_names)})
    gltf = g.GLTF2(
        asset=g.Asset(version="2.0", generator="hcvis"),
        scene=0,
        scenes=[g.Scene(nodes=[0])],
        nodes=[g.Node(mesh=0, name=name)],
        meshes=[mesh],
        accessors=accessors,
        bufferViews=buffer_views,
        buffers=[g.Buffer(byteLength=len(blob))],
        animations=[g.Animation(
            name="poses",
            samplers=[g.AnimationSampler(input=time_accessor, output=weight_accessor,
                                         interpolation="LINEAR")],
            channels=[g.AnimationChannel(sampler=0, target=g.AnimationChannelTarget(
                node=0, path="weights"))],
        )],
    )
    if extras:
        gltf.asset.extras = extras
    gltf.set_binary_blob(bytes(blob))
    return b"".join(gltf.save_to_bytes())


def _unit(vectors: NDArray[np.float64]) -> NDArray[np.float32]:
    """Unit vectors (float32), zero rows replaced by +z (glTF needs unit normals)."""
    v = np.asarray(vectors, dtype=np.float64)
    length = np.linalg.norm(v, axis=1)
    out = np.where(length[:, None] > 0, v / np.where(length > 0, length, 1.0)[:, None], [0.0, 0.0, 1.0])
    return out.astype(np.float32)
