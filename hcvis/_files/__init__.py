"""File formats behind hcvis.io: OBJ, meshes, points, cages, scene and field files, the VTK guard, text parsing and atomic writes."""
