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
from typing import TYPE_CHECKING, Any, Iterator

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._typing import LABEL_BOUNDARY, LABEL_INSIDE, LABEL_OUTSIDE, ProgressCallback
from .cage import Cage
from .grid import DEFAULT_LEVEL, MARGIN_CELLS, MAX_LEVEL, check_level, make_grid  # noqa: F401 (the field API too)
from ._engine.diagnostics import CORRECTION_BOUNDS, Diagnostics
from .errors import FileFormatError, HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from ._engine.lattice import Lattice
    from ._engine.store import NodeStore

__all__ = [
    "LABEL_OUTSIDE",
    "LABEL_BOUNDARY",
    "LABEL_INSIDE",
    "MARGIN_CELLS",
    "FAMILIES",
    "CoordinateField",
    "HarmonicField",
    "Diagnostics",
    "CORRECTION_BOUNDS",
    "harmonic_field",
    "coordinate_field",
    "make_grid",
    "check_level",
    "check_family",
]

#: Coordinate families known to :func:`coordinate_field` (``--family`` on the command line).
FAMILIES = ("harmonic", "mean-value", "green")


def check_family(family: str) -> str:
    """``family`` when it is one of :data:`FAMILIES`; HcvisInputError naming them otherwise."""
    if family not in FAMILIES:
        raise HcvisInputError(
            f"unknown coordinate family {family!r}: choose one of {', '.join(FAMILIES)}"
        )
    return family

class CoordinateField:
    """Generalised barycentric coordinates of a cage, sampled on a grid.

    Not made directly: use :func:`harmonic_field` or :func:`coordinate_field`, or
    :meth:`load`. Subclasses set ``family`` and implement :meth:`weights`.

    Attributes
    ----------
    cage : Cage
    grid : pyvista.ImageData
        With ``point_data["label"]`` and, while the dense (n_points, N) float64 array
        is at most ``DENSE_GRID_MAX_BYTES``, ``point_data["coordinates"]``; larger 3D
        fields give their coordinates one at a time (:meth:`coordinate`) or by node
        (:meth:`node_values`).
    level : int
    family : str
    """

    family: str = ""

    def __init__(self, cage: Cage, grid: "pv.ImageData", level: int) -> None:
        self.cage = cage
        self._grid = grid
        self.level = int(level)
        grid.field_data["family"] = np.array([self.family])
        grid.field_data["level"] = np.array([self.level])
        grid.field_data["cage_vertices"] = np.asarray(cage.vertices)
        if cage.faces is not None:
            grid.field_data["cage_faces"] = np.asarray(cage.faces)

    # -- the coordinates ------------------------------------------------------------
    @property
    def grid(self) -> "pv.ImageData":
        """The grid (see the class docstring)."""
        return self._grid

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
        return float(self._grid.spacing[0])

    def coordinate(self, index: int) -> NDArray[np.float64]:
        """(n_points,) float: coordinate ``index`` at every grid node (NaN outside)."""
        index = self._check_vertex_index(index)
        return np.asarray(self.grid.point_data["coordinates"][:, index])

    def _check_vertex_index(self, index: object) -> int:
        """``index`` as an int if it names a cage vertex, else HcvisInputError."""
        if isinstance(index, (bool, np.bool_)) or not isinstance(index, (int, np.integer)):
            raise HcvisInputError(f"a cage vertex index is a whole number, got {index!r}")
        if not 0 <= index < self.n_vertices:
            raise HcvisInputError(
                f"cage vertex {index} does not exist: the cage has vertices 0 to "
                f"{self.n_vertices - 1}"
            )
        return int(index)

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

    def grid_geometry(self) -> tuple[NDArray[np.float64], float, NDArray[np.int64]]:
        """(origin (dim,) float, spacing float, dims (dim,) int): where the grid's nodes
        are, without making its coordinate arrays (:attr:`grid` may build them)."""
        grid = self._grid
        dim = self.dim
        return (
            np.asarray(grid.origin, dtype=np.float64)[:dim],
            float(grid.spacing[0]),
            np.asarray(grid.dimensions, dtype=np.int64)[:dim],
        )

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

    def negative_fraction(self, index: int | None = None) -> float:
        """Fraction of inside grid nodes where a coordinate is below -1e-12 (mean value
        and Green coordinates go negative in concave cages; harmonic ones never do).

        Parameters
        ----------
        index : int, optional
            One cage vertex; by default any coordinate counts.
        """
        values = np.asarray(self.grid.point_data["coordinates"])
        values = values[~np.isnan(values[:, 0])]
        if index is not None:
            values = values[:, [index]]
        if len(values) == 0:
            return 0.0
        return float(np.mean((values < -1e-12).any(axis=1)))

    def inside(self, points: ArrayLike) -> NDArray[np.bool_]:
        """(M,) bool: which points are inside the cage or on it."""
        return ~np.isnan(self.weights(points)[:, 0])

    def _points(self, points: ArrayLike) -> NDArray[np.float64]:
        """Check ``points`` and return them as (M, dim) float64 (see Cage.as_points)."""
        return self.cage.as_points(points)

    # -- checks ---------------------------------------------------------------------
    def _node_blocks(self) -> Iterator[tuple[NDArray[np.float64], NDArray[np.float64]]]:
        """Yield (node positions (m, dim), values (m, N) float64) over the known nodes."""
        values = np.asarray(self.grid.point_data["coordinates"])
        inside = ~np.isnan(values[:, 0])
        yield np.asarray(self.grid.points)[inside][:, : self.dim], values[inside]

    def diagnostics(self, points: ArrayLike | None = None) -> Diagnostics:
        """Partition-of-unity and linear-reproduction errors, and the coordinate range.

        Parameters
        ----------
        points : (M, dim) float, optional
            Where to check; by default every inside grid node (read in blocks).
        """
        if points is None:
            pou = lin = 0.0
            low, high, count = np.inf, -np.inf, 0
            for pts, values in self._node_blocks():
                if len(values) == 0:
                    continue
                pou = max(pou, float(np.abs(values.sum(axis=1) - 1.0).max()))
                lin = max(lin, float(np.abs(values @ self.cage.vertices - pts).max()))
                low, high = min(low, float(values.min())), max(high, float(values.max()))
                count += len(values)
            if count == 0:
                return Diagnostics(0.0, 0.0, float("nan"), float("nan"), 0, **self._solve_figures())
            return Diagnostics(pou, lin, low, high, count, **self._solve_figures())
        else:
            pts = self._points(points)
            values = self.weights(pts)
            keep = ~np.isnan(values[:, 0])
            values, pts = values[keep], pts[keep]
        if len(values) == 0:
            return Diagnostics(0.0, 0.0, float("nan"), float("nan"), 0, **self._solve_figures())
        pou = float(np.abs(values.sum(axis=1) - 1.0).max())
        lin = float(np.abs(values @ self.cage.vertices - pts).max())
        return Diagnostics(pou, lin, float(values.min()), float(values.max()), len(values),
                           **self._solve_figures())

    def solve_diagnostics(self) -> Diagnostics:
        """The solve's figures alone, cheap (nothing is read off the grid): the
        ``raw_`` errors, ``correction``, ``residual`` and ``correction_bound`` of
        :meth:`diagnostics`; the figures of the points are NaN, ``n_points`` 0."""
        nan = float("nan")
        return Diagnostics(nan, nan, nan, nan, 0, **self._solve_figures())

    def _solve_figures(self) -> dict[str, float]:
        """The :class:`Diagnostics` figures of the solve that made the field (none here)."""
        return {}

    # -- files ----------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str], *, progress: ProgressCallback | None = None) -> None:
        """Write the field (grid, arrays and cage) atomically.

        ``.vti`` (VTK XML image, the whole (n_points, N) array at once) or ``.vtkhdf``
        (VTK's HDF5 image, written a slab at a time, only the chunks inside the cage:
        the format for large 3D fields, see docs/3d.md). ParaView opens both.
        """
        from ._files.atomic import atomic_write_vtk, check_writable

        path = os.fspath(path)
        ext = os.path.splitext(path)[1].lower()
        try:
            check_writable(path)  # a missing folder, a read-only file: the caller's input
        except OSError as exc:
            raise HcvisInputError(f"{path}: {exc.strerror}") from None
        if ext == ".vtkhdf":
            self._save_vtkhdf(path, progress)
            return
        if ext != ".vti":
            raise HcvisInputError(f"{path}: a field is saved as .vti or .vtkhdf, not {ext or 'no extension'}")
        atomic_write_vtk(self._dense_grid(), path)

    def _dense_grid(self) -> "pv.ImageData":
        """The grid with every array, for a ``.vti`` file."""
        return self.grid

    def _save_vtkhdf(self, path: str, progress: ProgressCallback | None) -> None:
        raise HcvisInputError(f"{path}: only harmonic fields are saved as .vtkhdf; use .vti")

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> "CoordinateField":
        """Read a field written by :meth:`save` (any family).

        Raises
        ------
        hcvis.FileFormatError
            If the file is missing, not a VTK image, or not an hcvis field.
        """
        from ._files.field_read import read_vti_field
        from ._files.text import check_regular_file, shown_path, shown_value

        path = os.fspath(path)
        check_regular_file(path)  # names a folder, a FIFO, a missing file as such
        ext = os.path.splitext(path)[1].lower()
        if ext not in (".vti", ".vtkhdf"):
            raise FileFormatError(
                f"{shown_path(path)}: a field file is a .vti or .vtkhdf written by 'hcvis "
                f"compute', not {shown_value(ext) if ext else 'a file without extension'}"
            )
        if path.lower().endswith(".vtkhdf"):
            field = HarmonicField._load_vtkhdf(path)
            if cls is not CoordinateField and not isinstance(field, cls):
                raise FileFormatError(f"{path}: holds a harmonic field, not a {cls.family!r} one")
            return field
        grid, family, cage, level = read_vti_field(path, green_faces=_green_faces)
        path = shown_path(path)
        field_class = _field_class(family, path)
        if cls is not CoordinateField and not issubclass(field_class, cls):
            raise FileFormatError(f"{path}: holds a {family!r} field, not a {cls.family!r} one")
        return field_class._from_grid(cage, grid, level)

    @classmethod
    def _from_grid(cls, cage: Cage, grid: "pv.ImageData", level: int) -> "CoordinateField":
        """Rebuild a field from a loaded grid (subclasses rebuild their caches here)."""
        raise NotImplementedError

    # -- notebooks: one coordinate as pyvista data, plots, representations ----------
    def coordinate_grid(self, index: int) -> "pv.ImageData":
        """Coordinate ``index`` on a copy of the grid's geometry, as active scalars.

        Plain pyvista code works on it (``grid.contour([0.5])``, ``grid.plot()``, a
        slice in 3D). The point array is named ``"coordinate INDEX"``; nodes outside
        the cage are NaN. ``"label"`` is carried over.

        Parameters
        ----------
        index : int
            The cage vertex.

        Returns
        -------
        pyvista.ImageData
            The grid's dimensions, origin and spacing; ``point_data["coordinate INDEX"]``
            (n_points,) float64, the active scalars.
        """
        import pyvista as pv

        values = self.coordinate(index)
        grid = self._grid
        out = pv.ImageData(dimensions=grid.dimensions, origin=grid.origin, spacing=grid.spacing)
        out.point_data["label"] = grid.point_data["label"]
        name = f"coordinate {int(index)}"
        out.point_data[name] = np.asarray(values, dtype=np.float64)
        out.set_active_scalars(name)
        return out

    def plot(
        self,
        vertex: int = 0,
        *,
        mesh: "pv.DataSet | ArrayLike | None" = None,
        moved: ArrayLike | None = None,
        cmap: str | None = None,
        isolines: "int | list[float] | None" = None,
        mode: str | None = None,
        mesh_colouring: str | None = None,
        plotter: "pv.BasePlotter | None" = None,
        show: bool = True,
        **pyvista_kwargs: Any,
    ) -> Any:
        """Draw coordinate ``vertex`` as ``hcvis render`` and the window draw it.

        The colour map with isolines, the cage and its handles, and a mesh (deformed
        when ``moved`` is given), through :class:`hcvis.scene.Scene` (pyvista's
        ``DataSet.plot`` convention, :mod:`hcvis.plotting`).

        Parameters
        ----------
        vertex : int
            The cage vertex whose coordinate is drawn.
        mesh : pyvista.DataSet or (M, dim) float, keyword-only, optional
        moved : (N, dim) float, keyword-only, optional
            A moved cage: the mesh and the field are drawn deformed by it.
        cmap, isolines, mode, mesh_colouring : keyword-only, optional
            View settings as for ``hcvis render`` (``isolines``: a count or the
            values; ``mode``: ``"coordinate"``, ``"dominant"`` or ``"pou-error"``).
        plotter : pyvista.BasePlotter, keyword-only, optional
            Draw on it and return it (not shown).
        show : bool, keyword-only
            False: return the new plotter without showing it.
        **pyvista_kwargs
            ``pv.Plotter`` options (``off_screen``, ``window_size``, ``notebook``, ...)
            and ``Plotter.show`` options (``jupyter_backend``, ``screenshot``, ...).

        Returns
        -------
        What ``Plotter.show`` returns, or the plotter (``show=False``, or ``plotter``).

        Examples
        --------
        >>> import hcvis
        >>> field = hcvis.harmonic_field(hcvis.Cage([[0, 0], [1, 0], [0, 1]]), level=4)
        >>> pl = field.plot(vertex=1, off_screen=True, show=False)
        >>> pl.close()
        """
        from .plotting import plot_field

        return plot_field(self, vertex=vertex, mesh=mesh, moved=moved, cmap=cmap,
                          isolines=isolines, mode=mode, mesh_colouring=mesh_colouring,
                          plotter=plotter, show=show, **pyvista_kwargs)

    @property
    def nbytes(self) -> int:
        """Bytes held by the field's coordinate values (the grid's arrays)."""
        return int(sum(np.asarray(array).nbytes for array in self._grid.point_data.values()))

    def _n_stored_values(self) -> int:
        """How many coordinate values a full :meth:`diagnostics` reads."""
        return int(self._grid.n_points) * self.n_vertices

    #: Fields with at most this many stored values show their diagnostics in a notebook
    #: (reading them takes well under a second); larger ones say how to ask for them.
    REPR_DIAGNOSTICS_MAX_VALUES = 20_000_000

    def _summary(self) -> list[tuple[str, str]]:
        from ._html import format_bytes

        dims = " x ".join(str(int(d)) for d in self._grid.dimensions[: self.dim])
        rows = [
            ("family", self.family), ("dimension", f"{self.dim}D"),
            ("vertices", str(self.n_vertices)), ("level", str(self.level)),
            ("grid", f"{dims} nodes, spacing {self.spacing:.4g}"),
            ("memory", format_bytes(self.nbytes)),
        ]
        if self._n_stored_values() <= self.REPR_DIAGNOSTICS_MAX_VALUES:
            d = self.diagnostics()
            rows += [
                ("partition of unity error", f"{d.partition_of_unity_error:.2e}"),
                ("linear reproduction error", f"{d.linear_reproduction_error:.2e}"),
                ("coordinate range", f"{d.min_coordinate:.3g} to {d.max_coordinate:.3g}"
                                     f" over {d.n_points} inside nodes"),
            ]
        else:
            rows.append(("diagnostics", "large field: field.diagnostics() reads them"))
        return rows

    def __repr__(self) -> str:
        from ._html import format_bytes

        dims = " x ".join(str(int(d)) for d in self._grid.dimensions[: self.dim])
        return (f"{type(self).__name__}({self.family}, {self.dim}D, {self.n_vertices} vertices, "
                f"level {self.level}, grid {dims}, {format_bytes(self.nbytes)})")

    def _repr_html_(self) -> str:
        from ._html import html_table

        return html_table(f"hcvis.{type(self).__name__}", self._summary())


def _green_faces(cage: Cage) -> tuple[int, NDArray[np.float64]]:
    """(F, the face vectors) of a Green field's cage, for the file's checks."""
    from .green import face_count, face_vectors

    return face_count(cage), face_vectors(cage)


def _field_class(family: str, path: str = "") -> type[CoordinateField]:
    if family == "harmonic":
        return HarmonicField
    if family == "mean-value":
        from .mean_value import MeanValueField

        return MeanValueField
    if family == "green":
        from .green import GreenField

        return GreenField
    where = f"{path}: " if path else ""
    raise FileFormatError(f"{where}unknown coordinate family {family!r}")


class HarmonicField(CoordinateField):
    """Harmonic coordinates (DeRose & Meyer 2006; Joshi et al. 2007) on a grid.

    Made by :func:`harmonic_field`. The boundary is placed where the cage really cuts
    the grid (ghost-value scheme of Gibou et al. 2002), so coordinates converge at
    second order, reproduce linear functions exactly at the nodes, and stay in [0, 1].

    The coordinates live in a lean store (:mod:`hcvis._engine.store`: the nodes inside the cage
    and on it, float32 by default in 3D); every row read (:meth:`weights`,
    :meth:`node_values`, :meth:`coordinate`, ``grid``) is corrected in float64 so that
    partition of unity and linear reproduction hold to 1e-12.
    """

    family = "harmonic"

    def __init__(
        self, cage: Cage, grid: "pv.ImageData", level: int, *, _lattice: "Lattice | None" = None
    ) -> None:
        super().__init__(cage, grid, level)
        if _lattice is None:
            from ._engine.lattice import Lattice

            _lattice = Lattice.from_grid(cage, grid)
        self._lattice = _lattice
        self._dense_done = "coordinates" in grid.point_data
        from ._engine.store import FIGURES_KEY, SolveFigures

        store = _lattice.store
        # a loaded field keeps its solve's figures (the loader recomputes the others
        # from the stored rows, which were clipped already); a new one saves them
        kept = (SolveFigures.from_array(grid.field_data[FIGURES_KEY])
                if FIGURES_KEY in grid.field_data else None)
        if kept is not None:
            store.figures = kept
        elif store.figures is not None:
            grid.field_data[FIGURES_KEY] = store.figures.as_array()

    @property
    def store(self) -> "NodeStore":
        """The :class:`hcvis._engine.store.NodeStore` holding the coordinates."""
        return self._lattice.store

    @property
    def grid(self) -> "pv.ImageData":
        grid = self._grid
        if not self._dense_done:
            self._dense_done = True
            store = self.store
            if store.dim == 2 or 8 * store.n_points * store.n_vertices <= DENSE_GRID_MAX_BYTES:
                grid.point_data["coordinates"] = store.dense()
        return grid

    def _dense_grid(self) -> "pv.ImageData":
        """The grid with the store's raw values (its precision), so a loaded field reads
        back exactly the same store (and the same corrected rows)."""
        import pyvista as pv

        grid = self._grid
        out = pv.ImageData(dimensions=grid.dimensions, origin=grid.origin, spacing=grid.spacing)
        out.field_data.update(grid.field_data)
        out.point_data["label"] = grid.point_data["label"]
        store = self.store
        dense = np.full((store.n_points, self.n_vertices), np.nan, dtype=store.dtype)
        dense[store.node_ids] = store.values
        out.point_data["coordinates"] = dense
        return out

    def _node_blocks(self) -> Iterator[tuple[NDArray[np.float64], NDArray[np.float64]]]:
        for ids, rows in self.store.blocks():
            yield self.store.positions(ids), rows

    def coordinate(self, index: int) -> NDArray[np.float64]:
        return self.store.column(self._check_vertex_index(index))

    def _solve_figures(self) -> dict[str, float]:
        store = self.store
        figures = store.figures
        if figures is None:
            return {}
        return {
            "raw_partition_of_unity_error": figures.raw_partition_of_unity_error,
            "raw_linear_reproduction_error": figures.raw_linear_reproduction_error,
            "correction": figures.correction,
            "residual": figures.residual,
            "correction_bound": CORRECTION_BOUNDS[
                "float32" if store.dtype == np.float32 else "float64"],
        }

    def _save_vtkhdf(self, path: str, progress: ProgressCallback | None) -> None:
        from ._files.field_file import write_field

        write_field(path, self.store, np.asarray(self._grid.point_data["label"]),
                    family=self.family, level=self.level,
                    cage_vertices=self.cage.vertices, cage_faces=self.cage.faces,
                    progress=progress)

    @classmethod
    def _load_vtkhdf(cls, path: str) -> "HarmonicField":
        from ._engine.lattice import Lattice
        from ._files.field_read import read_vtkhdf_field

        grid, cage, level, store = read_vtkhdf_field(path)
        return cls(cage, grid, level, _lattice=Lattice.from_store(cage, store))

    @classmethod
    def _from_grid(cls, cage: Cage, grid: "pv.ImageData", level: int) -> "HarmonicField":
        return cls(cage, grid, level)

    def weights(self, points: ArrayLike) -> NDArray[np.float64]:
        return self._lattice.interpolate(self._points(points))

    def cell_kinds(self) -> NDArray[np.int8]:
        return self._lattice.cell_kinds()

    def node_values(self, node_ids: ArrayLike) -> NDArray[np.float64]:
        """(..., N) float64 for ``node_ids`` of any shape: the store's rows, corrected in
        float64 (partition of unity and linear reproduction to rounding); NaN outside."""
        return self.store.rows(np.asarray(node_ids, dtype=np.int64))


#: ``field.grid`` of a 3D field carries the dense (n_points, N) float64 ``coordinates``
#: array up to this size (level 6 with 162 vertices: 0.43 GB; 2D grids always do); above
#: it, read coordinates one at a time (``field.coordinate(i)``) or by node
#: (``field.node_values(ids)``).
DENSE_GRID_MAX_BYTES = 1 << 30

def harmonic_field(
    cage: Cage | ArrayLike,
    *,
    level: int = DEFAULT_LEVEL,
    solver: str = "auto",
    precision: str | None = None,
    memory_limit: float | None = None,
    output: str | None = None,
    client: Any = None,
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
    precision : {"float32", "float64"}, keyword-only
        How the coordinates are stored. Default float32 in 3D (half the memory; each
        row read is corrected in float64, see :class:`HarmonicField`), float64 in 2D.
    memory_limit : float, keyword-only
        Bytes the computation may use at most (default: what the machine, the cgroup
        and the address-space limit leave); the solver's blocks are sized to fit.
    output : str, keyword-only
        The file the field will be saved to, so that the memory check counts the write.
    client : dask.distributed.Client, keyword-only
        Solve the column blocks on this cluster's workers (3D; each worker rebuilds the
        matrix from the cage and level, see :mod:`hcvis._engine.dask`). The result equals the
        in-process solve. Blocks too large to return (Dask config
        ``hcvis.zarr-threshold``) go through a zarr store made beside ``output``.
        Default: in-process, no Dask needed.
    progress : callable, keyword-only
        ``progress(fraction, stage)`` is called between stages; it may raise
        :class:`hcvis.Cancelled` to stop.

    Returns
    -------
    HarmonicField

    Raises
    ------
    hcvis.ResourceError
        Before any work, if the estimate (store, solver, blocks, file write) does not fit
        in the memory available; the message names the largest level that does.
    """
    from ._engine.lattice import solve_harmonic
    from ._engine.memory import check_field
    from ._engine.solvers import check_method

    check_method(solver)
    if not isinstance(cage, Cage):
        cage = Cage(cage)
    level = check_level(level, cage.dim)
    if precision is None:
        precision = "float32" if cage.dim == 3 else "float64"
    if precision not in ("float32", "float64"):
        raise HcvisInputError(f"precision must be float32 or float64, got {precision!r}")
    dtype = np.float32 if precision == "float32" else np.float64
    plan = check_field(cage, level, itemsize=np.dtype(dtype).itemsize, output=output,
                       memory_limit=None if memory_limit is None else int(memory_limit))
    grid = make_grid(cage, level)
    column_solver = None
    if client is not None:
        if cage.dim != 3:
            raise HcvisInputError("a Dask client solves 3D fields; 2D fields solve in-process")
        from ._engine.dask import dask_column_solver

        column_solver = dask_column_solver(client, cage, level, output=output)
    lattice = solve_harmonic(cage, grid, solver=solver, progress=progress, dtype=dtype,
                             block=plan.block if cage.dim == 3 else None,
                             column_solver=column_solver)
    return HarmonicField(cage, grid, level, _lattice=lattice)


def coordinate_field(
    cage: Cage | ArrayLike,
    *,
    family: str = "harmonic",
    level: int = DEFAULT_LEVEL,
    progress: ProgressCallback | None = None,
) -> CoordinateField:
    """A field of the chosen coordinate ``family``: ``"harmonic"``, ``"mean-value"`` or
    ``"green"`` (Green coordinates, :mod:`hcvis.green`: the grid holds the vertex
    coordinates, ``point_data["face_coordinates"]`` the face ones)."""
    if not isinstance(cage, Cage):
        cage = Cage(cage)
    family = check_family(family)
    if family == "mean-value":
        from .mean_value import mean_value_field

        return mean_value_field(cage, level=level, progress=progress)
    if family == "green":
        from .green import green_field

        return green_field(cage, level=level, progress=progress)
    return harmonic_field(cage, level=level, progress=progress)
