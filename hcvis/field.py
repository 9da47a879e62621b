"""Coordinate fields on a regular grid: harmonic coordinates (and other families).

A field holds, for every node of a :class:`pyvista.ImageData` grid around the cage,
the N generalised barycentric coordinates of that node (one per cage vertex), and reads
them off at arbitrary points with :meth:`CoordinateField.weights`.

Grid layout (see ``DESIGN.md``)
-------------------------------
* square (2D) or cubic (3D) cells of side ``spacing``; ``2**level`` cells along the
  longest side of the cage's bounding box, plus a margin of ``MARGIN_CELLS`` cells on
  every side. 2D grids have dimensions ``(nx, ny, 1)`` (the z = 0 slice).
* ``grid.point_data["coordinates"]`` : (n_points, N) float64. Coordinate i of each node;
  NaN at nodes outside the cage.
* ``grid.point_data["label"]`` : (n_points,) uint8, one of

  - ``LABEL_OUTSIDE`` (0): the node is outside the cage;
  - ``LABEL_BOUNDARY`` (1): the node is on the cage, or inside it with a grid arm to a
    neighbour that crosses the cage (the nodes whose equations see the boundary);
  - ``LABEL_INSIDE`` (2): every other inside node.
* ``grid.field_data``: ``"family"``, ``"level"``, ``"cage_vertices"`` (and
  ``"cage_faces"`` in 3D), so a saved field carries its cage.
* Point order is x-fastest: ``values.reshape(grid.dimensions, order="F")``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._typing import LABEL_BOUNDARY, LABEL_INSIDE, LABEL_OUTSIDE, ProgressCallback
from .cage import Cage
from .errors import FileFormatError, HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = [
    "LABEL_OUTSIDE",
    "LABEL_BOUNDARY",
    "LABEL_INSIDE",
    "MARGIN_CELLS",
    "FAMILIES",
    "CoordinateField",
    "HarmonicField",
    "Diagnostics",
    "harmonic_field",
    "coordinate_field",
    "make_grid",
    "check_level",
]

MARGIN_CELLS = 2
#: Coordinate families known to :func:`coordinate_field` (``--family`` on the command line).
FAMILIES = ("harmonic", "mean-value")

def make_grid(cage: Cage, level: int, *, margin: int = MARGIN_CELLS) -> "pv.ImageData":
    """An empty grid for ``cage`` at ``level``: ``2**level`` cells along the longest side.

    Parameters
    ----------
    cage : Cage
    level : int
        1 <= level <= 14 (2D) or 1 <= level <= 9 (3D).
    margin : int, keyword-only
        Cells added on every side of the bounding box (at least 2).

    Returns
    -------
    pyvista.ImageData with ``dimensions`` ``(nx, ny, 1)`` in 2D, ``(nx, ny, nz)`` in 3D,
    square cells of side ``spacing = longest_side / 2**level``, and no arrays yet.
    """
    import pyvista as pv

    level = check_level(level, cage.dim)
    if margin < 2:
        raise ValueError(f"margin must be at least 2 cells, got {margin}")
    lower, upper = cage.bounds
    extent = upper - lower
    spacing = float(extent.max()) / 2**level
    cells = np.ceil(extent / spacing - 1e-9).astype(int) + 2 * margin
    # the lower corner of the bounding box is a node at every level, so the grids of
    # successive levels are nested (every node of level S is a node of level S + 1)
    origin = lower - margin * spacing
    dims = cells + 1
    if cage.dim == 2:
        dims3 = (int(dims[0]), int(dims[1]), 1)
        origin3 = (float(origin[0]), float(origin[1]), 0.0)
        spacing3 = (spacing, spacing, spacing)
    else:
        dims3 = tuple(int(d) for d in dims)
        origin3 = tuple(float(o) for o in origin)
        spacing3 = (spacing, spacing, spacing)
    return pv.ImageData(dimensions=dims3, origin=origin3, spacing=spacing3)


def check_level(level: int, dim: int) -> int:
    """``level`` as an int, or :class:`hcvis.HcvisInputError` if it is not a whole number
    in 1..14 (2D, ``dim == 2``) or 1..9 (3D)."""
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)):
        raise HcvisInputError(f"level must be a whole number, got {level!r}")
    top = 14 if dim == 2 else 9
    if not 1 <= int(level) <= top:
        raise HcvisInputError(
            f"level must be between 1 and {top} for a {dim}D cage, got {level}"
        )
    return int(level)


@dataclass(frozen=True)
class Diagnostics:
    """How well a field satisfies the properties coordinates must have.

    Attributes
    ----------
    partition_of_unity_error : float
        max |sum_i h_i(p) - 1| over the checked points.
    linear_reproduction_error : float
        max |sum_i h_i(p) C_i - p| over the checked points (in cage units).
    min_coordinate, max_coordinate : float
        Smallest and largest coordinate seen (harmonic: within [0, 1]).
    n_points : int
        How many inside points were checked.
    """

    partition_of_unity_error: float
    linear_reproduction_error: float
    min_coordinate: float
    max_coordinate: float
    n_points: int

    def as_dict(self) -> dict[str, float]:
        return {
            "partition_of_unity_error": self.partition_of_unity_error,
            "linear_reproduction_error": self.linear_reproduction_error,
            "min_coordinate": self.min_coordinate,
            "max_coordinate": self.max_coordinate,
            "n_points": self.n_points,
        }


class CoordinateField:
    """Generalised barycentric coordinates of a cage, sampled on a grid.

    Not made directly: use :func:`harmonic_field` or :func:`coordinate_field`, or
    :meth:`load`. Subclasses set ``family`` and implement :meth:`weights`.

    Attributes
    ----------
    cage : Cage
    grid : pyvista.ImageData
        With ``point_data["coordinates"]`` (n_points, N) and ``point_data["label"]``.
    level : int
    family : str
    """

    family: str = ""

    def __init__(self, cage: Cage, grid: "pv.ImageData", level: int) -> None:
        self.cage = cage
        self.grid = grid
        self.level = int(level)
        grid.field_data["family"] = np.array([self.family])
        grid.field_data["level"] = np.array([self.level])
        grid.field_data["cage_vertices"] = np.asarray(cage.vertices)
        if cage.faces is not None:
            grid.field_data["cage_faces"] = np.asarray(cage.faces)

    # -- the coordinates ------------------------------------------------------------
    @property
    def n_vertices(self) -> int:
        """N: the number of cage vertices, one coordinate each."""
        return self.cage.n_vertices

    @property
    def dim(self) -> int:
        return self.cage.dim

    @property
    def spacing(self) -> float:
        """Side of a grid cell, in cage units."""
        return float(self.grid.spacing[0])

    def coordinate(self, index: int) -> NDArray[np.float64]:
        """(n_points,) float: coordinate ``index`` at every grid node (NaN outside)."""
        if not 0 <= index < self.n_vertices:
            raise IndexError(f"cage vertex {index} does not exist (N = {self.n_vertices})")
        return np.asarray(self.grid.point_data["coordinates"][:, index])

    def weights(self, points: ArrayLike) -> NDArray[np.float64]:
        """Coordinates of arbitrary points.

        Parameters
        ----------
        points : (M, 2) or (M, 3) float
            In 2D a third column must be zero (points of a ``z = 0`` mesh).

        Returns
        -------
        (M, N) float64. Row m holds h_0(p_m) .. h_{N-1}(p_m); NaN rows for points
        outside the cage. Points on the cage get its boundary values.
        """
        raise NotImplementedError

    def cell_kinds(self) -> NDArray[np.int8] | None:
        """How :meth:`weights` behaves in each grid cell, or None if not known.

        Returns
        -------
        (n_cells,) int8 or None
            Over the grid's cells, x-fastest (cell ``(i, j, k)`` at
            ``i + (nx - 1) * (j + (ny - 1) * k)``): :data:`hcvis._typing.CELL_MULTILINEAR` where the
            weights of every point of the cell are exactly the multilinear blend of the
            cell's corner nodes, ``CELL_OUTSIDE`` where every point of the cell is
            outside the cage (NaN weights), ``CELL_OTHER`` elsewhere (cells the cage
            cuts). ``None`` for a family whose weights are not read off the grid (mean
            value coordinates are evaluated in closed form). The deformer uses it to bind
            the points of whole cells without evaluating their weights.
        """
        return None

    def node_values(self, node_ids: ArrayLike) -> NDArray[np.float64]:
        """(K, N) float64: the coordinates stored at grid nodes ``node_ids`` (K,) int
        (flat, x-fastest); NaN rows at nodes outside the cage."""
        return np.asarray(self.grid.point_data["coordinates"], dtype=np.float64)[
            np.asarray(node_ids, dtype=np.int64)
        ]

    def inside(self, points: ArrayLike) -> NDArray[np.bool_]:
        """(M,) bool: which points are inside the cage or on it."""
        return ~np.isnan(self.weights(points)[:, 0])

    def _points(self, points: ArrayLike) -> NDArray[np.float64]:
        """Check ``points`` and return them as (M, dim) float64 (see Cage.as_points)."""
        return self.cage.as_points(points)

    # -- checks ---------------------------------------------------------------------
    def diagnostics(self, points: ArrayLike | None = None) -> Diagnostics:
        """Partition-of-unity and linear-reproduction errors, and the coordinate range.

        Parameters
        ----------
        points : (M, dim) float, optional
            Where to check; by default every inside grid node.
        """
        if points is None:
            values = np.asarray(self.grid.point_data["coordinates"])
            inside = ~np.isnan(values[:, 0])
            values = values[inside]
            pts = np.asarray(self.grid.points)[inside][:, : self.dim]
        else:
            pts = self._points(points)
            values = self.weights(pts)
            keep = ~np.isnan(values[:, 0])
            values, pts = values[keep], pts[keep]
        if len(values) == 0:
            return Diagnostics(0.0, 0.0, float("nan"), float("nan"), 0)
        pou = float(np.abs(values.sum(axis=1) - 1.0).max())
        lin = float(np.abs(values @ self.cage.vertices - pts).max())
        return Diagnostics(pou, lin, float(values.min()), float(values.max()), len(values))

    # -- files ----------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the field (grid, arrays and cage) to a ``.vti`` file, atomically."""
        from ._atomic import atomic_write_vtk

        path = os.fspath(path)
        if not path.lower().endswith(".vti"):
            raise HcvisInputError(f"{path}: a field is saved as .vti")
        atomic_write_vtk(self.grid, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> "CoordinateField":
        """Read a field written by :meth:`save` (any family).

        Raises
        ------
        hcvis.FileFormatError
            If the file is missing, not a VTK image, or not an hcvis field.
        """
        import pyvista as pv

        path = os.fspath(path)
        if not os.path.exists(path):
            raise FileFormatError(f"{path}: no such file")
        try:
            grid = pv.read(path)
        except Exception as exc:  # VTK raises many things on garbage
            raise FileFormatError(f"{path}: not a readable VTK image ({exc})") from None
        if not isinstance(grid, pv.ImageData):
            raise FileFormatError(f"{path}: not a VTK image (.vti) but {type(grid).__name__}")
        for key in ("family", "level", "cage_vertices"):
            if key not in grid.field_data:
                raise FileFormatError(f"{path}: not an hcvis field (no {key!r} in field data)")
        for key in ("coordinates", "label"):
            if key not in grid.point_data:
                raise FileFormatError(f"{path}: not an hcvis field (no {key!r} point array)")
        family = str(grid.field_data["family"][0])
        faces = grid.field_data["cage_faces"] if "cage_faces" in grid.field_data else None
        try:
            cage = Cage(np.asarray(grid.field_data["cage_vertices"]), faces)
        except HcvisInputError as exc:
            raise FileFormatError(f"{path}: the stored cage is invalid: {exc}") from None
        level = int(grid.field_data["level"][0])
        coords = grid.point_data["coordinates"]
        if coords.ndim != 2 or coords.shape[1] != cage.n_vertices:
            raise FileFormatError(
                f"{path}: 'coordinates' has shape {coords.shape}, expected "
                f"(n_points, {cage.n_vertices})"
            )
        field_class = _field_class(family, path)
        if cls is not CoordinateField and not issubclass(field_class, cls):
            raise FileFormatError(f"{path}: holds a {family!r} field, not a {cls.family!r} one")
        return field_class._from_grid(cage, grid, level)

    @classmethod
    def _from_grid(cls, cage: Cage, grid: "pv.ImageData", level: int) -> "CoordinateField":
        """Rebuild a field from a loaded grid (subclasses rebuild their caches here)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(family={self.family!r}, n_vertices={self.n_vertices}, "
            f"level={self.level}, dimensions={tuple(self.grid.dimensions)})"
        )


def _field_class(family: str, path: str = "") -> type[CoordinateField]:
    if family == "harmonic":
        return HarmonicField
    if family == "mean-value":
        from .mean_value import MeanValueField

        return MeanValueField
    where = f"{path}: " if path else ""
    raise FileFormatError(f"{where}unknown coordinate family {family!r}")


class HarmonicField(CoordinateField):
    """Harmonic coordinates (DeRose & Meyer 2006; Joshi et al. 2007) on a grid.

    Made by :func:`harmonic_field`. The boundary is placed where the cage really cuts
    the grid (ghost-value scheme of Gibou et al. 2002), so coordinates converge at
    second order, reproduce linear functions exactly at the nodes, and stay in [0, 1].
    """

    family = "harmonic"

    def __init__(
        self, cage: Cage, grid: "pv.ImageData", level: int, *, _lattice=None
    ) -> None:
        super().__init__(cage, grid, level)
        if _lattice is None:
            from ._lattice import Lattice

            _lattice = Lattice.from_grid(cage, grid)
        self._lattice = _lattice

    @classmethod
    def _from_grid(cls, cage: Cage, grid: "pv.ImageData", level: int) -> "HarmonicField":
        return cls(cage, grid, level)

    def weights(self, points: ArrayLike) -> NDArray[np.float64]:
        return self._lattice.interpolate(self._points(points))

    def cell_kinds(self) -> NDArray[np.int8]:
        return self._lattice.cell_kinds()

    def node_values(self, node_ids: ArrayLike) -> NDArray[np.float64]:
        return self._lattice.values[np.asarray(node_ids, dtype=np.int64)]


def harmonic_field(
    cage: Cage | ArrayLike,
    *,
    level: int = 8,
    solver: str = "auto",
    progress: ProgressCallback | None = None,
) -> HarmonicField:
    """Compute harmonic coordinates of ``cage`` on a grid.

    Parameters
    ----------
    cage : Cage or (N, 2) float
        A polygon array is turned into a :class:`Cage` (and checked).
    level : int, keyword-only
        ``2**level`` cells along the longest side of the cage's bounding box.
    solver : str, keyword-only
        ``"auto"`` (measured best available), ``"cholmod"`` or ``"superlu"``.
    progress : callable, keyword-only
        ``progress(fraction, stage)`` is called between stages; it may raise
        :class:`hcvis.Cancelled` to stop.

    Returns
    -------
    HarmonicField
    """
    from ._lattice import solve_harmonic

    if not isinstance(cage, Cage):
        cage = Cage(cage)
    level = check_level(level, cage.dim)
    grid = make_grid(cage, level)
    _check_memory(cage, grid, level)
    lattice = solve_harmonic(cage, grid, solver=solver, progress=progress)
    return HarmonicField(cage, grid, level, _lattice=lattice)


def estimate_bytes(cage: Cage, n_points: int) -> int:
    """Rough peak memory (bytes) of :func:`harmonic_field` on a grid of ``n_points`` nodes.

    The stored coordinates (n_points, N) float64, the right-hand sides and the solution
    (at most n_points rows each, N columns), and in 2D the sparse Cholesky factor
    (measured: about 30 entries a row on these grids, 12 bytes an entry). The 3D solver
    checks its own factor or multigrid hierarchy before it starts.
    """
    n = cage.n_vertices
    total = 8 * n * n_points * 3
    if cage.dim == 2:
        total += 12 * 30 * n_points
    return int(total)


def _check_memory(cage: Cage, grid: "pv.ImageData", level: int) -> None:
    from ._solvers3d import available_bytes
    from .errors import ResourceError

    need = estimate_bytes(cage, grid.n_points)
    have = available_bytes()
    if have is None or need <= 0.9 * have:
        return
    fits = level - 1
    while fits > 1 and estimate_bytes(cage, make_grid(cage, fits).n_points) > 0.9 * have:
        fits -= 1
    raise ResourceError(
        f"level {level} needs about {need / 1e9:.1f} GB of memory for "
        f"{grid.n_points:,} grid nodes and {cage.n_vertices} coordinates, but only "
        f"{have / 1e9:.1f} GB are available: use level {fits} or lower"
    )


def coordinate_field(
    cage: Cage | ArrayLike,
    *,
    family: str = "harmonic",
    level: int = 8,
    progress: ProgressCallback | None = None,
) -> CoordinateField:
    """A field of the chosen coordinate ``family`` (``"harmonic"`` or ``"mean-value"``)."""
    if not isinstance(cage, Cage):
        cage = Cage(cage)
    if family == "harmonic":
        return harmonic_field(cage, level=level, progress=progress)
    if family == "mean-value":
        from .mean_value import mean_value_field

        return mean_value_field(cage, level=level, progress=progress)
    raise HcvisInputError(
        f"unknown coordinate family {family!r}: choose one of {', '.join(FAMILIES)}"
    )
