"""3D cage validation: is a triangle surface closed, manifold, consistently oriented and
free of self-intersections?

:func:`validate_surface` is what :class:`hcvis.Cage` calls for a 3D cage; every refusal
is a :class:`hcvis.CageError` that names what is wrong and where (faces, edges,
vertices and points). A surface oriented inward everywhere is flipped, not refused.
The 2D counterpart is :mod:`hcvis._checks.polygon`; the 3D geometry the engine uses is
:mod:`hcvis._engine.surface`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .polygon import format_point
from .sweep import candidate_pairs
from ..errors import CageError

__all__ = ["validate_surface", "segment_triangle_hits"]



def _parse_faces(faces: ArrayLike, n_vertices: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Faces as (F', 3) int64 triangles plus, for each, the index of its input face.

    Accepts (F, 3) triangles, (F, k) polygons (fan-triangulated) and VTK's flat padded
    connectivity ``[n0, i, j, k, n1, ...]`` (``pyvista.PolyData.faces``).
    """
    try:
        arr = np.asarray(faces)
    except (TypeError, ValueError) as exc:
        raise CageError(f"cage faces are not an array of vertex indices: {exc}") from None
    if arr.dtype == object or arr.dtype == bool or not (
        np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)
    ):
        raise CageError(
            "cage faces must be an (F, 3) array of integer vertex indices "
            f"(rows of equal length), got dtype {arr.dtype}"
        )
    if np.issubdtype(arr.dtype, np.floating):
        if not np.all(np.isfinite(arr)) or np.any(arr != np.round(arr)):
            raise CageError("cage faces must be whole-number vertex indices")
    arr = arr.astype(np.int64)
    if arr.ndim == 1:
        blocks = _unpad(arr)
    elif arr.ndim == 2 and arr.shape[1] >= 3:
        blocks = [(np.arange(len(arr)), arr)]
    else:
        raise CageError(f"cage faces must have shape (F, 3) (triangles), got {arr.shape}")
    tris, source = [], []
    for idx, poly in blocks:
        for j in range(1, poly.shape[1] - 1):  # fan triangulation of each polygon
            tris.append(poly[:, [0, j, j + 1]])
            source.append(idx)
    tri = np.concatenate(tris) if tris else np.zeros((0, 3), np.int64)
    src = np.concatenate(source) if source else np.zeros(0, np.int64)
    order = np.argsort(src, kind="stable")
    tri, src = tri[order], src[order]
    bad = np.flatnonzero(np.any((tri < 0) | (tri >= n_vertices), axis=1))
    if bad.size:
        f = int(bad[0])
        wrong = tri[f][(tri[f] < 0) | (tri[f] >= n_vertices)][0]
        raise CageError(
            f"cage face {src[f]} uses vertex index {wrong}, but the cage has vertices "
            f"0..{n_vertices - 1}"
        )
    return np.ascontiguousarray(tri), src


def _unpad(flat: NDArray[np.int64]) -> list[tuple[NDArray[np.int64], NDArray[np.int64]]]:
    """VTK padded connectivity -> ``[(face_indices, (n, k) polygons)]``, one per size k."""
    sizes: list[int] = []
    starts: list[int] = []
    pos = 0
    n = len(flat)
    # A Python walk over faces (not points): cages have at most a few thousand faces.
    while pos < n:
        k = int(flat[pos])
        if k < 3 or pos + 1 + k > n:
            raise CageError(
                f"cage faces look like VTK connectivity but entry {pos} says {k} "
                f"vertices for a face (need 3 or more, and that many indices after it)"
            )
        sizes.append(k)
        starts.append(pos + 1)
        pos += 1 + k
    sizes_a = np.asarray(sizes, dtype=np.int64)
    starts_a = np.asarray(starts, dtype=np.int64)
    out = []
    for k in np.unique(sizes_a):
        idx = np.flatnonzero(sizes_a == k)
        out.append((idx, flat[starts_a[idx, None] + np.arange(k)[None, :]]))
    return out


def validate_surface(
    vertices: ArrayLike, faces: ArrayLike
) -> tuple[NDArray[np.int64], bool]:
    """Check that ``faces`` make a closed, manifold, oriented surface; orient it outward.

    Parameters
    ----------
    vertices : (N, 3) float
        Cage vertex positions (finite).
    faces : (F, 3) int, (F, k) int or VTK padded connectivity
        Triangles (polygons are fan-triangulated; ``pyvista.PolyData.faces`` works).

    Returns
    -------
    faces : (F', 3) int64
        Triangles, outward oriented (counter-clockwise seen from outside).
    flipped : bool
        True if the input was oriented inward everywhere and has been reversed.

    Raises
    ------
    hcvis.CageError
        With the reason and where: an index out of range, a degenerate (zero-area)
        triangle, a repeated triangle, an open surface (a boundary edge is named),
        a non-manifold edge or vertex, inconsistent orientation (two neighbouring
        faces are named), several separate pieces, zero enclosed volume.
    """
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise CageError(f"3D cage vertices must have shape (N, 3), got {v.shape}")
    bad_v = np.flatnonzero(~np.isfinite(v).all(axis=1))
    if bad_v.size:
        raise CageError(f"cage vertex {bad_v[0]} has a non-finite coordinate {format_point(v[bad_v[0]])}")
    n = len(v)
    tri, src = _parse_faces(faces, n)
    n_faces = len(tri)
    if n < 4 or n_faces < 4:
        raise CageError(
            f"a closed 3D cage needs at least 4 vertices and 4 triangles, got {n} and {n_faces}"
        )

    def face_name(f: int) -> str:
        t = tri[f]
        base = f"face {src[f]} (vertices {t[0]}, {t[1]}, {t[2]})"
        return base

    # repeated vertex within a triangle
    rep = np.flatnonzero(
        (tri[:, 0] == tri[:, 1]) | (tri[:, 1] == tri[:, 2]) | (tri[:, 2] == tri[:, 0])
    )
    if rep.size:
        raise CageError(f"{face_name(int(rep[0]))} is degenerate: it uses a vertex twice")
    # zero area (collinear corners)
    p0, p1, p2 = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
    cross = np.cross(p1 - p0, p2 - p0)
    double_area = np.linalg.norm(cross, axis=1)
    longest = np.max(
        np.stack(
            [
                np.linalg.norm(p1 - p0, axis=1),
                np.linalg.norm(p2 - p1, axis=1),
                np.linalg.norm(p0 - p2, axis=1),
            ]
        ),
        axis=0,
    )
    zero = np.flatnonzero(double_area <= 1e-12 * longest**2)
    if zero.size:
        f = int(zero[0])
        raise CageError(
            f"{face_name(f)} is degenerate: its area is zero (corners "
            f"{format_point(p0[f])}, {format_point(p1[f])}, {format_point(p2[f])} are on one line)"
        )
    # repeated triangles
    key = np.sort(tri, axis=1)
    _, first, inverse, counts = np.unique(
        key, axis=0, return_index=True, return_inverse=True, return_counts=True
    )
    inverse = inverse.reshape(-1)
    dup = np.flatnonzero(counts[inverse] > 1)
    if dup.size:
        f = int(dup[0])
        g = int(np.flatnonzero(inverse == inverse[f])[1])
        raise CageError(f"faces {src[f]} and {src[g]} are the same triangle (vertices "
                        f"{', '.join(str(i) for i in key[f])})")
    # unused vertices
    used = np.zeros(n, dtype=bool)
    used[tri.reshape(-1)] = True
    if not used.all():
        u = int(np.flatnonzero(~used)[0])
        raise CageError(
            f"cage vertex {u} at {format_point(v[u])} is used by no face "
            f"({int((~used).sum())} such vertices): remove it (pyvista: mesh.clean())"
        )

    # edges: half-edges a->b of face f
    a = tri.reshape(-1)
    b = tri[:, [1, 2, 0]].reshape(-1)
    face_of = np.repeat(np.arange(n_faces), 3)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    edge_key = lo * n + hi
    order = np.argsort(edge_key, kind="stable")
    sk = edge_key[order]
    starts = np.flatnonzero(np.r_[True, sk[1:] != sk[:-1]])
    counts = np.diff(np.r_[starts, len(sk)])
    one = np.flatnonzero(counts == 1)
    if one.size:
        h = order[starts[one[0]]]
        raise CageError(
            f"the surface is not closed: edge ({lo[h]}, {hi[h]}) belongs to one triangle "
            f"only ({face_name(int(face_of[h]))}); {one.size} such boundary edge"
            f"{'s' if one.size > 1 else ''}"
        )
    many = np.flatnonzero(counts > 2)
    if many.size:
        s0 = starts[many[0]]
        hs = order[s0 : s0 + counts[many[0]]]
        names = ", ".join(str(src[face_of[h]]) for h in hs)
        raise CageError(
            f"the surface is not manifold: edge ({lo[hs[0]]}, {hi[hs[0]]}) is shared by "
            f"{len(hs)} triangles (faces {names}); an edge must join exactly two"
        )
    h1 = order[starts]
    h2 = order[starts + 1]
    same = np.flatnonzero(a[h1] == a[h2])
    if same.size:
        e1, e2 = h1[same[0]], h2[same[0]]
        raise CageError(
            f"the faces are not consistently oriented: neighbouring faces "
            f"{src[face_of[e1]]} and {src[face_of[e2]]} both run along edge "
            f"{a[e1]} -> {b[e1]} in the same direction (reverse one of them)"
        )

    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    # manifold vertices: the corners around each vertex form one fan
    # corner c = 3 f + j is vertex tri[f, j]; half-edge 3f + j runs tri[f, j] -> tri[f, j+1]
    corner_a = np.arange(3 * n_faces)  # corner at the start of half-edge
    corner_b = 3 * face_of + (np.arange(3 * n_faces) % 3 + 1) % 3  # corner at its end
    # twin half-edges h1 <-> h2 (opposite directions): start of h1 is end of h2
    rows = np.r_[corner_a[h1], corner_b[h1]]
    cols = np.r_[corner_b[h2], corner_a[h2]]
    cg = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(3 * n_faces, 3 * n_faces))
    _, corner_piece = connected_components(cg, directed=False)
    vertex_of_corner = tri.reshape(-1)
    pairs = np.unique(np.stack([vertex_of_corner, corner_piece], axis=1), axis=0)
    fans = np.bincount(pairs[:, 0], minlength=n)
    pinched = np.flatnonzero(fans > 1)
    if pinched.size:
        p = int(pinched[0])
        raise CageError(
            f"the surface is not manifold at vertex {p} {format_point(v[p])}: {fans[p]} separate "
            f"fans of triangles meet there (the surface touches itself at a point)"
        )
    # one piece: faces joined across edges
    adj = coo_matrix(
        (np.ones(len(h1)), (face_of[h1], face_of[h2])), shape=(n_faces, n_faces)
    )
    n_pieces, piece = connected_components(adj, directed=False)
    if n_pieces > 1:
        sizes = np.bincount(piece)
        other = int(np.flatnonzero(piece != piece[0])[0])
        raise CageError(
            f"the cage has {n_pieces} separate pieces (face {src[0]} is in one of "
            f"{sizes[piece[0]]} faces, face {src[other]} in another of "
            f"{sizes[piece[other]]}): a cage must be one closed surface"
        )
    crossing = _self_intersection(v, tri)
    if crossing is not None:
        edge, face, point = crossing
        raise CageError(
            f"the surface intersects itself: edge ({edge[0]}, {edge[1]}) passes through "
            f"{face_name(face)} at {format_point(point)}"
        )
    # orientation from the signed volume
    centre = v.mean(axis=0)
    q0, q1, q2 = p0 - centre, p1 - centre, p2 - centre
    volume = float(np.einsum("ij,ij->i", q0, np.cross(q1, q2)).sum()) / 6.0
    scale = float(np.ptp(v, axis=0).max())
    if abs(volume) <= 1e-12 * scale**3:
        raise CageError(f"the cage encloses no volume (signed volume {volume:.3g})")
    flipped = volume < 0
    if flipped:
        tri = tri[:, [0, 2, 1]]
    return np.ascontiguousarray(tri, dtype=np.int64), bool(flipped)


def segment_triangle_hits(
    starts: NDArray[np.float64],
    directions: NDArray[np.float64],
    corners: NDArray[np.float64],
    edges_1: NDArray[np.float64],
    edges_2: NDArray[np.float64],
    *,
    slack: float,
    t_slack: float,
    min_det: float = 0.0,
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Moeller-Trumbore, pair by pair: where segment ``starts + t directions`` meets the
    triangle ``corners, corners + edges_1, corners + edges_2`` (all (K, 3)).

    Returns ``(hit, u, w, t)`` (K,): the meeting point is ``corners + u edges_1 + w
    edges_2`` at ``t`` along the segment; ``hit`` where ``|det| > min_det``, ``u, w >=
    -slack``, ``u + w <= 1 + slack`` and ``-t_slack <= t <= 1 + t_slack``. The one
    segment-triangle test of the 3D geometry backend (:func:`hcvis._engine.surface.
    first_crossing`) and of the self-intersection check here.
    """
    pvec = np.cross(directions, edges_2)
    det = np.einsum("ij,ij->i", edges_1, pvec)
    tvec = starts - corners
    qvec = np.cross(tvec, edges_1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        u = np.einsum("ij,ij->i", tvec, pvec) * inv
        w = np.einsum("ij,ij->i", directions, qvec) * inv
        t = np.einsum("ij,ij->i", edges_2, qvec) * inv
        hit = (np.abs(det) > min_det) & (u >= -slack) & (w >= -slack) & (u + w <= 1 + slack)
        hit &= (t >= -t_slack) & (t <= 1 + t_slack)
    return hit, u, w, t


def _self_intersection(
    v: NDArray[np.float64], tri: NDArray[np.int64]
) -> tuple[tuple[int, int], int, NDArray[np.float64]] | None:
    """An edge that meets a triangle it does not touch: ``((a, b), face, point)`` or None.

    Two triangles of a closed surface that cross each other do so along a segment whose
    ends lie on edges of one or the other, so testing every edge against every triangle
    sharing no vertex with it finds every crossing (faces overlapping in one plane
    excepted). Pairs whose bounding boxes are apart are skipped; the rest go through
    Moeller-Trumbore (:func:`segment_triangle_hits`), inclusively (an edge touching a face
    counts). The pairs whose boxes overlap come from one sort-and-sweep (:func:`hcvis._checks.sweep.candidate_pairs`).
    """
    edges = np.unique(np.sort(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    a, b = v[edges[:, 0]], v[edges[:, 1]]
    t0, t1, t2 = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
    scale = float(np.ptp(v, axis=0).max())
    slack = 1e-9 * scale
    e_lo, e_hi = np.minimum(a, b) - slack, np.maximum(a, b) + slack
    f_lo = np.minimum(np.minimum(t0, t1), t2)
    f_hi = np.maximum(np.maximum(t0, t1), t2)
    e1, e2 = t1 - t0, t2 - t0
    eps = 1e-9
    n_edges = len(edges)
    best = None
    # edges and faces in one sweep; the edge-face pairs whose boxes overlap are tested
    lower = np.concatenate([e_lo, f_lo])
    upper = np.concatenate([e_hi, f_hi])
    for p, q in candidate_pairs(lower, upper):
        mixed = (p < n_edges) & (q >= n_edges)
        ei, fi = p[mixed], q[mixed] - n_edges
        shares = np.zeros(ei.size, dtype=bool)
        for k in range(3):
            shares |= (tri[fi, k] == edges[ei, 0]) | (tri[fi, k] == edges[ei, 1])
        ei, fi = ei[~shares], fi[~shares]
        if ei.size == 0:
            continue
        d = b[ei] - a[ei]
        hit, _, _, t = segment_triangle_hits(a[ei], d, t0[fi], e1[fi], e2[fi], slack=eps,
                                             t_slack=eps, min_det=1e-14 * scale**3)
        if hit.any():
            # the first hit in (edge, face) order, as the block-by-block search found it
            hits = np.flatnonzero(hit)
            k = int(hits[np.lexsort((fi[hits], ei[hits]))[0]])
            key = (int(ei[k]), int(fi[k]))
            if best is None or key < best[0]:
                best = (key, a[ei[k]] + t[k] * d[k])
    if best is None:
        return None
    (edge, face), point = best
    return (int(edges[edge, 0]), int(edges[edge, 1])), face, point
