"""Actors on any pyvista plotter: the painters' base, the 2D and 3D painters, slices, the camera, mesh colouring and the field cache (no Qt)."""
