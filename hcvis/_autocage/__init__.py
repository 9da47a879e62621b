"""The stages of hcvis.make_cage: voxels, simplification, fitting."""
