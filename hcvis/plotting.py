"""pyvista's ``.plot()`` convention for hcvis objects, drawn by :class:`hcvis.scene.Scene`.

``field.plot(vertex=3)``, ``cage.plot()`` and ``deformer.plot(moved=...)`` call the
functions here (imported inside those methods, so the numerical core never imports
plotting when nothing is plotted). Each one puts what it is given into a
:class:`hcvis.model.Model` and draws it with the same :class:`~hcvis.scene.Scene` as
``hcvis render`` and the window: the coordinate of one vertex as a colour map with
isolines, the cage and its handles, the mesh (deformed by the moved cage).

Like pyvista's ``DataSet.plot``, the keyword arguments go to ``pv.Plotter(...)``
(``off_screen``, ``window_size``, ``notebook``, ``theme``, ...) and to
``Plotter.show(...)`` (``jupyter_backend``, ``screenshot``, ``cpos``, ``return_viewer``,
...); what ``show`` returns is returned (in a notebook the static backend displays a
picture). ``show=False`` returns the plotter instead, to add to it or show it later; a
``plotter=`` given is drawn on and returned, not shown.
"""

from __future__ import annotations

import inspect
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .errors import HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    import pyvista as pv

    from .cage import Cage
    from .deform import Deformer
    from .field import CoordinateField
    from .model import Model

__all__ = ["plot_cage", "plot_deformer", "plot_field", "plot_model"]


def _split_kwargs(kwargs: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(``pv.Plotter`` options, ``Plotter.show`` options) from pyvista-style keywords."""
    import pyvista as pv

    plotter_names = set(inspect.signature(pv.Plotter.__init__).parameters) - {"self"}
    show_names = set(inspect.signature(pv.Plotter.show).parameters) - {"self", "kwargs"}
    plotter_kwargs = {k: v for k, v in kwargs.items() if k in plotter_names}
    show_kwargs = {k: v for k, v in kwargs.items() if k in show_names and k not in plotter_names}
    unknown = sorted(set(kwargs) - set(plotter_kwargs) - set(show_kwargs))
    if unknown:
        raise HcvisInputError(
            f"unknown plot option(s) {', '.join(unknown)}: pass pv.Plotter or "
            "Plotter.show options (off_screen, window_size, jupyter_backend, screenshot, ...)"
        )
    return plotter_kwargs, show_kwargs


def plot_model(
    model: "Model",
    *,
    plotter: "pv.BasePlotter | None" = None,
    show: bool = True,
    **pyvista_kwargs: Any,
) -> Any:
    """Draw ``model`` with :class:`hcvis.scene.Scene`; show it or return the plotter.

    Parameters
    ----------
    model : hcvis.model.Model
    plotter : pyvista.BasePlotter, keyword-only, optional
        Draw on this plotter and return it (not shown).
    show : bool, keyword-only
        Show the new plotter (``Plotter.show``) and return what that returns; False:
        return the plotter.
    **pyvista_kwargs
        ``pv.Plotter`` and ``Plotter.show`` options.

    Returns
    -------
    What ``Plotter.show`` returns, or the plotter (``show=False`` or ``plotter`` given).
    """
    import pyvista as pv

    from .scene import Scene

    if plotter is not None:
        if pyvista_kwargs:
            raise HcvisInputError(
                f"with plotter= given, set {', '.join(sorted(pyvista_kwargs))} on that plotter"
            )
        Scene(plotter, model)
        return plotter
    plotter_kwargs, show_kwargs = _split_kwargs(pyvista_kwargs)
    if not show and show_kwargs:
        raise HcvisInputError(
            f"{', '.join(sorted(show_kwargs))}: options of Plotter.show, and show=False"
        )
    pl = pv.Plotter(**plotter_kwargs)
    Scene(pl, model)
    if not show:
        return pl
    return pl.show(**show_kwargs)


def _view(model: "Model", **settings: Any) -> None:
    model.set_view(**{name: value for name, value in settings.items() if value is not None})


def _pv_mesh(mesh: "pv.DataSet | ArrayLike | None", dim: int) -> "pv.DataSet | None":
    """A pyvista dataset for the model (an (M, dim) array becomes a point cloud)."""
    if mesh is None or hasattr(mesh, "points"):
        return mesh  # type: ignore[return-value]
    import pyvista as pv

    points = np.asarray(mesh, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise HcvisInputError(f"mesh points must be (M, 2) or (M, 3), got shape {points.shape}")
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    return pv.PolyData(points)


def plot_field(
    field: "CoordinateField",
    *,
    vertex: int = 0,
    mesh: "pv.DataSet | ArrayLike | None" = None,
    moved: ArrayLike | None = None,
    cmap: str | None = None,
    isolines: int | list[float] | None = None,
    mode: str | None = None,
    mesh_colouring: str | None = None,
    plotter: "pv.BasePlotter | None" = None,
    show: bool = True,
    **pyvista_kwargs: Any,
) -> Any:
    """Plot coordinate ``vertex`` of ``field`` (see :meth:`hcvis.CoordinateField.plot`)."""
    from .model import Model

    model = Model(field.cage, _pv_mesh(mesh, field.dim), level=field.level, family=field.family)
    model.set_field(field)
    if moved is not None:
        model.set_moved(field.cage.moved(moved))
    _view(model, selected_vertex=vertex, cmap=cmap, isolines=isolines, mode=mode,
          mesh_colouring=mesh_colouring)
    return plot_model(model, plotter=plotter, show=show, **pyvista_kwargs)


def plot_cage(
    cage: "Cage",
    *,
    mesh: "pv.DataSet | ArrayLike | None" = None,
    moved: ArrayLike | None = None,
    vertex: int | None = None,
    plotter: "pv.BasePlotter | None" = None,
    show: bool = True,
    **pyvista_kwargs: Any,
) -> Any:
    """Plot ``cage`` (and a mesh) with its handles (see :meth:`hcvis.Cage.plot`)."""
    from .model import Model

    model = Model(cage, _pv_mesh(mesh, cage.dim))
    if moved is not None:
        model.set_moved(cage.moved(moved))
    _view(model, selected_vertex=vertex)
    return plot_model(model, plotter=plotter, show=show, **pyvista_kwargs)


def plot_deformer(
    deformer: "Deformer",
    *,
    moved: ArrayLike | None = None,
    vertex: int = 0,
    cmap: str | None = None,
    isolines: int | list[float] | None = None,
    mesh_colouring: str | None = None,
    plotter: "pv.BasePlotter | None" = None,
    show: bool = True,
    **pyvista_kwargs: Any,
) -> Any:
    """Plot the bound mesh, deformed by ``moved`` (see :meth:`hcvis.Deformer.plot`)."""
    from .model import Model

    field = deformer.field
    model = Model(field.cage, level=field.level, family=field.family)
    mesh = deformer.mesh if deformer.mesh is not None else _pv_mesh(deformer.points, field.dim)
    model.set_mesh(mesh)
    # the deformer already binds this mesh to this field: the model uses it as it is
    model.set_field(field, deformer=deformer if deformer.mesh is mesh else None)
    if moved is not None:
        model.set_moved(field.cage.moved(moved))
    _view(model, selected_vertex=vertex, cmap=cmap, isolines=isolines,
          mesh_colouring=mesh_colouring)
    return plot_model(model, plotter=plotter, show=show, **pyvista_kwargs)
