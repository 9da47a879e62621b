"""Reference harmonic coordinates from a method that shares no code with hcvis.

Command (run from the repository root; about a minute in 2D, a few minutes in 3D):

    pip install scikit-fem triangle tetgen
    python3 scripts/make_reference.py            # writes tests/data/reference_2d.npz,
                                                 # reference_2d_convex.npz, reference_3d.npz
    python3 scripts/make_reference.py --only 2d  # one of them

A conforming quadratic (P2) finite-element solve of Laplace's equation, one column per
cage vertex, on an unstructured mesh of the cage's interior: Triangle (2D, graded towards
the cage's vertices) or TetGen (3D), assembled and probed by scikit-fem, the Dirichlet
values set at every boundary degree of freedom from the cage's own definition (linear
along each edge, barycentric on each face). Nothing of hcvis is imported: the cages are
written out below, inside tests are done here, and the tests only read the stored values.

Each file holds ``vertices`` (N, d), ``faces`` (3D), ``points`` (M, d) strictly inside
the cage, ``weights`` (M, N) at those points from the finer of two meshes, and
``reference_error`` (the largest difference at the points between that mesh and one with
four times the largest element area (2D) / volume (3D): an upper estimate of the reference's own
error, since P2 converges at third order away from the corners), plus ``n_dofs`` and the
meshing switches, so a test can tell its margin.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "tests", "data")

#: 2D: a non-convex polygon, no edge parallel to a grid axis and no round coordinate, so
#: grid arms cross it everywhere; a notch (reflex vertex 4) and a second reflex vertex 7.
POLYGON = np.array([
    [0.031, 0.072], [0.547, -0.113], [1.012, 0.118], [0.902, 0.463],
    [0.561, 0.517], [0.884, 0.861], [0.437, 1.034], [0.297, 0.611],
    [0.102, 0.883], [-0.072, 0.424],
])

#: 2D, convex: an irregular heptagon (second order is expected everywhere but next to its
#: vertices; the non-convex POLYGON's reflex vertex limits the order, see the tests).
CONVEX_POLYGON = np.array([
    [0.043, 0.017], [0.611, -0.083], [1.044, 0.236], [1.117, 0.702],
    [0.741, 1.047], [0.237, 0.969], [-0.061, 0.512],
])

#: 3D: a cube's 8 corners moved and turned (no face parallel to a grid plane: arm
#: crossings on every face), 12 outward triangles; 8 vertices, so the store's row
#: correction (4 constraints) has freedom and cannot hide a wrong solve.
_CUBE = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=float)
_JITTER = np.array([
    [0.04, -0.03, 0.02], [-0.05, 0.02, 0.03], [0.03, 0.06, -0.02], [-0.02, -0.04, 0.05],
    [0.05, 0.03, -0.04], [-0.03, -0.05, -0.03], [0.02, 0.04, 0.06], [-0.06, 0.01, -0.02],
])
_FACES = np.array([
    [0, 2, 1], [1, 2, 3],   # z = 0 (outward -z)
    [4, 5, 6], [5, 7, 6],   # z = 1
    [0, 1, 4], [1, 5, 4],   # y = 0
    [2, 6, 3], [3, 6, 7],   # y = 1
    [0, 4, 2], [2, 4, 6],   # x = 0
    [1, 3, 5], [3, 7, 5],   # x = 1
])


def _rotation(ax: float, ay: float, az: float) -> np.ndarray:
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


POLYHEDRON = (_CUBE - 0.5 + _JITTER) @ _rotation(0.31, -0.47, 0.23).T + [0.13, -0.07, 0.05]
POLYHEDRON_FACES = _FACES


# -- geometry of the cages (the script's own, no hcvis) --------------------------------
def polygon_values(points: np.ndarray, polygon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boundary values at points on the polygon: (N columns) linear along the nearest edge.

    Returns the (M, N) values and the (M,) distance to that edge (~0 on the boundary).
    """
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    d = b - a
    s = np.clip(np.einsum("mnk,nk->mn", points[:, None, :] - a, d) / np.einsum("nk,nk->n", d, d),
                0.0, 1.0)
    foot = a + s[:, :, None] * d
    dist = np.linalg.norm(points[:, None, :] - foot, axis=2)
    edge = dist.argmin(axis=1)
    m = np.arange(len(points))
    values = np.zeros((len(points), len(polygon)))
    t = s[m, edge]
    values[m, edge] += 1.0 - t
    values[m, (edge + 1) % len(polygon)] += t
    return values, dist[m, edge]


def polygon_inside(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd rule, crossings of a ray towards +x."""
    x, y = points[:, 0:1], points[:, 1:2]
    a = polygon[None, :, :]
    b = np.roll(polygon, -1, axis=0)[None, :, :]
    straddles = (a[..., 1] > y) != (b[..., 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a[..., 0] + (y - a[..., 1]) * (b[..., 0] - a[..., 0]) / (b[..., 1] - a[..., 1])
    return (np.sum(straddles & (xc > x), axis=1) % 2) == 1


def face_values(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray):
    """Boundary values at points on the polyhedron: barycentric on the nearest face.

    Returns (M, N) values and the (M,) distance to that face's plane (~0 on the boundary).
    """
    tri = vertices[faces]  # (F, 3, 3)
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    normal = np.cross(e1, e2)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    rel = points[:, None, :] - tri[None, :, 0]
    height = np.einsum("mfk,fk->mf", rel, normal)
    flat = rel - height[..., None] * normal
    # barycentric (u, v) of the projection: [e1 e2] [u v]^T = flat
    g = np.stack([np.stack([np.einsum("fk,fk->f", e1, e1), np.einsum("fk,fk->f", e1, e2)], -1),
                  np.stack([np.einsum("fk,fk->f", e2, e1), np.einsum("fk,fk->f", e2, e2)], -1)], -2)
    rhs = np.stack([np.einsum("mfk,fk->mf", flat, e1), np.einsum("mfk,fk->mf", flat, e2)], -1)
    uv = np.linalg.solve(g[None], rhs[..., None])[..., 0]
    lam = np.concatenate([1 - uv.sum(-1, keepdims=True), uv], axis=-1)  # (M, F, 3)
    outside_by = np.maximum(0, -lam).sum(-1)
    score = np.abs(height) + outside_by
    face = score.argmin(axis=1)
    m = np.arange(len(points))
    values = np.zeros((len(points), len(vertices)))
    np.add.at(values, (np.repeat(m, 3), faces[face].ravel()), lam[m, face].ravel())
    return values, score[m, face]


def polyhedron_inside(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Winding number (sum of the faces' solid angles, van Oosterom & Strackee) ~ 1."""
    r = vertices[faces][None] - points[:, None, None, :]  # (M, F, 3, 3)
    n = np.linalg.norm(r, axis=-1)
    a, b, c = r[:, :, 0], r[:, :, 1], r[:, :, 2]
    na, nb, nc = n[..., 0], n[..., 1], n[..., 2]
    num = np.einsum("mfk,mfk->mf", a, np.cross(b, c))
    den = (na * nb * nc + np.einsum("mfk,mfk->mf", a, b) * nc
           + np.einsum("mfk,mfk->mf", b, c) * na + np.einsum("mfk,mfk->mf", c, a) * nb)
    return np.abs(2 * np.arctan2(num, den).sum(axis=1) / (4 * np.pi)) > 0.5


# -- the finite-element solve ----------------------------------------------------------
def solve_p2(mesh, element, boundary_values, points: np.ndarray) -> tuple[np.ndarray, int]:
    """P2 solution of every column at ``points`` (M, d): ((M, N) values, n_dofs)."""
    from skfem import Basis, BilinearForm
    from skfem.helpers import dot, grad

    @BilinearForm
    def laplace(u, v, _):
        return dot(grad(u), grad(v))

    basis = Basis(mesh, element)
    K = laplace.assemble(basis).tocsr()
    boundary = basis.get_dofs().flatten()
    values, dist = boundary_values(basis.doflocs[:, boundary].T)
    assert dist.max() < 1e-9, f"a boundary dof is {dist.max():.1e} off the cage"
    interior = np.setdiff1d(np.arange(basis.N), boundary)
    X = np.zeros((basis.N, values.shape[1]))
    X[boundary] = values
    rhs = -(K[interior][:, boundary] @ values)
    try:
        from sksparse.cholmod import cholesky

        X[interior] = cholesky(sp.csc_matrix(K[interior][:, interior]))(rhs)
    except ImportError:
        X[interior] = spla.splu(sp.csc_matrix(K[interior][:, interior])).solve(rhs)
    probes = basis.probes(points.T)
    return np.asarray(probes @ X), int(basis.N)


def mesh_2d(max_area: float, grade: float, polygon: np.ndarray):
    """Triangle mesh of ``polygon``: quality 30 degrees, area at most ``max_area``, graded
    towards the vertices (area at most (grade * distance)^2 near each, and at least 1e-10)."""
    import triangle
    from skfem import MeshTri

    n = len(polygon)
    segments = np.column_stack([np.arange(n), (np.arange(n) + 1) % n])
    t = triangle.triangulate({"vertices": polygon, "segments": segments}, f"pq30a{max_area:.3e}")
    for _ in range(30):
        centre = t["vertices"][t["triangles"]].mean(axis=1)
        r = np.linalg.norm(centre[:, None, :] - polygon[None], axis=2).min(axis=1)
        want = np.clip((grade * r) ** 2, 1e-10, max_area)
        tri = t["vertices"][t["triangles"]]
        e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        if np.all(area <= want * 1.01):
            break
        t = triangle.triangulate({"vertices": t["vertices"], "triangles": t["triangles"],
                                  "segments": t.get("segments", segments),
                                  "triangle_max_area": want}, "rpq30a")
    return MeshTri(t["vertices"].T, t["triangles"].T)


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(M,) distance from each point to the nearest of the segments a-b ((E, 3) each)."""
    d = b - a
    s = np.clip(np.einsum("mek,ek->me", points[:, None, :] - a, d) / np.einsum("ek,ek->e", d, d),
                0.0, 1.0)
    return np.linalg.norm(points[:, None, :] - (a + s[..., None] * d), axis=2).min(axis=1)


def mesh_3d(max_volume: float, rounds: int):
    """TetGen mesh of POLYHEDRON (radius-edge ratio 1.4, volume at most ``max_volume``),
    then ``rounds`` of refinement of the tetrahedra within two of their diameters of a
    cage edge (where the boundary data has its kinks, and the solution its singular
    gradient): a mesh graded towards the edges."""
    import tetgen
    from skfem import MeshTet

    tg = tetgen.TetGen(POLYHEDRON, POLYHEDRON_FACES.astype(np.int32))
    nodes, elems, *_ = tg.tetrahedralize(switches=f"pq1.4a{max_volume:.3e}Q")
    mesh = MeshTet(np.asarray(nodes, float).T, np.asarray(elems, np.int64).T)
    edges = np.unique(np.sort(np.concatenate([POLYHEDRON_FACES[:, [0, 1]],
                                              POLYHEDRON_FACES[:, [1, 2]],
                                              POLYHEDRON_FACES[:, [2, 0]]]), axis=1), axis=0)
    a, b = POLYHEDRON[edges[:, 0]], POLYHEDRON[edges[:, 1]]
    for _ in range(rounds):
        corners = mesh.p[:, mesh.t].transpose(1, 2, 0)  # (4, T, 3)
        centre = corners.mean(axis=0)
        size = np.max([np.linalg.norm(corners[i] - corners[j], axis=1)
                       for i in range(4) for j in range(i + 1, 4)], axis=0)
        marked = np.flatnonzero(_segment_distance(centre, a, b) < 2 * size)
        mesh = mesh.refined(marked)
    return mesh


def sample_points(inside, lower, upper, count: int, boundary_distance, min_distance: float,
                  rng) -> np.ndarray:
    """``count`` random points inside, at least ``min_distance`` from the boundary."""
    out = []
    while sum(len(p) for p in out) < count:
        p = rng.uniform(lower, upper, size=(4 * count, len(lower)))
        p = p[inside(p)]
        p = p[boundary_distance(p) >= min_distance]
        out.append(p)
    return np.concatenate(out)[:count]


def make_2d(rng, polygon=POLYGON) -> dict:
    from skfem import ElementTriP2

    points = sample_points(lambda p: polygon_inside(p, polygon), polygon.min(0), polygon.max(0),
                           120, lambda p: polygon_values(p, polygon)[1], 0.02, rng)
    results = []
    for max_area, grade in ((1e-4, 0.05), (2.5e-5, 0.025)):
        mesh = mesh_2d(max_area, grade, polygon)
        w, n = solve_p2(mesh, ElementTriP2(), lambda x: polygon_values(x, polygon), points)
        print(f"2D: {mesh.t.shape[1]} triangles, {n} P2 dofs", file=sys.stderr)
        results.append((w, n, f"pq30a{max_area:g}, graded {grade}"))
    (coarse, _, _), (fine, n_dofs, switches) = results
    return {"vertices": polygon, "points": points, "weights": fine,
            "reference_error": np.abs(fine - coarse).max(), "n_dofs": n_dofs,
            "mesh": switches}


def make_3d(rng) -> dict:
    from skfem import ElementTetP2

    inside = lambda p: polyhedron_inside(p, POLYHEDRON, POLYHEDRON_FACES)  # noqa: E731
    dist = lambda p: face_values(p, POLYHEDRON, POLYHEDRON_FACES)[1]  # noqa: E731
    points = sample_points(inside, POLYHEDRON.min(0), POLYHEDRON.max(0), 120, dist, 0.03, rng)
    results = []
    for max_volume in (8e-5, 2e-5):
        mesh = mesh_3d(max_volume, rounds=3)
        w, n = solve_p2(mesh, ElementTetP2(),
                        lambda x: face_values(x, POLYHEDRON, POLYHEDRON_FACES), points)
        print(f"3D: {mesh.t.shape[1]} tetrahedra, {n} P2 dofs", file=sys.stderr)
        results.append((w, n, f"tetgen pq1.4a{max_volume:g}, 3 rounds towards the edges"))
    (coarse, _, _), (fine, n_dofs, switches) = results
    return {"vertices": POLYHEDRON, "faces": POLYHEDRON_FACES, "points": points,
            "weights": fine, "reference_error": np.abs(fine - coarse).max(), "n_dofs": n_dofs,
            "mesh": switches}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=("2d", "2d_convex", "3d"))
    args = parser.parse_args(argv)
    os.makedirs(OUT, exist_ok=True)
    for name, make in (("2d", make_2d), ("2d_convex", lambda rng: make_2d(rng, CONVEX_POLYGON)),
                       ("3d", make_3d)):
        if args.only not in (None, name):
            continue
        start = time.perf_counter()
        data = make(np.random.default_rng(19))
        w = data["weights"]
        print(f"{name}: {len(data['points'])} points, reference error {data['reference_error']:.2e}, "
              f"partition of unity {np.abs(w.sum(1) - 1).max():.1e}, "
              f"linear reproduction {np.abs(w @ data['vertices'] - data['points']).max():.1e}, "
              f"{time.perf_counter() - start:.0f} s", file=sys.stderr)
        np.savez_compressed(os.path.join(OUT, f"reference_{name}.npz"), **data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
