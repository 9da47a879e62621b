"""The numerical method behind hcvis.field: the lattice and its 2D/3D geometry backends, solvers, multigrid, the node store, memory and limits, Dask, rasterising."""
