"""hcvis in the browser: the window's scene served by trame (``hcvis serve``).

:class:`hcvis.web.app.WebApp` puts one :class:`hcvis.model.Model` on a page: the same
:class:`hcvis.scene.Scene` as the window and ``hcvis render`` (selected coordinate with
isolines, cage, handles, mesh) drawn on an off-screen ``pv.Plotter``, and the same
:class:`hcvis.widgets.Tools` handles. The page shows the server's frames (trame's
``VtkRemoteView``, server-side rendering): the handles are VTK widgets that live on
the server's interactor, so the browser's mouse events go to that interactor and a drag
moves the model's vertex there, exactly as in the window.

Nothing here imports Qt; trame is the optional ``web`` extra
(``pip install 'hcvis[web]'``) and is imported only when an app is made.
"""

from __future__ import annotations

__all__ = ["require_trame"]

#: The packages of the ``web`` extra, by import name.
TRAME_PACKAGES = ("trame", "trame_vtk", "trame_vuetify")


def require_trame() -> None:
    """Check that the ``web`` extra is installed.

    Raises
    ------
    hcvis.HcvisInputError
        Naming the missing package and how to install it.
    """
    from importlib.util import find_spec

    from ..errors import HcvisInputError

    missing = [name for name in TRAME_PACKAGES if find_spec(name) is None]
    if missing:
        raise HcvisInputError(
            f"the web view needs {', '.join(missing)}: pip install 'hcvis[web]'"
        )
