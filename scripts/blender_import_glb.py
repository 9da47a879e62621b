"""Import a .glb into Blender and report its shape keys and animation, as JSON on one line.

Run with Blender's own Python, in the background:

    blender -b --factory-startup --python scripts/blender_import_glb.py -- walk.glb

Prints ``HCVIS-BLENDER {"meshes": [...], ...}``: for every mesh object its vertex count,
its shape keys (Blender makes a "Basis" key for the rest mesh and one key per glTF morph
target), UV layers, and the shape-key action's frame range; then, at the frame of each
keyframe, the largest distance between the evaluated mesh and Basis + that key, which
says whether the animation plays the morph targets as hcvis meant.
"""

import json
import sys

import bpy  # Blender's Python only
import numpy

# Debian 12's Blender 3.4 glTF importer still says numpy.bool, which Debian's numpy 1.24
# removed (AttributeError in set_poly_smoothing): give the importer the alias it expects.
if "bool" not in numpy.__dict__:
    numpy.bool = bool

path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
scene = bpy.context.scene
report = {"file": path, "blender": bpy.app.version_string, "fps": scene.render.fps, "meshes": []}
for obj in scene.objects:
    if obj.type != "MESH":
        continue
    mesh = obj.data
    entry = {"name": obj.name, "vertices": len(mesh.vertices), "polygons": len(mesh.polygons),
             "uv_layers": [uv.name for uv in mesh.uv_layers], "shape_keys": []}
    keys = mesh.shape_keys
    if keys is not None:
        entry["shape_keys"] = [block.name for block in keys.key_blocks]
        action = keys.animation_data.action if keys.animation_data else None
        if action is not None:
            entry["action"] = action.name
            entry["frame_range"] = [float(v) for v in action.frame_range]
            curves = {c.data_path: sorted(k.co[0] for k in c.keyframe_points) for c in action.fcurves}
            entry["keyed_frames"] = curves
            # at each keyed frame where exactly one key is at 1, compare the evaluated mesh
            basis = [v.co.copy() for v in keys.key_blocks[0].data]
            checks = []
            for block in keys.key_blocks[1:]:
                frames = curves.get(f'key_blocks["{block.name}"].value', [])
                for frame in frames:
                    scene.frame_set(int(round(frame)))
                    if abs(block.value - 1.0) > 1e-6:
                        continue
                    others = [b.value for b in keys.key_blocks[1:] if b.name != block.name]
                    if any(abs(v) > 1e-6 for v in others):
                        continue
                    depsgraph = bpy.context.evaluated_depsgraph_get()
                    evaluated = obj.evaluated_get(depsgraph).to_mesh()
                    worst = max(((evaluated.vertices[i].co - block.data[i].co).length
                                 for i in range(len(basis))), default=0.0)
                    obj.evaluated_get(depsgraph).to_mesh_clear()
                    checks.append({"key": block.name, "frame": frame, "largest_difference": worst})
            entry["frame_checks"] = checks
    report["meshes"].append(entry)
print("HCVIS-BLENDER " + json.dumps(report))
