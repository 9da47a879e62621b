# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Exploring harmonic coordinates with hcvis
#
# Compute the harmonic coordinates of a cage, look at one of them, bind a mesh, pose
# the cage and read what the pose did to the mesh. Open it as a notebook with
# `jupytext --to notebook examples/explore.py` (or Jupyter's Jupytext plugin); the
# tests run it with nbclient and pyvista's static backend.

# %%
import numpy as np
import pyvista as pv

import hcvis
from hcvis import examples

pv.set_jupyter_backend("static")  # a picture per plot: works on any notebook server

# %% [markdown]
# ## A cage and its coordinates
# The built-in `figure` example: a 34-vertex cage around a figure, and a triangle mesh
# of the figure. A cage shows what it is, and so does a field.

# %%
example = examples.load("figure")
cage = example.cage
cage

# %%
field = hcvis.harmonic_field(cage, level=7)
field

# %% [markdown]
# The coordinate of vertex 0 (the top of the head) as the window and `hcvis render`
# draw it: colour map, isolines, the cage and its handles.

# %%
field.plot(vertex=0, window_size=(800, 600))

# %% [markdown]
# One coordinate as plain pyvista data: an `ImageData` with that coordinate as its
# active scalars, for any pyvista filter (here the 0.5 isoline).

# %%
grid = field.coordinate_grid(5)
half = grid.contour([0.5])
print(grid.active_scalars_name, f"range {np.nanmin(grid.active_scalars):.3f} "
      f"to {np.nanmax(grid.active_scalars):.3f}; the 0.5 isoline has {half.n_points} points")

# %% [markdown]
# ## Bind a mesh and pose the cage
# Binding reads each mesh point's coordinates off the grid once; a pose is then a
# matrix product.

# %%
deformer = hcvis.Deformer(field, example.mesh)
deformer

# %%
moved = example.moved_vertices          # the example's pose: the arm raised
posed_points = deformer.deform(moved)
print(f"{deformer.n_points} points; the furthest moved "
      f"{np.abs(posed_points - deformer.points).max():.3f} cage units")

# %%
deformer.plot(moved=moved, vertex=10, mesh_colouring="angle_distortion",
              window_size=(800, 600))

# %% [markdown]
# ## What the pose did to the mesh
# `deformed_mesh` carries the distortion: how far each point moved, each triangle's
# area ratio and its angle change.

# %%
posed = deformer.deformed_mesh(moved)
print(deformer.last_distortion.line())
worst = int(np.nanargmax(posed.cell_data["angle_distortion"]))
print(f"the most distorted triangle is {worst}: its angles changed by up to "
      f"{posed.cell_data['angle_distortion'][worst]:.1f} degrees, its area x"
      f"{posed.cell_data['area_ratio'][worst]:.2f}")
