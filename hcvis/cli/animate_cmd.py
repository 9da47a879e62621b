"""``hcvis animate CAGE MESH --poses P1 P2 ... -o OUT``: a motion through poses, as a file.

The extension of OUT picks what is written (:data:`OUTPUTS`):

* ``.gif`` / ``.mp4`` -- a movie, rendered off screen as ``hcvis render`` draws
  (the same picture options);
* ``.pvd`` -- a ParaView time series: OUT.pvd and a folder OUT/ of ``.vtp`` frames with
  the distortion arrays (and the sparse weights with ``--weights K``);
* ``.glb`` -- glTF 2.0: the rest mesh, one morph target per keyframe (``--morph-targets
  frames``: per frame) and an animation playing them;
* ``.npz`` -- the sparse weights alone (``--weights K``, default 4; :mod:`hcvis.export`);
* a mesh format (``.obj .ply .stl .off .vtp .vtk .vtu .csv .txt .json``) -- one file a
  frame, ``NAME_0001.EXT`` ..., each as ``hcvis deform`` writes that frame's cage.

Time: keyframe ``k`` is at ``--times`` (seconds), else the poses are spread evenly over
``--seconds`` (default one second between poses). ``--frames N`` frames are spread
from the first keyframe to the last; or ``--fps F`` (default 24) frames a second.
"""

from __future__ import annotations

import argparse
import math
import os

import numpy as np

from ..animation import INTERPOLATIONS, PoseSequence
from ..errors import HcvisInputError
from ..io import JSON_EXTENSIONS, MESH_EXTENSIONS, TEXT_EXTENSIONS
from ._common import add_common_options, check_output, parse_size, progress_printer, say
from ..movie import ANIMATION_EXTENSIONS, write_animation
from .deform_cmd import add_field_options, bind_mesh, field_for
from .render_cmd import (
    add_picture_options,
    add_view_options,
    parse_picture_levels,
    picture_view,
    use_offscreen_rendering_without_display,
)

_MOVIES = (".gif", ".mp4")
_FRAME_FORMATS = MESH_EXTENSIONS + TEXT_EXTENSIONS + JSON_EXTENSIONS
#: Every extension OUT may have.
OUTPUTS = ANIMATION_EXTENSIONS + _FRAME_FORMATS
#: More frames than this is surely a mistake (a --fps of 24000).
MAX_FRAMES = 100_000


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "animate",
        help="move a mesh through poses: a movie, a .glb, a ParaView series or frames",
        description=(
            "Bind MESH to CAGE's coordinates once, interpolate the poses (moved cages) "
            "over time and write the motion; OUT's extension picks the format: .gif/.mp4 "
            "(a movie, drawn as 'hcvis render' draws), .pvd (ParaView time series), .glb "
            "(glTF morph targets), .npz (sparse weights), or a mesh format (one file a "
            "frame, NAME_0001.EXT ...). Example: hcvis animate data/3d/character_cage.obj "
            "data/3d/character_mesh.obj --poses data/3d/character_cage.obj "
            "data/3d/character_posed_cage.obj --seconds 2 -o walk.glb"
        ),
    )
    parser.add_argument("cage", metavar="CAGE_OR_SCENE",
                        help="the rest cage (formats as for compute), or a scene file saved by "
                        "the window: its mesh, poses, times and view settings are used unless "
                        "MESH, --poses, --times/--seconds or an option say otherwise")
    parser.add_argument("mesh", metavar="MESH", nargs="?",
                        help="the mesh: .vtp .vtk .vtu .obj .ply .stl .off, or a polygon")
    parser.add_argument("--poses", nargs="+", metavar="POSE",
                        help="the keyframes: moved cages, same vertices in the same order "
                        "(needed unless CAGE_OR_SCENE is a scene file with poses)")
    parser.add_argument("--times", nargs="+", type=float, metavar="T",
                        help="each pose's time in seconds, increasing (default: evenly)")
    parser.add_argument("--seconds", type=float, metavar="S",
                        help="how long the motion lasts, the poses spread evenly over it "
                        "(default: one second between poses)")
    count = parser.add_mutually_exclusive_group()
    count.add_argument("--frames", type=int, metavar="N",
                       help="N frames from the first pose to the last (both included)")
    count.add_argument("--fps", type=float, metavar="F",
                       help="frames a second (default 24)")
    parser.add_argument("--interpolation", choices=INTERPOLATIONS, default="linear",
                        help="between poses: straight (linear, default) or a smooth curve "
                        "through them (catmull-rom)")
    parser.add_argument("--morph-targets", choices=("keyframes", "frames"), default="keyframes",
                        help=".glb: one morph target per pose (default) or per frame")
    parser.add_argument("--weights", type=int, metavar="K",
                        help="also write each point's K largest cage weights, renormalised "
                        "(point data in .pvd/.glb; the whole of a .npz, default 4)")
    add_field_options(parser)
    add_picture_options(parser, default_size="800x600")
    add_view_options(parser)
    parser.add_argument("-o", "--output", required=True, metavar="OUT",
                        help="what to write; its extension picks the format (see above)")
    add_common_options(parser)
    parser.set_defaults(func=run)


def keyframe_times(args: argparse.Namespace, n_poses: int) -> np.ndarray:
    """(K,) float seconds from ``--times`` / ``--seconds`` (checked)."""
    if args.times is not None:
        if args.seconds is not None:
            raise HcvisInputError("--seconds and --times: give one (--times fixes the length)")
        return np.asarray(args.times, dtype=np.float64)  # checked by PoseSequence.make
    if args.seconds is None:
        return np.arange(n_poses, dtype=np.float64)
    if not math.isfinite(args.seconds) or args.seconds <= 0:
        raise HcvisInputError(f"--seconds must be a positive number, got {args.seconds:g}")
    if n_poses == 1:
        raise HcvisInputError("--seconds needs two poses or more (one pose does not move)")
    return np.linspace(0.0, args.seconds, n_poses)


def frame_count(args: argparse.Namespace, duration: float) -> tuple[int, float]:
    """(frames, frames a second) from ``--frames`` / ``--fps`` and the duration."""
    if args.frames is not None:
        if args.frames < 1 or args.frames > MAX_FRAMES:
            raise HcvisInputError(f"--frames must be 1 to {MAX_FRAMES:,}, got {args.frames}")
        fps = (args.frames - 1) / duration if duration > 0 and args.frames > 1 else 24.0
        return int(args.frames), fps
    fps = 24.0 if args.fps is None else float(args.fps)
    if not math.isfinite(fps) or fps <= 0:
        raise HcvisInputError(f"--fps must be a positive number, got {fps:g}")
    frames = int(round(duration * fps)) + 1
    if frames > MAX_FRAMES:
        raise HcvisInputError(
            f"{duration:g} s at {fps:g} frames a second is {frames:,} frames (at most "
            f"{MAX_FRAMES:,}): lower --fps or --seconds"
        )
    return frames, fps


def run(args: argparse.Namespace) -> int:
    from .. import export, io

    output = args.output
    ext = os.path.splitext(output)[1].lower()
    inputs = {"CAGE": args.cage, "MESH": args.mesh, "--field": args.field}
    inputs.update({f"--poses {i + 1}": p for i, p in enumerate(args.poses or ())})
    check_output(output, OUTPUTS, "an animation", inputs=inputs)
    if ext == ".pvd":
        export.check_frames_folder(output)
    if ext in _MOVIES:
        from ..movie import require_movie_writer

        require_movie_writer(ext)
    if ext == ".glb":
        from .._files.gltf import require_pygltflib

        require_pygltflib()
    size = parse_size(args.size)
    isolines, isosurfaces = parse_picture_levels(args)
    from ..model import Model
    from .render_cmd import scene_model

    if io.is_scene_file(args.cage):
        model = scene_model(args.cage)
        if args.level is None and args.field is None:
            args.level = model.level  # the scene's own level
    else:
        model = Model(io.read_cage(args.cage))
    cage = model.cage
    if args.weights is not None and not 1 <= args.weights <= cage.n_vertices:
        raise HcvisInputError(
            f"--weights must be 1 to {cage.n_vertices} (the cage's vertices), got {args.weights}"
        )
    if args.mesh is not None:
        model.set_mesh(io.read_mesh(args.mesh), path=args.mesh)
    mesh, mesh_name = model.mesh, args.mesh or model.mesh_path or "hcvis"
    if mesh is None:
        raise HcvisInputError(f"{args.cage}: no mesh to animate: give MESH")
    if ext == ".glb" and (getattr(mesh, "GetNumberOfPolys", lambda: 0)() == 0):
        raise HcvisInputError(f"{mesh_name}: a .glb holds a surface, and this mesh has no faces")
    if args.poses is not None:
        poses = [io.read_moved_cage(p, cage) for p in args.poses]
        times = keyframe_times(args, len(poses))
    elif model.poses:
        poses = [pose.vertices for pose in model.poses]
        times = (keyframe_times(args, len(poses)) if args.times or args.seconds
                 else np.array([pose.time for pose in model.poses]))
    else:
        raise HcvisInputError(f"{args.cage}: no poses: give --poses (or a scene file with poses)")
    sequence = PoseSequence.make(cage, poses, times=times, interpolation=args.interpolation)
    frames, fps = frame_count(args, sequence.duration)
    at = sequence.frame_times(frames)
    if ext in _MOVIES:  # every view setting checked before the field is computed
        model.set_view(**picture_view(args, model, args.cage, isolines=isolines,
                                      isosurfaces=isosurfaces))
    field = field_for(args, cage)
    model.set_field(field, deformer=bind_mesh(args, field, mesh))
    if ext in _MOVIES:
        use_offscreen_rendering_without_display()
    *notes, what = write_animation(
        output, model, sequence, at, fps=fps, size=size,
        per_frame=args.morph_targets == "frames", weights=args.weights,
        name=os.path.splitext(os.path.basename(mesh_name))[0], progress=progress_printer(args),
    ).split("\n")
    for note in notes:
        say(args, note)
    say(args, f"wrote {output}: {what}; {len(poses)} poses, {args.interpolation}, "
              f"{field.family} level {field.level}")
    return 0
