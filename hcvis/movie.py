"""Movies of a motion: the scene of ``hcvis render``, frame after frame, as ``.gif`` or ``.mp4``.

:func:`render_movie` draws a :class:`hcvis.model.Model` with the same
:class:`hcvis.scene.Scene` as :func:`hcvis.scene.render_png` (so the same framing,
colouring and view settings), on an off-screen plotter, moves the model's cage to each
frame's interpolated cage and records the picture. The camera is set once, to frame the
cage, the mesh and every frame's deformed mesh, so the picture does not jump.

Writers: pyvista's ``open_gif`` (imageio) and ``open_movie`` (imageio with
imageio-ffmpeg's bundled ffmpeg, H.264), both of the ``animate`` extra. The movie is
written to a temporary file beside the target and renamed over it only when the last
frame is in (:func:`hcvis._files.atomic.atomic_path`).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Callable

import numpy as np
from numpy.typing import ArrayLike

from .errors import HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    from .model import Model

__all__ = ["MOVIE_EXTENSIONS", "render_movie", "require_movie_writer"]

#: What :func:`render_movie` writes.
MOVIE_EXTENSIONS = (".gif", ".mp4")


def require_movie_writer(ext: str) -> None:
    """Raise a one-line :class:`hcvis.HcvisInputError` when the writer for ``ext`` is missing."""
    try:
        import imageio  # noqa: F401

        if ext == ".mp4":
            import imageio_ffmpeg

            imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError) as exc:
        raise HcvisInputError(
            f"writing {ext} needs imageio{' and imageio-ffmpeg' if ext == '.mp4' else ''} "
            f"({exc}): pip install 'hcvis[animate]'"
        ) from None


def render_movie(
    model: "Model",
    cages: ArrayLike,
    path: str | os.PathLike[str],
    *,
    fps: float = 24.0,
    size: tuple[int, int] = (800, 600),
    progress: Callable[[float, str], None] | None = None,
) -> int:
    """Render the model at each cage of ``cages`` into a movie at ``path``.

    Parameters
    ----------
    model : hcvis.model.Model
        With a current field (and a mesh, to see it move); its view settings are used.
        Its moved cage is changed frame by frame and put back at the end.
    cages : (F, N, dim) float
        The cage of each frame.
    path : str or path-like
        ``.gif`` or ``.mp4``.
    fps : float, keyword-only
        Frames per second.
    size : (width, height) int, keyword-only
        Even sizes for ``.mp4`` (H.264); an odd one is rounded up.

    Returns
    -------
    int
        The number of frames written.
    """
    import pyvista as pv

    from ._files.atomic import atomic_path
    from .scene import Scene

    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext not in MOVIE_EXTENSIONS:
        raise HcvisInputError(f"{path}: a movie is written as .gif or .mp4, not {ext or 'no extension'}")
    require_movie_writer(ext)
    cages = np.asarray(cages, dtype=np.float64)
    width, height = (int(s) for s in size)
    if ext == ".mp4":  # H.264 wants even sizes (and macro blocks of 16: imageio pads)
        width, height = width + width % 2, height + height % 2
    before = None if model.moved_vertices is None else np.array(model.moved_vertices)
    pl = pv.Plotter(off_screen=True, window_size=[width, height])
    scene = None
    try:
        scene = Scene(pl, model)
        scene.reset_camera(also=_frames_extent(model, cages))
        with atomic_path(path) as tmp:
            if ext == ".gif":
                pl.open_gif(tmp, fps=float(fps), loop=0)
            else:
                # (pyvista annotates an int; ffmpeg takes any rate, a --frames count gives 5.5)
                pl.open_movie(tmp, framerate=float(fps), quality=7,  # type: ignore[arg-type]
                              macro_block_size=1)
            for index, cage in enumerate(cages):
                if progress is not None:
                    progress(index / len(cages), "rendering frames")
                model.set_moved(cage)
                pl.render()
                pl.write_frame()
            writer = pl.mwriter
            if writer is not None:
                writer.close()
        if progress is not None:
            progress(1.0, "rendering frames")
    finally:
        if scene is not None:
            scene.detach()
        pl.close()
        model.set_moved(before)
    return len(cages)


def _frames_extent(model: "Model", cages: np.ndarray) -> np.ndarray:
    """(2 F, dim) float: the corners of each frame's box (cage and deformed mesh)."""
    corners = []
    deformer = model.deformer
    for cage in cages:
        corners += [cage.min(axis=0), cage.max(axis=0)]
        if deformer is not None:
            points = deformer.deform(cage)
            corners += [points.min(axis=0), points.max(axis=0)]
    return np.array(corners)
