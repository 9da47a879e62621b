"""``hcvis demo [-o DIR] [--no-window] [--animate]``: the built-in "figure" example.

With a display (and the window installed) the demo opens the window on the example.
Otherwise -- or with ``--no-window`` -- it computes the example's harmonic coordinates,
renders a picture off screen (the figure in its sample pose, one coordinate's colour
map and isolines) and writes ``hcvis-demo.png`` and the field ``hcvis-demo.vti`` to the
working directory (or DIR), saying where. ``--animate`` (always off screen) writes ``hcvis-demo.gif`` instead: the
figure moving through :func:`demo_poses` (``hcvis animate``'s movie).
"""

from __future__ import annotations

import argparse
import os

from ..errors import HcvisInputError
from ..grid import DEFAULT_LEVEL
from ._common import signals_raise, add_common_options, import_window, progress_printer, say
from ._common import parse_size
from .render_cmd import use_offscreen_rendering_without_display

DEMO_EXAMPLE = "figure"
#: The demo shows the coordinate of this cage vertex (the armpit of the raised arm).
DEMO_VERTEX = 24
PICTURE_NAME = "hcvis-demo.png"
FIELD_NAME = "hcvis-demo.vti"
MOVIE_NAME = "hcvis-demo.gif"


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="the built-in example: the window, or (without a display) a picture and a field",
        description=(
            "Show the built-in 'figure' example. With a display this opens the window; "
            "without one (or with --no-window) it computes the harmonic coordinates, "
            f"renders the figure in a sample pose and writes {PICTURE_NAME} and "
            f"{FIELD_NAME} to the working directory (or -o DIR)."
        ),
    )
    parser.add_argument("-o", "--output-dir", default=".", metavar="DIR",
                        help="where the off-screen demo writes its files (default: here)")
    parser.add_argument("--no-window", action="store_true",
                        help="render off screen even when a display is available")
    parser.add_argument("--level", type=int, default=DEFAULT_LEVEL, metavar="S",
                        help=f"grid level (default {DEFAULT_LEVEL})")
    parser.add_argument("--auto-cage", action="store_true",
                        help="start from the mesh alone and make its cage (hcvis cage): the "
                        "window opens Cage > Make cage around mesh...; off screen, the "
                        "picture shows the made cage with the figure's right arm raised")
    parser.add_argument("--animate", action="store_true",
                        help=f"write {MOVIE_NAME} instead: the figure moving through four poses "
                        "(off screen, as 'hcvis animate' draws; the field is written too)")
    parser.add_argument("--size", default=None, metavar="WxH",
                        help="picture size of the off-screen demo (default 1200x900; "
                        "600x450 with --animate)")
    add_common_options(parser)
    parser.set_defaults(func=run)


def demo_model(*, level: int = DEFAULT_LEVEL, posed: bool = True):
    """The demo's model: the figure example, its mesh, optionally its sample pose."""
    from .. import examples
    from ..model import Model

    example = examples.load(DEMO_EXAMPLE)
    model = Model(example.cage, example.mesh, level=level)
    if posed:
        model.set_moved(example.moved_vertices)
    vertex = DEMO_VERTEX if DEMO_VERTEX < example.cage.n_vertices else 0
    model.set_view(selected_vertex=vertex)
    model.clear_history()  # the pose is where the demo starts, not an edit to undo
    model.mark_saved()
    return model


def auto_cage_model(*, level: int = DEFAULT_LEVEL, cage: bool = True, n_vertices: int = 40):
    """The figure's mesh alone (``cage=False``), or with a cage made around it by
    :func:`hcvis.make_cage` and the right arm raised by 35 degrees about the shoulder."""
    import numpy as np

    from .. import examples
    from ..autocage import make_cage
    from ..model import Model

    mesh = examples.load(DEMO_EXAMPLE).mesh
    if not cage:
        return Model(None, mesh, level=level)
    made = make_cage(mesh, n_vertices=n_vertices)
    model = Model(made, mesh, level=level)
    vertices = np.array(made.vertices)
    shoulder = np.array([0.6, 1.9])
    arm = (vertices[:, 0] > shoulder[0] + 0.3) & (vertices[:, 1] > 1.2)
    angle = np.radians(35.0)
    turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    vertices[arm] = (vertices[arm] - shoulder) @ turn.T + shoulder
    model.set_moved(vertices)
    model.set_view(selected_vertex=int(np.flatnonzero(arm)[0]))
    model.clear_history()
    model.mark_saved()
    return model


def _window_module():
    """``hcvis.window.main`` if the window can open here, else ``None``."""
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        return None
    try:
        app = import_window()
    except HcvisInputError:  # no gui extra: the off-screen picture instead
        return None
    if app.display_problem() is not None:
        return None
    return app


def demo_poses(example):
    """(4, N, 2) float: the keyframes of ``demo --animate``: rest, the sample pose, the
    figure leaning to its right (the cage sheared about its feet), rest again."""
    import numpy as np

    rest = np.array(example.cage.vertices)
    lowest = rest[:, 1].min()
    lean = rest.copy()
    lean[:, 0] += 0.25 * (rest[:, 1] - lowest)
    return np.stack([rest, np.array(example.moved_vertices), lean, rest])


def run(args: argparse.Namespace) -> int:
    size = parse_size(args.size or ("600x450" if args.animate else "1200x900"))
    folder = args.output_dir
    if not os.path.isdir(folder):
        raise HcvisInputError(f"-o {folder}: no such folder")
    if args.animate:
        if args.auto_cage:
            raise HcvisInputError("--animate shows the figure's own cage: drop --auto-cage")
        with signals_raise():
            return _run_animation(args, size, folder)
    app = None if args.no_window else _window_module()
    if app is not None:
        if args.auto_cage:
            return int(app.run(auto_cage_model(level=args.level, cage=False), make_cage=True) or 0)
        model = demo_model(level=args.level, posed=False)
        return int(app.run(model) or 0)
    # off screen: SIGTERM/SIGHUP unwind like Ctrl+C, so no half-written file is left
    with signals_raise():
        return _run_off_screen(args, size, folder)


class _FieldNotWritten(Exception):
    """The field's OSError, carried past the picture's temporary file unchanged (which
    would otherwise report it under the picture's name)."""

    def __init__(self, error: OSError) -> None:
        super().__init__(str(error))
        self.error = error


def _run_off_screen(args: argparse.Namespace, size, folder: str) -> int:
    from .._files.atomic import atomic_path
    from ..grid import check_level
    from ..scene import render_png

    level = check_level(args.level, 2)
    model = auto_cage_model(level=level) if args.auto_cage else demo_model(level=level)
    model.compute(progress=progress_printer(args))
    picture = os.path.join(folder, PICTURE_NAME)
    field_path = os.path.join(folder, FIELD_NAME)
    use_offscreen_rendering_without_display()
    # Both files or neither (#24: on a nearly full disk the field replaced the old one,
    # then the picture failed): the picture goes to a temporary file beside it, the field
    # is written (atomically), and only then is the picture renamed into place.
    try:
        with atomic_path(picture) as picture_tmp:
            render_png(model, picture_tmp, size=size)
            try:
                model.field.save(field_path)
            except OSError as exc:
                raise _FieldNotWritten(exc) from None
    except _FieldNotWritten as failed:
        raise failed.error from None
    diagnostics = model.field.diagnostics()
    made = "made by hcvis cage" if args.auto_cage else "drawn by hand"
    say(args, f"wrote {os.path.abspath(picture)}: the figure example ({model.cage.n_vertices}-vertex cage, "
              f"{made}) in a sample pose, coordinate of vertex {model.view.selected_vertex}")
    say(args, f"wrote {os.path.abspath(field_path)}: its harmonic coordinates at level "
              f"{level} (partition of unity within "
              f"{diagnostics.partition_of_unity_error:.1e}); open it with "
              f"'hcvis render {field_path} -o picture.png' or ParaView")
    return 0


def _run_animation(args: argparse.Namespace, size, folder: str) -> int:
    from .. import examples
    from ..animation import PoseSequence
    from ..grid import check_level
    from ..movie import render_movie, require_movie_writer

    require_movie_writer(".gif")
    level = check_level(args.level, 2)
    model = demo_model(level=level, posed=False)
    example = examples.load(DEMO_EXAMPLE)
    sequence = PoseSequence.make(model.cage, list(demo_poses(example)), times=[0.0, 1.0, 2.0, 3.0],
                                 interpolation="catmull-rom")
    fps = 12.0
    model.compute(progress=progress_printer(args))
    movie = os.path.join(folder, MOVIE_NAME)
    use_offscreen_rendering_without_display()
    frames = render_movie(model, sequence.cages_at(sequence.frame_times(int(3 * fps) + 1)), movie,
                          fps=fps, size=size, progress=progress_printer(args))
    say(args, f"wrote {os.path.abspath(movie)}: the figure example through 4 poses "
              f"(Catmull-Rom), {frames} frames at {fps:g} frames a second, coordinate of "
              f"vertex {model.view.selected_vertex}, level {level}")
    return 0
