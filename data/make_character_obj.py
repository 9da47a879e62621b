"""Write the 3D OBJ example: a character-like mesh with UVs, its quad cage, a posed cage.

The files look like what Blender's OBJ exporter writes (header comment, ``mtllib``,
``o``, ``v``, ``vt``, ``vn``, ``s``, ``usemtl``, ``f v/vt/vn``), with UV seams: a
vertex on a seam has one ``v`` record and two ``vt`` records, the case that splitting
per face corner gets wrong.

* ``character_mesh.obj``: a T-posed figure (torso, head, two arms, two legs), each part
  a latitude-longitude surface with its own UV island and seam; quads, and triangles at
  the poles; about 2 units tall, feet at y = 0, facing +Z.
* ``character_cage.obj``: a closed box cage of quads around it, unwrapped as a cube
  (UV seams on its edges).
* ``character_posed_cage.obj``: the same cage, its upper right part (+X) raised 30 degrees
  about the shoulder: same records, only ``v`` lines changed.
* ``character_wave_cage.obj``: a third pose, the right arm lowered 25 degrees and the left
  raised 30 (for ``hcvis animate``'s example).
* ``character.mtl``: the material the files name.

Run from the repository's root: ``python3 data/make_character_obj.py [FOLDER]``
(default ``data/3d``).
"""

from __future__ import annotations

import os
import sys

import numpy as np

HEADER = "# Blender 4.1.1\n# www.blender.org\n"
#: (name, centre, radii) of the figure's parts (ellipsoids).
PARTS = (
    ("torso", (0.0, 1.15, 0.0), (0.30, 0.45, 0.17)),
    ("head", (0.0, 1.85, 0.0), (0.15, 0.17, 0.15)),
    ("arm_left", (-0.68, 1.50, 0.0), (0.38, 0.08, 0.08)),
    ("arm_right", (0.68, 1.50, 0.0), (0.38, 0.08, 0.08)),
    ("leg_left", (-0.15, 0.40, 0.0), (0.10, 0.40, 0.10)),
    ("leg_right", (0.15, 0.40, 0.0), (0.10, 0.40, 0.10)),
)
#: The cage box: lower and upper corners, and quads along x, y, z.
CAGE_LOW, CAGE_HIGH, CAGE_QUADS = (-1.15, -0.08, -0.30), (1.15, 2.10, 0.30), (6, 6, 2)
SHOULDER, RAISE_DEGREES = (0.35, 1.5), 30.0


def _fmt(values) -> str:
    return " ".join(f"{v:.6f}" for v in values)


def _ellipsoid(centre, radii, n_lat: int = 14, n_lon: int = 24):
    """Vertices, UVs (with the seam column repeated) and faces of one lat-long part.

    Faces are lists of (vertex, uv) corners; vertex 0 is the bottom pole, the last the
    top pole.
    """
    theta = np.linspace(0, np.pi, n_lat + 1)[1:-1]  # rings, pole to pole (no poles)
    phi = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
    c, r = np.asarray(centre), np.asarray(radii)
    rings = [
        c + r * np.column_stack([np.sin(t) * np.sin(phi), -np.cos(t) * np.ones_like(phi), np.sin(t) * np.cos(phi)])
        for t in theta
    ]
    vertices = np.vstack([c - [0, r[1], 0], *rings, c + [0, r[1], 0]])
    n_ring = len(theta)
    uvs, uv_index = [], {}

    def uv(ring: int, column: int) -> int:  # column n_lon is the seam's second uv
        key = (ring, column)
        if key not in uv_index:
            uv_index[key] = len(uvs)
            uvs.append((column / n_lon, ring / (n_ring + 1)))
        return uv_index[key]

    def vid(ring: int, column: int) -> int:
        return 1 + (ring - 1) * n_lon + column % n_lon

    faces = []
    top = len(vertices) - 1
    for j in range(n_lon):
        faces.append([(0, uv(0, j)), (vid(1, j + 1), uv(1, j + 1)), (vid(1, j), uv(1, j))])
        faces.append([(top, uv(n_ring + 1, j)), (vid(n_ring, j), uv(n_ring, j)),
                      (vid(n_ring, j + 1), uv(n_ring, j + 1))])
    for i in range(1, n_ring):
        for j in range(n_lon):
            faces.append([(vid(i, j), uv(i, j)), (vid(i, j + 1), uv(i, j + 1)),
                          (vid(i + 1, j + 1), uv(i + 1, j + 1)), (vid(i + 1, j), uv(i + 1, j))])
    return vertices, np.array(uvs), faces


def _vertex_normals(vertices, faces):
    normals = np.zeros_like(vertices)
    for face in faces:
        p = vertices[[v for v, _ in face]]
        n = np.zeros(3)
        for k in range(len(p)):
            n += np.cross(p[k] - p[0], p[(k + 1) % len(p)] - p[0])
        for v, _ in face:
            normals[v] += n
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def character_obj() -> str:
    """The mesh file's text: one object, one smooth group, one vn per vertex."""
    parts = [_ellipsoid(c, r) for _, c, r in PARTS]
    lines = [HEADER + "mtllib character.mtl\no Character"]
    v_lines, vt_lines, vn_lines, f_lines = [], [], [], []
    v_base = vt_base = 0
    for (name, _, _), (vertices, uvs, faces) in zip(PARTS, parts):
        normals = _vertex_normals(vertices, faces)
        v_lines += [f"v {_fmt(p)}" for p in vertices]
        vn_lines += [f"vn {n[0]:.4f} {n[1]:.4f} {n[2]:.4f}" for n in normals]
        # each part its own UV island, side by side
        island = [part[0] for part in PARTS].index(name)
        vt_lines += [f"vt {_fmt((0.16 * island + 0.15 * u, w))}" for u, w in uvs]
        f_lines.append(f"usemtl Skin\ns 1\n# part {name}" if not f_lines else f"# part {name}")
        f_lines += ["f " + " ".join(f"{v + 1 + v_base}/{t + 1 + vt_base}/{v + 1 + v_base}" for v, t in face)
                    for face in faces]
        v_base += len(vertices)
        vt_base += len(uvs)
    return "\n".join(lines + v_lines + vt_lines + vn_lines + f_lines) + "\n"


def _box_cage():
    """Vertices (file order) and quads of the cage box's surface grid."""
    low, high, n = np.array(CAGE_LOW), np.array(CAGE_HIGH), np.array(CAGE_QUADS)
    axes = [np.linspace(low[k], high[k], n[k] + 1) for k in range(3)]
    index: dict[tuple[int, int, int], int] = {}
    vertices = []
    for i in range(n[0] + 1):
        for j in range(n[1] + 1):
            for k in range(n[2] + 1):
                if i in (0, n[0]) or j in (0, n[1]) or k in (0, n[2]):
                    index[(i, j, k)] = len(vertices)
                    vertices.append((axes[0][i], axes[1][j], axes[2][k]))
    quads = []  # (face id, corners), outward counter-clockwise
    for axis in range(3):
        a, b = [d for d in range(3) if d != axis]
        for side in (0, n[axis]):
            for s in range(n[a]):
                for t in range(n[b]):
                    corners = []
                    for ds, dt in ((0, 0), (1, 0), (1, 1), (0, 1)):
                        key = [0, 0, 0]
                        key[axis], key[a], key[b] = side, s + ds, t + dt
                        corners.append(index[tuple(key)])
                    # orientation: (a, b, axis) right-handed gives +axis normals
                    right_handed = (a, b) in ((1, 2), (2, 0), (0, 1))
                    if (side > 0) != right_handed:
                        corners = corners[::-1]
                    quads.append((2 * axis + (side > 0), corners))
    return np.array(vertices), quads


def cage_obj(vertices, quads) -> str:
    """The cage file's text: quads with per-face-island UVs (a cube unwrap) and flat vn."""
    lines = [HEADER + "mtllib character.mtl\no Cage"]
    lines += [f"v {_fmt(p)}" for p in vertices]
    vt, vt_index = [], {}
    for face_id, corners in quads:
        for c in corners:
            key = (face_id, c)
            if key not in vt_index:
                vt_index[key] = len(vt)
                p = vertices[c]
                a, b = [d for d in range(3) if d != face_id // 2]
                low, high = np.array(CAGE_LOW), np.array(CAGE_HIGH)
                u = (p[a] - low[a]) / (high[a] - low[a])
                w = (p[b] - low[b]) / (high[b] - low[b])
                vt.append(((face_id % 3) / 3 + u / 3, (face_id // 3) / 2 + w / 2))
    lines += [f"vt {_fmt(t)}" for t in vt]
    normals = [(-1, 0, 0), (1, 0, 0), (0, -1, 0), (0, 1, 0), (0, 0, -1), (0, 0, 1)]
    lines += [f"vn {x:.4f} {y:.4f} {z:.4f}" for x, y, z in normals]
    lines += ["s 0", "usemtl Cage"]
    for face_id, corners in quads:
        lines.append("f " + " ".join(f"{c + 1}/{vt_index[(face_id, c)] + 1}/{face_id + 1}" for c in corners))
    return "\n".join(lines) + "\n"


def raised(vertices, degrees: float = RAISE_DEGREES, side: int = 1) -> np.ndarray:
    """The cage with its upper right part (``side`` -1: left; past the shoulder, above
    the hips) turned up by ``degrees`` about the shoulder (negative: down)."""
    out = np.array(vertices, dtype=np.float64)
    angle = np.radians(degrees) * side
    centre_x = side * SHOULDER[0]
    part = (side * out[:, 0] > SHOULDER[0] + 1e-9) & (out[:, 1] > 1.0)
    x, y = out[part, 0] - centre_x, out[part, 1] - SHOULDER[1]
    out[part, 0] = centre_x + np.cos(angle) * x - np.sin(angle) * y
    out[part, 1] = SHOULDER[1] + np.sin(angle) * x + np.cos(angle) * y
    return out


def write(folder: str) -> list[str]:
    """Write the five files into ``folder``; return their paths."""
    os.makedirs(folder, exist_ok=True)
    vertices, quads = _box_cage()
    rest = cage_obj(vertices, quads)
    posed = cage_obj(raised(vertices), quads)
    # a third pose for 'hcvis animate' (README): right arm down, left arm up
    wave = cage_obj(raised(raised(vertices, -25.0), 30.0, side=-1), quads)
    files = {
        "character_mesh.obj": character_obj(),
        "character_cage.obj": rest,
        "character_posed_cage.obj": posed,
        "character_wave_cage.obj": wave,
        "character.mtl": "# Blender 4.1.1 MTL File\nnewmtl Skin\nKd 0.8 0.6 0.5\nnewmtl Cage\nKd 0.5 0.5 0.5\n",
    }
    paths = []
    for name, text in files.items():
        path = os.path.join(folder, name)
        with open(path, "w", encoding="ascii", newline="\n") as fh:
            fh.write(text)
        paths.append(path)
    return paths


if __name__ == "__main__":
    for written in write(sys.argv[1] if len(sys.argv) > 1 else os.path.join("data", "3d")):
        print(written)
