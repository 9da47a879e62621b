#!/usr/bin/env python3
"""Write the built-in 2D examples (``hcvis.examples``) to ``data/``.

For every example NAME this writes

* ``data/NAME_cage.csv``    the cage, one ``x, y`` a line;
* ``data/NAME_moved.csv``   a sample pose of the cage (for ``hcvis deform --moved``);
* ``data/NAME_outline.csv`` the mesh's outline polygon, one point a line;
* ``data/NAME_mesh.vtp``    the mesh: outline polyline plus triangle fill (z = 0);
* ``data/NAME.json``        a scene file: the cage, the pose and the mesh by relative path.

Run from anywhere: ``python scripts/make_examples.py [--out FOLDER]``.
"""

from __future__ import annotations

import argparse
import os
import sys

import hcvis.examples
from hcvis import io


def main(argv: list[str] | None = None) -> int:
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(here, "..", "data"), help="folder to write")
    args = parser.parse_args(argv)
    out = os.path.normpath(args.out)
    os.makedirs(out, exist_ok=True)
    for name in hcvis.examples.names():
        example = hcvis.examples.load(name)
        io.write_cage(example.cage, os.path.join(out, f"{name}_cage.csv"))
        io.write_points(example.moved_vertices, os.path.join(out, f"{name}_moved.csv"))
        io.write_points(example.outline, os.path.join(out, f"{name}_outline.csv"))
        io.write_mesh(example.mesh, os.path.join(out, f"{name}_mesh.vtp"))
        scene = io.SceneFile(
            cage=example.cage,
            moved_vertices=example.moved_vertices,
            mesh=example.mesh,
            mesh_path=f"{name}_mesh.vtp",
            level=7,
        )
        io.write_scene(os.path.join(out, f"{name}.json"), scene)
        print(f"{name}: {example.cage.n_vertices} cage vertices, {example.mesh.n_points} mesh "
              f"points -- {example.description}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
