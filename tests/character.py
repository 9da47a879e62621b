"""A character-like test model: a T-posed figure (head, torso, arms, legs) and its cage.

Made in code so the 3D pictures can be checked on the kind of asset users bring (a
character standing up +Y, facing +Z, as in OBJ/glTF files) as well as on the airplane.

* :func:`character_mesh` - about 15,000 vertices: a head, a torso, two arms and two
  legs (pyvista spheres and capsules, merged; overlapping parts, as a sculpt before
  remeshing has).
* :func:`character_cage` - a closed triangle cage of 116 vertices: the figure's front
  silhouette (29 vertices, drawn by hand around the parts with a margin) extruded over
  its depth in four layers.
* :func:`raised_arm` - the cage with its right arm (+X) raised by ``degrees`` about the
  shoulder.
"""

from __future__ import annotations

import numpy as np

#: The front silhouette (x, y) of the cage, counter-clockwise, from the left foot.
SILHOUETTE = np.array(
    [
        (-0.33, -0.03), (-0.04, -0.03), (-0.04, 0.45), (0.0, 0.86), (0.04, 0.45),
        (0.04, -0.03), (0.33, -0.03), (0.34, 0.45), (0.36, 0.95), (0.36, 1.30),
        (0.6, 1.38), (1.02, 1.38), (1.02, 1.62), (0.6, 1.62), (0.3, 1.66),
        (0.12, 1.68), (0.2, 1.85), (0.14, 2.03), (-0.14, 2.03), (-0.2, 1.85),
        (-0.12, 1.68), (-0.3, 1.66), (-0.6, 1.62), (-1.02, 1.62), (-1.02, 1.38),
        (-0.6, 1.38), (-0.36, 1.30), (-0.36, 0.95), (-0.34, 0.45),
    ],
    dtype=np.float64,
)
#: The depths (z) of the cage's four layers.
LAYERS = (-0.24, -0.08, 0.08, 0.24)
#: Where the right arm's rotation is centred (x, y).
SHOULDER = (0.36, 1.5)


def character_mesh():
    """A ``pyvista.PolyData`` figure about 2 units tall, feet at y = 0, facing +Z."""
    import pyvista as pv

    head = pv.Sphere(radius=0.16, center=(0.0, 1.82, 0.0), theta_resolution=90, phi_resolution=60)
    torso = pv.Sphere(radius=1.0, center=(0.0, 0.0, 0.0), theta_resolution=70, phi_resolution=50)
    torso.points = np.asarray(torso.points) * [0.28, 0.4, 0.16] + [0.0, 1.25, 0.0]
    parts = [head, torso]
    for side in (-1.0, 1.0):
        parts.append(pv.Capsule(center=(side * 0.58, 1.5, 0.0), direction=(1.0, 0.0, 0.0),
                                radius=0.07, cylinder_length=0.6, resolution=30))
        parts.append(pv.Capsule(center=(side * 0.18, 0.5, 0.0), direction=(0.0, 1.0, 0.0),
                                radius=0.09, cylinder_length=0.8, resolution=30))
    mesh = parts[0].merge(parts[1:]).triangulate().clean()
    mesh.clear_data()
    return mesh


def character_cage():
    """A :class:`hcvis.Cage` around :func:`character_mesh` (116 vertices, 4 layers)."""
    import pyvista as pv

    import hcvis

    outline = SILHOUETTE
    n = len(outline)
    cap = pv.PolyData(np.c_[outline, np.zeros(n)], faces=np.r_[n, np.arange(n)]).triangulate()
    cap_tri = np.asarray(cap.regular_faces)
    o = outline[cap_tri]
    ccw = ((o[:, 1, 0] - o[:, 0, 0]) * (o[:, 2, 1] - o[:, 0, 1])
           - (o[:, 2, 0] - o[:, 0, 0]) * (o[:, 1, 1] - o[:, 0, 1])) > 0
    cap_tri[~ccw] = cap_tri[~ccw][:, ::-1]
    vertices = np.concatenate([np.c_[outline, np.full(n, z)] for z in LAYERS])
    last = (len(LAYERS) - 1) * n
    faces = [tuple(t[::-1]) for t in cap_tri] + [tuple(t + last) for t in cap_tri]
    for layer in range(len(LAYERS) - 1):
        a = layer * n
        for i in range(n):
            j = (i + 1) % n
            faces += [(a + i, a + j, a + j + n), (a + i, a + j + n, a + i + n)]
    return hcvis.Cage(vertices, faces)


def raised_arm(cage, degrees: float = 35.0):
    """(N, 3) float: ``cage``'s vertices with the right arm (x > 0.45) raised."""
    vertices = np.array(cage.vertices, dtype=np.float64)
    angle = np.radians(degrees)
    arm = vertices[:, 0] > 0.45
    xy = vertices[arm, :2] - SHOULDER
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    vertices[arm, :2] = xy @ rotation.T + SHOULDER
    return vertices


def hand_vertex(cage) -> int:
    """The right hand's top front cage vertex (a vertex whose influence is local)."""
    v = cage.vertices
    return int(np.argmax(v[:, 0] + 0.1 * v[:, 1] + 0.01 * v[:, 2]))
