"""The cage: a closed polygon in 2D or a closed triangle surface in 3D.

A :class:`Cage` is immutable once made and always valid: every invalid input raises
:class:`hcvis.CageError` with a message that says what is wrong and where.
Vertex ``i`` of the input is coordinate ``i`` of every field computed from the cage.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._checks.polygon import format_point
from ._checks.polygon import validate_polygon
from ._checks.surface import validate_surface
from .errors import CageError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

__all__ = ["Cage"]


class Cage:
    """A closed cage.

    Parameters
    ----------
    vertices : (N, 2) or (N, 3) float
        Cage vertex positions. ``(N, 2)`` without ``faces`` is a closed polygon
        (the last vertex joins the first; clockwise or counter-clockwise).
        ``(N, 3)`` needs ``faces``.
    faces : (F, 3) int, optional
        Triangles of a closed, manifold, consistently oriented surface (3D only).
        A surface oriented inward everywhere is flipped, not refused.

    Raises
    ------
    hcvis.CageError
        If the cage is invalid; the message names the problem and where it is.

    Examples
    --------
    >>> import hcvis
    >>> cage = hcvis.Cage([[0, 0], [1, 0], [0, 1]])
    >>> cage.n_vertices, cage.dim
    (3, 2)
    """

    __slots__ = ("_vertices", "_faces", "_flipped")

    def __init__(self, vertices: ArrayLike, faces: ArrayLike | None = None) -> None:
        v = _real_array(vertices, "cage vertices")
        if v.ndim != 2 or v.shape[1] not in (2, 3):
            raise CageError(
                f"cage vertices must have shape (N, 2) or (N, 3), got {v.shape}"
            )
        bad = np.flatnonzero(~np.isfinite(v).all(axis=1))
        if bad.size:
            raise CageError(
                f"cage vertex {bad[0]} has a non-finite coordinate {format_point(v[bad[0]])}"
                + (f" ({bad.size} such vertices)" if bad.size > 1 else "")
            )
        check_coordinate_range(v, "cage vertex")
        self._flipped = False
        if faces is None:
            if v.shape[1] != 2:
                raise CageError(
                    "a 3D cage needs faces: Cage(vertices, faces) with faces of shape (F, 3)"
                )
            validate_polygon(v)
            self._faces = None
        else:
            if v.shape[1] != 3:
                raise CageError(
                    f"faces are given, so vertices must have shape (N, 3), got {v.shape}"
                )
            f, flipped = validate_surface(v, faces)
            self._faces = f
            self._faces.setflags(write=False)
            self._flipped = flipped
        v.setflags(write=False)
        self._vertices = v

    # -- properties -----------------------------------------------------------------
    @property
    def vertices(self) -> NDArray[np.float64]:
        """(N, dim) float: the rest positions of the cage vertices (read-only)."""
        return self._vertices

    @property
    def faces(self) -> NDArray[np.int64] | None:
        """(F, 3) int: triangles of a 3D cage (outward oriented), ``None`` in 2D."""
        return self._faces

    @property
    def triangles(self) -> NDArray[np.int64]:
        """(F, 3) int: :attr:`faces` of a 3D cage, for code that has checked ``dim == 3``.

        Raises ``ValueError`` for a 2D cage (a polygon has no faces).
        """
        if self._faces is None:
            raise ValueError("a 2D cage (a polygon) has no faces")
        return self._faces

    @property
    def dim(self) -> int:
        """2 for a polygon, 3 for a triangle surface."""
        return 2 if self._faces is None else 3

    @property
    def n_vertices(self) -> int:
        """N, the number of cage vertices (and of coordinates)."""
        return int(self._vertices.shape[0])

    @property
    def edges(self) -> NDArray[np.int64]:
        """(E, 2) int: the polygon's edges ``(i, i + 1 mod N)`` in 2D, unique edges in 3D."""
        if self._faces is None:
            i = np.arange(self.n_vertices)
            return np.stack([i, (i + 1) % self.n_vertices], axis=1)
        e = np.sort(self._faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        return np.unique(e, axis=0)

    @property
    def flipped(self) -> bool:
        """True if a 3D cage was given inward-oriented and its faces were flipped."""
        return self._flipped

    @property
    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lower, upper): (dim,) float corners of the axis-aligned bounding box."""
        return self._vertices.min(axis=0), self._vertices.max(axis=0)

    @property
    def signed_area(self) -> float:
        """Signed area of a 2D polygon (positive when counter-clockwise)."""
        if self.dim != 2:
            raise AttributeError("signed_area is defined for 2D cages only")
        centred = self._vertices - self._vertices.mean(axis=0)  # no cancellation far out
        x, y = centred[:, 0], centred[:, 1]
        return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))

    def moved(self, moved_vertices: ArrayLike) -> NDArray[np.float64]:
        """Check and return moved vertex positions for this cage.

        Parameters
        ----------
        moved_vertices : (N, dim) float

        Returns
        -------
        (N, dim) float64 array (a new array).

        Raises
        ------
        hcvis.CageError
            If the shape differs from the cage's or a coordinate is not finite.
        """
        m = _real_array(moved_vertices, "moved cage vertices")
        if m.shape != self._vertices.shape:
            raise CageError(
                f"the moved cage has {m.shape[0] if m.ndim else 0} vertices of shape "
                f"{m.shape[1:]}, the rest cage {self.n_vertices} of dimension {self.dim}: "
                f"they must match, vertex for vertex"
            )
        bad = np.flatnonzero(~np.isfinite(m).all(axis=1))
        if bad.size:
            raise CageError(f"moved cage vertex {bad[0]} has a non-finite coordinate")
        check_coordinate_range(m, "moved cage vertex", sizes=False)
        return m

    def as_points(self, points: ArrayLike) -> NDArray[np.float64]:
        """Check points against this cage's dimension and return them as (M, dim) float64.

        Parameters
        ----------
        points : (M, 2) or (M, 3) float, or one point (2,) / (3,)
            For a 2D cage a third column is allowed if it is zero (a ``z = 0`` mesh).

        Raises
        ------
        hcvis.HcvisInputError
            For a wrong shape, a non-zero z with a 2D cage, or a non-finite coordinate.
        """
        from .errors import HcvisInputError

        if np.iscomplexobj(points):
            raise HcvisInputError("points are complex numbers: give real coordinates")
        try:
            p = np.asarray(points, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise HcvisInputError(f"points are not an array of numbers: {exc}") from None
        if p.ndim == 1 and p.shape[0] in (2, 3):
            p = p[None, :]
        if p.ndim != 2 or p.shape[1] not in (2, 3):
            raise HcvisInputError(f"points must have shape (M, 2) or (M, 3), got {p.shape}")
        if self.dim == 2 and p.shape[1] == 3:
            scale = float(np.ptp(self._vertices, axis=0).max())
            if np.any(np.abs(p[:, 2]) > 1e-9 * scale):
                raise HcvisInputError("the cage is 2D (z = 0) but some points have z != 0")
            p = p[:, :2]
        elif self.dim == 3 and p.shape[1] == 2:
            raise HcvisInputError("the cage is 3D: points must have shape (M, 3)")
        if not np.isfinite(p).all():
            bad = int(np.flatnonzero(~np.isfinite(p).all(axis=1))[0])
            raise HcvisInputError(f"point {bad} has a non-finite coordinate")
        return np.ascontiguousarray(p)

    # -- plotting (pyvista's convention: plotting is imported only when asked for) ----
    def plot(
        self,
        *,
        mesh: "pv.DataSet | ArrayLike | None" = None,
        moved: ArrayLike | None = None,
        vertex: int | None = None,
        plotter: "pv.BasePlotter | None" = None,
        show: bool = True,
        **pyvista_kwargs: Any,
    ) -> Any:
        """Draw the cage, its handles and a mesh as ``hcvis render`` and the window do.

        Parameters
        ----------
        mesh : pyvista.DataSet or (M, dim) float, keyword-only, optional
        moved : (N, dim) float, keyword-only, optional
            Moved vertex positions: the moved cage is drawn over the rest cage.
        vertex : int, keyword-only, optional
            The vertex whose handle is highlighted.
        plotter : pyvista.BasePlotter, keyword-only, optional
            Draw on it and return it (not shown).
        show : bool, keyword-only
            False: return the new plotter without showing it.
        **pyvista_kwargs
            ``pv.Plotter`` options (``off_screen``, ``window_size``, ...) and
            ``Plotter.show`` options (``jupyter_backend``, ``screenshot``, ...).

        Returns
        -------
        What ``Plotter.show`` returns, or the plotter (see :mod:`hcvis.plotting`).
        """
        from .plotting import plot_cage

        return plot_cage(self, mesh=mesh, moved=moved, vertex=vertex, plotter=plotter,
                         show=show, **pyvista_kwargs)

    # -- dunder ---------------------------------------------------------------------
    def _summary(self) -> list[tuple[str, str]]:
        from ._html import format_point

        lower, upper = self.bounds
        rows = [("dimension", f"{self.dim}D"), ("vertices", str(self.n_vertices))]
        if self._faces is None:
            area = self.signed_area
            rows.append(("kind", "closed polygon, "
                         + ("counter-clockwise" if area > 0 else "clockwise")))
            rows.append(("area", f"{abs(area):.4g}"))
        else:
            rows.append(("kind", "closed triangle surface"
                         + (" (given inward, flipped)" if self._flipped else "")))
            rows.append(("faces", str(len(self._faces))))
        rows.append(("bounds", f"{format_point(lower)} to {format_point(upper)}"))
        return rows

    def __repr__(self) -> str:
        from ._html import format_point

        lower, upper = self.bounds
        kind = "polygon" if self._faces is None else f"surface, {len(self._faces)} faces"
        return (f"Cage({self.dim}D {kind}, {self.n_vertices} vertices, "
                f"bounds {format_point(lower)} to {format_point(upper)})")

    def _repr_html_(self) -> str:
        from ._html import html_table

        return html_table("hcvis.Cage", self._summary())

    def __eq__(self, other: Any) -> bool:
        if not isinstance(other, Cage):
            return NotImplemented
        if self.dim != other.dim or self.n_vertices != other.n_vertices:
            return False
        if not np.array_equal(self._vertices, other._vertices):
            return False
        if self._faces is None:
            return True
        return other._faces is not None and np.array_equal(self._faces, other._faces)

    __hash__ = None  # type: ignore[assignment]


#: Largest coordinate magnitude accepted: products of two coordinates (areas, squared
#: lengths) stay far from overflow.
MAX_COORDINATE = 1e150
#: Smallest cage size accepted, absolute and relative to its distance from the origin
#: (below that the vertices cannot be told apart in float64, or products underflow).
MIN_SIZE = 1e-150
MIN_RELATIVE_SIZE = 1e-12


def _real_array(values: ArrayLike, what: str) -> NDArray[np.float64]:
    """``values`` as float64, refusing complex numbers (whose imaginary part would go)."""
    if np.iscomplexobj(values):
        raise CageError(f"{what} are complex numbers: give real coordinates")
    try:
        return np.array(values, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise CageError(f"{what} are not an array of numbers: {exc}") from None


def check_coordinate_range(v: NDArray[np.float64], what: str, *, sizes: bool = True) -> None:
    """Raise :class:`CageError` if finite coordinates ``v`` (N, dim) are out of range.

    Too large: beyond ``MAX_COORDINATE``. Too small (``sizes``): the bounding box's
    largest side below ``MIN_SIZE``, or below ``MIN_RELATIVE_SIZE`` times the largest
    coordinate (a cage of size 1e-10 at 1e8 is one point in float64).
    """
    if v.size == 0:
        return
    magnitude = np.abs(v).max(axis=1)
    big = np.flatnonzero(magnitude > MAX_COORDINATE)
    if big.size:
        i = int(big[0])
        raise CageError(
            f"{what} {i} has a coordinate too large ({magnitude[i]:.3g}): coordinates "
            f"must lie within +-{MAX_COORDINATE:.0e}; rescale the cage"
        )
    if not sizes or len(v) < 2:
        return
    size = float((v.max(axis=0) - v.min(axis=0)).max())
    if size == 0.0:
        return  # "all vertices at one point": the geometry check says so
    largest = float(magnitude.max())
    if size < MIN_SIZE or size < MIN_RELATIVE_SIZE * largest:
        raise CageError(
            f"the cage is too small ({size:.3g} across"
            + (f", at {largest:.3g} from the origin" if size >= MIN_SIZE else "")
            + "): float64 cannot resolve it; rescale or move it towards the origin"
        )

