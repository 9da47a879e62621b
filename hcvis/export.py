"""Animations as files other tools open: glTF morph targets, ParaView time series, frame
sequences, and sparse cage weights.

Every writer here takes a bound :class:`hcvis.Deformer` and a
:class:`hcvis.animation.PoseSequence` and writes all of its output or none of it: one
file atomically (:mod:`hcvis._files.atomic`), several as one set (:mod:`hcvis._files.file_set`), so
a failure part way leaves the previous output as it was.

* :func:`write_glb` -- glTF 2.0 binary: the rest mesh, one morph target per keyframe (or
  per frame), an animation that plays them (:mod:`hcvis._files.gltf`).
* :func:`write_pvd` -- ``NAME.pvd`` and ``NAME/NAME_0001.vtp`` ...: one posed mesh per
  frame with the distortion arrays (``displacement``, ``area_ratio``,
  ``angle_distortion``) and, on request, the sparse weights as point data.
* :func:`write_frame_sequence` -- ``NAME_0001.EXT`` ...: each frame as
  :func:`hcvis.io.write_mesh` writes a posed mesh (an OBJ keeps its records).
* :func:`sparse_weights` and :func:`write_weights_npz` -- the ``k`` largest weights of
  every point, renormalised, for a game engine or an add-on to deform without hcvis.

The ``.npz`` of :func:`write_weights_npz`
-----------------------------------------
A NumPy ``.npz`` (no pickled objects: load it with ``numpy.load(path)``, the default
``allow_pickle=False``) holding

=================  ===============  ====================================================
``format``         str              ``"hcvis-sparse-weights"``
``version``        int              ``1``
``rest_points``    (M, 3) float64   the bound mesh's points at rest
``rest_cage``      (N, 3) float64   the rest cage's vertices (``z = 0`` for a 2D cage)
``indices``        (M, k) int32     cage vertex of each weight, largest weight first
``weights``        (M, k) float64   the weights, each row summing to 1; rows of zeros
                                    for points outside the cage (they do not move)
``outside``        (K,) int64       the points outside the cage
``error``          (P,) float64     largest distance between the sparse and the full
                                    deformation over the points, for each keyframe pose
=================  ===============  ====================================================

A moved cage ``C'`` (N, 3) moves point ``m`` to::

    rest_points[m] + sum_j weights[m, j] * (C'[indices[m, j]] - rest_cage[indices[m, j]])

which gives back the rest mesh exactly at the rest cage and moves every point with a
translated cage exactly (the weights sum to 1).
"""

from __future__ import annotations

import io
import os
import xml.sax.saxutils
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .animation import PoseSequence
from .errors import HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from .deform import Deformer

__all__ = [
    "SparseWeights",
    "sparse_weights",
    "write_weights_npz",
    "write_glb",
    "write_pvd",
    "write_frame_sequence",
    "frames_folder_name",
]

Progress = Callable[[float, str], None]
#: Rows of dense weights made at once while choosing the largest (bounds memory).
_WEIGHT_BLOCK = 16384
#: Point-data names of the sparse weights in .vtp frames.
INDICES_ARRAY, WEIGHTS_ARRAY = "cage_weight_indices", "cage_weights"


# ---------------------------------------------------------------------------------------
# sparse weights
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SparseWeights:
    """The ``k`` largest cage weights of every bound point, renormalised.

    Attributes
    ----------
    indices : (M, k) int32
        Cage vertices, largest weight first.
    weights : (M, k) float
        Rows sum to 1; zero rows for points outside the cage.
    dropped : (M,) float
        The sum of the absolute weights left out, before renormalising.
    rest_points : (M, dim) float
    rest_cage : (N, dim) float
    """

    indices: NDArray[np.int32]
    weights: NDArray[np.float64]
    dropped: NDArray[np.float64]
    rest_points: NDArray[np.float64]
    rest_cage: NDArray[np.float64]

    @property
    def k(self) -> int:
        return int(self.indices.shape[1])

    def deform(self, moved_vertices: ArrayLike) -> NDArray[np.float64]:
        """(M, dim) float: the points moved by the sparse weights (the .npz's formula)."""
        moved = np.asarray(moved_vertices, dtype=np.float64)
        step = moved - self.rest_cage  # (N, dim)
        out = np.array(self.rest_points, dtype=np.float64)
        for j in range(self.k):
            out += self.weights[:, j, None] * step[self.indices[:, j]]
        return out

    def error(self, deformer: "Deformer", moved_vertices: ArrayLike) -> float:
        """The largest distance between this and ``deformer``'s deformation of a pose."""
        return float(np.linalg.norm(self.deform(moved_vertices) - deformer.deform(moved_vertices),
                                    axis=1).max(initial=0.0))


def sparse_weights(deformer: "Deformer", k: int = 4) -> SparseWeights:
    """The ``k`` largest (in absolute value) weights of every bound point, renormalised.

    Parameters
    ----------
    deformer : hcvis.Deformer
    k : int
        Weights kept per point, 1 to N (the cage's vertex count).

    Returns
    -------
    SparseWeights
    """
    n = deformer.cage.n_vertices
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= n:
        raise HcvisInputError(f"the number of weights per point must be 1 to {n} (the cage's "
                              f"vertices), got {k!r}")
    k = int(k)
    m = deformer.n_points
    indices = np.zeros((m, k), dtype=np.int32)
    weights = np.zeros((m, k))
    dropped = np.zeros(m)
    node_weights = deformer.node_weights
    interpolation = deformer.interpolation
    for start in range(0, m, _WEIGHT_BLOCK):
        stop = min(m, start + _WEIGHT_BLOCK)
        dense = np.asarray(interpolation[start:stop] @ node_weights)  # (b, N)
        magnitude = np.abs(dense)
        if k < n:
            top = np.argpartition(-magnitude, k - 1, axis=1)[:, :k]
        else:
            top = np.broadcast_to(np.arange(n), (stop - start, n)).copy()
        chosen = np.take_along_axis(dense, top, axis=1)
        order = np.argsort(-np.abs(chosen), axis=1, kind="stable")
        top = np.take_along_axis(top, order, axis=1)
        chosen = np.take_along_axis(chosen, order, axis=1)
        total = chosen.sum(axis=1)
        dropped[start:stop] = magnitude.sum(axis=1) - np.abs(chosen).sum(axis=1)
        has = np.abs(total) > 0
        chosen[has] /= total[has, None]
        indices[start:stop] = top
        weights[start:stop] = chosen
    outside = deformer.outside
    indices[outside] = 0
    weights[outside] = 0.0
    dropped[outside] = 0.0
    return SparseWeights(indices, weights, dropped, np.array(deformer.points),
                         np.array(deformer.rest_vertices))


def write_weights_npz(
    path: str | os.PathLike[str],
    sparse: SparseWeights,
    *,
    outside: ArrayLike = (),
    errors: ArrayLike = (),
) -> None:
    """Write the documented ``.npz`` (see the module's notes), atomically."""
    from ._files.atomic import atomic_write_bytes

    path = os.fspath(path)
    if not path.lower().endswith(".npz"):
        raise HcvisInputError(f"{path}: sparse weights are written as .npz")
    buffer = io.BytesIO()
    np.savez_compressed(
        buffer,
        format=np.array("hcvis-sparse-weights"),
        version=np.array(1),
        rest_points=_points3(sparse.rest_points),
        rest_cage=_points3(sparse.rest_cage),
        indices=sparse.indices.astype(np.int32),
        weights=sparse.weights.astype(np.float64),
        outside=np.asarray(outside, dtype=np.int64),
        error=np.asarray(errors, dtype=np.float64),
    )
    atomic_write_bytes(path, buffer.getvalue())


# ---------------------------------------------------------------------------------------
# glTF
# ---------------------------------------------------------------------------------------
def write_glb(
    path: str | os.PathLike[str],
    deformer: "Deformer",
    sequence: PoseSequence,
    *,
    frame_times: ArrayLike | None = None,
    per_frame: bool = False,
    sparse: SparseWeights | None = None,
    name: str = "hcvis",
    progress: Progress | None = None,
) -> dict[str, int]:
    """Write a ``.glb``: the rest mesh, morph targets and an animation playing them.

    Parameters
    ----------
    path : str or path-like
    deformer : hcvis.Deformer
        Bound to a surface mesh (polygon faces).
    sequence : PoseSequence
        Keyframe times are the animation's seconds (shifted to start at 0).
    frame_times : (F,) float, keyword-only, optional
        The frames' times: needed with ``per_frame``, and for a Catmull-Rom sequence
        (whose blend of the keyframe targets is sampled at these times).
    per_frame : bool, keyword-only
        One morph target per frame instead of one per keyframe.
    sparse : SparseWeights, keyword-only, optional
        Also written as custom vertex attributes ``_HCVIS_CAGE_INDICES_j`` (uint16 x 4)
        and ``_HCVIS_CAGE_WEIGHTS_j`` (float32 x 4), ``j = 0, 1, ...`` for ``k`` weights
        (padded with zero weights to a multiple of 4).

    Returns
    -------
    dict
        ``{"targets": K, "vertices": G, "triangles": T, "times": F}``.

    Morph target ``k`` holds ``float32(posed_k - rest)`` at every glTF vertex, where
    ``posed_k = deformer.deform(pose)``. With linear keyframes the animation has one
    input time per keyframe and weight ``e_k`` there: glTF's linear blend of the targets
    between two keyframes is then the deformation of the linearly interpolated cage,
    exactly (the deformation is affine in the cage).
    """
    from ._files import obj as _obj
    from ._files.atomic import atomic_write_bytes
    from ._files.gltf import glb_bytes, gltf_layout, require_pygltflib
    from ._files.mesh_files import polygon_cells

    require_pygltflib()
    path = os.fspath(path)
    if not path.lower().endswith(".glb"):
        raise HcvisInputError(f"{path}: glTF is written as .glb")
    mesh = _surface_of(deformer)
    layout = gltf_layout(mesh)
    offsets, corners = polygon_cells(mesh)
    rest = _points3(deformer.points)
    if per_frame or sequence.interpolation != "linear":
        if frame_times is None:
            raise HcvisInputError("per-frame targets and Catmull-Rom poses need the frames' times")
        at = np.asarray(frame_times, dtype=np.float64)
    else:
        at = np.asarray(sequence.times)
    if per_frame:
        cages = sequence.cages_at(at)
        names = [f"frame_{i + 1:04d}" for i in range(len(at))]
        anim_weights = np.eye(len(at))
    else:
        cages = sequence.poses
        names = [f"pose_{i + 1}" for i in range(sequence.n_poses)]
        anim_weights = sequence.blend_weights(at)
    rest_normals = _obj.point_normals(rest, offsets, corners)
    target_positions, target_normals = [], []
    for i, cage in enumerate(cages):
        if progress is not None:
            progress(i / len(cages), "morph targets")
        posed = _points3(deformer.deform(cage))
        target_positions.append(layout.per_vertex(posed - rest))
        target_normals.append(layout.per_vertex(_obj.point_normals(posed, offsets, corners)
                                                - rest_normals))
    attributes: dict[str, NDArray[Any]] = {}
    if sparse is not None:
        attributes = _sparse_attributes(sparse, layout.point_of_vertex, deformer.cage.n_vertices)
    data = glb_bytes(
        positions=layout.per_vertex(rest),
        normals=layout.per_vertex(rest_normals),
        texcoords=layout.texcoords,
        triangles=layout.triangles,
        target_positions=target_positions,
        target_normals=target_normals,
        target_names=names,
        times=at - at[0],
        weights=anim_weights,
        attributes=attributes,
        name=name,
        extras={"hcvis": {"keyframe_times": [float(t) for t in sequence.times],
                          "interpolation": sequence.interpolation}},
    )
    atomic_write_bytes(path, data)
    if progress is not None:
        progress(1.0, "morph targets")
    return {"targets": len(names), "vertices": layout.n_vertices,
            "triangles": int(len(layout.triangles)), "times": int(len(at))}


def _sparse_attributes(sparse: SparseWeights, point_of_vertex: NDArray[np.int64],
                       n_cage_vertices: int) -> dict[str, NDArray[Any]]:
    if n_cage_vertices > 65535:
        raise HcvisInputError("sparse weights in a .glb need a cage of at most 65,535 vertices")
    k = sparse.k
    width = -(-k // 4) * 4
    indices = np.zeros((len(sparse.indices), width), dtype=np.uint16)
    weights = np.zeros((len(sparse.indices), width), dtype=np.float32)
    indices[:, :k] = sparse.indices
    weights[:, :k] = sparse.weights
    attributes: dict[str, NDArray[Any]] = {}
    for j in range(width // 4):
        attributes[f"_HCVIS_CAGE_INDICES_{j}"] = indices[point_of_vertex, 4 * j:4 * j + 4]
        attributes[f"_HCVIS_CAGE_WEIGHTS_{j}"] = weights[point_of_vertex, 4 * j:4 * j + 4]
    return attributes


# ---------------------------------------------------------------------------------------
# ParaView time series and frame sequences
# ---------------------------------------------------------------------------------------
def frames_folder_name(pvd_path: str) -> str:
    """``walk.pvd`` -> ``walk``: the folder beside it that holds the frames."""
    return os.path.splitext(os.path.basename(pvd_path))[0]


def check_frames_folder(pvd_path: str) -> None:
    """Refuse a ``.pvd`` whose frames' folder exists and holds anything but earlier
    frames of that name (it would be replaced whole)."""
    import re

    stem = frames_folder_name(pvd_path)
    folder = os.path.join(os.path.dirname(os.path.abspath(pvd_path)), stem)
    if not os.path.lexists(folder):
        return
    if not os.path.isdir(folder) or os.path.islink(folder):
        raise HcvisInputError(f"{folder}: is in the way of the frames' folder of {pvd_path}")
    pattern = re.compile(re.escape(stem) + r"_\d{4,}\.vtp\Z")
    others = [name for name in os.listdir(folder) if not pattern.match(name)]
    if others:
        raise HcvisInputError(
            f"{folder}: holds other files than frames ({others[0]}): the frames of "
            f"{os.path.basename(pvd_path)} would replace it; choose another name"
        )


def write_pvd(
    path: str | os.PathLike[str],
    deformer: "Deformer",
    sequence: PoseSequence,
    frame_times: ArrayLike,
    *,
    sparse: SparseWeights | None = None,
    progress: Progress | None = None,
) -> int:
    """Write ``NAME.pvd`` and ``NAME/NAME_0001.vtp`` ... (one posed mesh a frame).

    Each ``.vtp`` is :meth:`hcvis.Deformer.deformed_mesh` of the frame's cage (normals
    recomputed, ``displacement``, ``area_ratio``, ``angle_distortion``), with the sparse
    weights as point data ``cage_weight_indices`` / ``cage_weights`` when given. The
    ``.pvd`` lists them with their times. A folder ``NAME`` of earlier frames is replaced
    whole; one holding anything else is refused. Returns the number of frames.
    """
    from ._files.atomic import atomic_write_text, atomic_write_vtk
    from ._files.file_set import atomic_file_set, numbered_name
    from ._files.mesh_io import as_polydata

    path = os.fspath(path)
    if not path.lower().endswith(".pvd"):
        raise HcvisInputError(f"{path}: a ParaView time series is written as .pvd")
    check_frames_folder(path)
    stem = frames_folder_name(path)
    at = np.asarray(frame_times, dtype=np.float64)
    folder = os.path.dirname(os.path.abspath(path))
    entries = []
    with atomic_file_set(folder) as files:
        for i, time in enumerate(at):
            if progress is not None:
                progress(i / len(at), "writing frames")
            posed = _posed_mesh(deformer, sequence.cages_at([time])[0])
            if sparse is not None:
                posed.point_data[INDICES_ARRAY] = sparse.indices
                posed.point_data[WEIGHTS_ARRAY] = sparse.weights
            relative = f"{stem}/{numbered_name(stem, i, '.vtp')}"
            atomic_write_vtk(as_polydata(posed), files.path(relative))
            entries.append((float(time), relative))
        atomic_write_text(files.path(os.path.basename(path)), _pvd_text(entries))
    if progress is not None:
        progress(1.0, "writing frames")
    return len(at)


def _pvd_text(entries: list[tuple[float, str]]) -> str:
    quote = xml.sax.saxutils.quoteattr
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    lines += [f'    <DataSet timestep="{time!r}" group="" part="0" file={quote(name)}/>'
              for time, name in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    return "\n".join(lines)


def write_frame_sequence(
    path: str | os.PathLike[str],
    deformer: "Deformer",
    sequence: PoseSequence,
    frame_times: ArrayLike,
    *,
    progress: Progress | None = None,
) -> list[str]:
    """Write ``NAME_0001.EXT`` ... beside ``path`` (``NAME.EXT``), one posed mesh a frame.

    Each file is what ``hcvis deform`` writes for that frame's cage
    (:func:`hcvis.io.write_mesh` of :meth:`hcvis.Deformer.deformed_mesh`). Frames of an
    earlier, longer sequence of that name are removed once the new ones are in.
    Returns the paths written.
    """
    from ._files.file_set import atomic_file_set, numbered_name, stale_frames
    from .io import write_mesh

    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    stem, ext = os.path.splitext(os.path.basename(path))
    at = np.asarray(frame_times, dtype=np.float64)
    written = []
    with atomic_file_set(folder) as files:
        for i, time in enumerate(at):
            if progress is not None:
                progress(i / len(at), "writing frames")
            name = numbered_name(stem, i, ext)
            write_mesh(_posed_mesh(deformer, sequence.cages_at([time])[0]), files.path(name))
            written.append(os.path.join(os.path.dirname(path), name))
    for old in stale_frames(folder, stem, ext, len(at)):
        try:
            os.unlink(old)
        except OSError:
            pass
    if progress is not None:
        progress(1.0, "writing frames")
    return written


# ---------------------------------------------------------------------------------------
def _posed_mesh(deformer: "Deformer", cage_vertices: NDArray[np.float64]) -> "pv.DataSet":
    posed = deformer.deformed_mesh(cage_vertices)
    if not np.isfinite(np.asarray(posed.points)).all():
        raise HcvisInputError("a frame's deformed mesh has non-finite coordinates; nothing written")
    return posed


def _surface_of(deformer: "Deformer") -> "pv.PolyData":
    import pyvista as pv

    mesh = deformer.mesh
    if mesh is None or not isinstance(mesh, pv.PolyData) or mesh.GetNumberOfPolys() == 0:
        raise HcvisInputError(
            "a .glb holds a surface: the mesh has no polygon faces (give a surface mesh)"
        )
    return mesh


def _points3(points: ArrayLike) -> NDArray[np.float64]:
    p = np.asarray(points, dtype=np.float64)
    if p.shape[1] == 2:
        p = np.column_stack([p, np.zeros(len(p))])
    return p
