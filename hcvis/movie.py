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
    from .animation import PoseSequence
    from .model import Model

__all__ = ["ANIMATION_EXTENSIONS", "MOVIE_EXTENSIONS", "render_movie", "require_movie_writer",
           "write_animation"]

#: What :func:`render_movie` writes.
MOVIE_EXTENSIONS = (".gif", ".mp4")
#: What :func:`write_animation` writes besides movies and one mesh file a frame (any
#: mesh format :func:`hcvis.io.write_mesh` writes).
ANIMATION_EXTENSIONS = MOVIE_EXTENSIONS + (".pvd", ".glb", ".npz")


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
        It is not changed: the frames are drawn from a copy holding the same cage, mesh,
        field, binding and view settings (a window showing ``model`` does not follow).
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
    model = _copy_for_frames(model)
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
    return len(cages)


def _copy_for_frames(model: "Model") -> "Model":
    """A model with ``model``'s cage, mesh, field, binding and view settings, to move."""
    import dataclasses

    from .model import Model

    copy = Model(model.cage, model.mesh, level=model.level, family=model.family)
    if model.field is not None:
        copy.set_field(model.field, deformer=model.deformer)
    copy.view = dataclasses.replace(model.view)
    return copy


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


def write_animation(
    path: str,
    model: "Model",
    sequence: "PoseSequence",
    frame_times: ArrayLike,
    *,
    fps: float = 24.0,
    size: tuple[int, int] = (800, 600),
    per_frame: bool = False,
    weights: int | None = None,
    name: str = "hcvis",
    progress: Callable[[float, str], None] | None = None,
) -> str:
    """Write a motion by ``path``'s extension: the one dispatch of ``hcvis animate`` and the
    window's File > Export animation.

    ``.gif``/``.mp4`` (:func:`render_movie` of ``model``, its view settings), ``.pvd``,
    ``.glb`` (``per_frame`` targets), ``.npz`` (sparse weights, ``weights`` or 4 a point)
    or any mesh format (one file a frame) through :mod:`hcvis.export`, with ``weights``
    sparse weights added to ``.pvd``/``.glb`` when given.

    Parameters
    ----------
    model : hcvis.model.Model
        With a current field and its deformer (``model.deformer``, the bound mesh).
    sequence : hcvis.animation.PoseSequence
    frame_times : (F,) float

    Returns
    -------
    str
        What was written, for a message (``"26 frames, 10 frames a second"``); a line
        about the sparse weights' error comes first when they were made.
    """
    from . import export

    deformer = model.deformer
    if deformer is None:
        raise HcvisInputError("compute the coordinates first: there is no bound mesh to animate")
    at = np.asarray(frame_times, dtype=np.float64)
    ext = os.path.splitext(path)[1].lower()
    lines = []
    sparse = None
    errors: list[float] = []
    if weights is not None or ext == ".npz":
        sparse = export.sparse_weights(deformer, weights or 4)
        errors = [sparse.error(deformer, pose) for pose in sequence.poses]
        lower, upper = (np.asarray(b, dtype=np.float64) for b in deformer.cage.bounds)
        diagonal = float(np.linalg.norm(upper - lower))
        worst = int(np.argmax(errors))
        lines.append(f"sparse weights, {sparse.k} a point: largest error {errors[worst]:.3g} "
                     f"({100 * errors[worst] / diagonal:.2g}% of the cage's diagonal) at pose "
                     f"{worst + 1}; dropped weight up to {sparse.dropped.max(initial=0):.3g}")
    if ext in MOVIE_EXTENSIONS:
        written = render_movie(model, sequence.cages_at(at), path, fps=fps, size=size,
                               progress=progress)
        what = f"{written} frames, {fps:g} frames a second"
    elif ext == ".pvd":
        written = export.write_pvd(path, deformer, sequence, at, sparse=sparse, progress=progress)
        what = (f"{written} frames in {export.frames_folder_name(path)}/ with the distortion "
                "arrays" + (f" and {sparse.k} weights a point" if sparse is not None else ""))
    elif ext == ".glb":
        info = export.write_glb(path, deformer, sequence, frame_times=at, per_frame=per_frame,
                                sparse=sparse, name=name, progress=progress)
        what = (f"{info['targets']} morph targets ({'frames' if per_frame else 'keyframes'}), "
                f"{info['vertices']} vertices, {info['triangles']} triangles, an animation "
                f"of {info['times']} keys over {sequence.duration:g} s")
    elif ext == ".npz":
        assert sparse is not None
        export.write_weights_npz(path, sparse, outside=deformer.outside, errors=errors)
        what = f"{sparse.k} weights for each of {deformer.n_points} points"
    else:
        paths = export.write_frame_sequence(path, deformer, sequence, at, progress=progress)
        what = f"{len(paths)} frames, {os.path.basename(paths[0])} to {os.path.basename(paths[-1])}"
    return "\n".join([*lines, what])
