"""From poses to motion: keyframed cages, interpolated, and a bound mesh deformed frame by frame.

A *pose* is a moved cage: the rest cage's vertices in the same order, moved. A sequence
of poses at keyframe times ``t_0 < t_1 < ... < t_{K-1}`` becomes a motion by
interpolating the cage vertices between the keyframes:

* ``"linear"``: on ``[t_k, t_{k+1}]``, ``C(t) = (1 - s) C_k + s C_{k+1}`` with
  ``s = (t - t_k) / (t_{k+1} - t_k)``;
* ``"catmull-rom"``: the cubic Hermite curve through the poses whose tangents are
  Catmull-Rom's finite differences for uneven times,
  ``m_k = (C_{k+1} - C_{k-1}) / (t_{k+1} - t_{k-1})``, one-sided at the two ends. It
  passes through every pose, its velocity is continuous, and with two poses it is the
  linear motion.

Both are *affine blends* of the poses: ``C(t) = sum_k b_k(t) C_k`` with
``sum_k b_k(t) = 1`` (:meth:`PoseSequence.blend_weights`). A bound point moves by
``p(C) = p + W (C - C_rest)``, which is affine in the cage, so the deformed mesh at time
``t`` is the same blend of the deformed keyframe meshes,
``p(C(t)) = p + sum_k b_k(t) (p(C_k) - p)`` -- which is why a glTF file's morph targets,
one per keyframe, replay the motion exactly (:mod:`hcvis._files.gltf`).

Before the first keyframe the first pose holds; after the last, the last.

>>> import numpy as np, hcvis
>>> cage = hcvis.Cage([[0, 0], [2, 0], [2, 1], [0, 1]])
>>> sequence = PoseSequence.make(cage, [cage.vertices, cage.vertices + [1.0, 0.0]])
>>> sequence.cages_at([0.0, 0.5, 1.0])[:, 0]          # the first vertex, three frames
array([[0. , 0. ],
       [0.5, 0. ],
       [1. , 0. ]])
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Iterator, Protocol, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import HcvisInputError

if TYPE_CHECKING:  # pragma: no cover
    from .cage import Cage

__all__ = ["INTERPOLATIONS", "PoseSequence", "Frame", "deform_sequence", "frame_times"]

#: The interpolations between keyframes, by name.
INTERPOLATIONS = ("linear", "catmull-rom")


class Deforms(Protocol):
    """What :func:`deform_sequence` needs of a deformer (:class:`hcvis.Deformer` has it;
    this module does not import it: ``Deformer.deform_sequence`` calls this one)."""

    @property
    def cage(self) -> "Cage": ...

    def deform(self, moved_vertices: ArrayLike, *,
               out: NDArray[np.float64] | None = None) -> NDArray[np.float64]: ...


@dataclass(frozen=True)
class PoseSequence:
    """Keyframed cages and how to go between them.

    Attributes
    ----------
    poses : (K, N, dim) float, read-only
        The moved cages (keyframes), each matching the rest cage vertex for vertex.
    times : (K,) float, read-only
        When each pose is reached, strictly increasing.
    interpolation : str
        One of :data:`INTERPOLATIONS`.

    Use :meth:`make` to build one from a cage (every pose is checked against it).
    """

    poses: NDArray[np.float64]
    times: NDArray[np.float64]
    interpolation: str = "linear"

    @classmethod
    def make(
        cls,
        cage: "Cage",
        poses: Sequence[ArrayLike],
        *,
        times: ArrayLike | None = None,
        interpolation: str = "linear",
    ) -> "PoseSequence":
        """Check ``poses`` against ``cage`` and make the sequence.

        Parameters
        ----------
        cage : hcvis.Cage
            The rest cage.
        poses : sequence of (N, dim) float
            At least one moved cage.
        times : (K,) float, keyword-only, optional
            Keyframe times, strictly increasing and finite (default ``0, 1, ..., K-1``).
        interpolation : {"linear", "catmull-rom"}, keyword-only

        Raises
        ------
        hcvis.CageError
            A pose that does not match the cage (count, dimension, a non-finite value).
        hcvis.HcvisInputError
            No pose, times of the wrong count, not increasing or not finite, or an
            unknown interpolation.
        """
        if interpolation not in INTERPOLATIONS:
            raise HcvisInputError(
                f"interpolation {interpolation!r} is not one of {', '.join(INTERPOLATIONS)}"
            )
        poses = list(poses)
        if not poses:
            raise HcvisInputError("a pose sequence needs at least one pose (a moved cage)")
        checked = np.stack([cage.moved(p) for p in poses])
        keyframe_times = _check_times(times, len(poses))
        checked.setflags(write=False)
        keyframe_times.setflags(write=False)
        return cls(checked, keyframe_times, interpolation)

    @property
    def n_poses(self) -> int:
        """K, the number of keyframes."""
        return int(self.poses.shape[0])

    @property
    def duration(self) -> float:
        """``t_{K-1} - t_0``."""
        return float(self.times[-1] - self.times[0])

    def blend_weights(self, at: ArrayLike) -> NDArray[np.float64]:
        """How much of each pose the cage at each time is.

        Parameters
        ----------
        at : (F,) float
            Times (clamped to the keyframes' span).

        Returns
        -------
        (F, K) float
            ``b[f, k]``: the cage at ``at[f]`` is ``sum_k b[f, k] * poses[k]``. Each row
            sums to 1 (to rounding); at a keyframe time it is exactly that pose's row
            of the identity.
        """
        at = np.atleast_1d(np.asarray(at, dtype=np.float64))
        if at.ndim != 1 or not np.isfinite(at).all():
            raise HcvisInputError("times to evaluate a pose sequence at must be finite numbers")
        k_count = self.n_poses
        blend = np.zeros((len(at), k_count))
        if k_count == 1:
            blend[:, 0] = 1.0
            return blend
        times = self.times
        clamped = np.clip(at, times[0], times[-1])
        segment = np.clip(np.searchsorted(times, clamped, side="right") - 1, 0, k_count - 2)
        start, stop = times[segment], times[segment + 1]
        length = stop - start
        s = (clamped - start) / length
        rows = np.arange(len(at))
        if self.interpolation == "linear":
            blend[rows, segment] += 1.0 - s
            blend[rows, segment + 1] += s
            return blend
        # cubic Hermite basis on each segment, tangents from _tangent_matrix
        s2, s3 = s * s, s * s * s
        h00 = 2 * s3 - 3 * s2 + 1
        h10 = s3 - 2 * s2 + s
        h01 = -2 * s3 + 3 * s2
        h11 = s3 - s2
        tangents = _tangent_matrix(times)  # m = tangents @ poses
        blend[rows, segment] += h00
        blend[rows, segment + 1] += h01
        blend += (h10 * length)[:, None] * tangents[segment]
        blend += (h11 * length)[:, None] * tangents[segment + 1]
        return blend

    def cages_at(self, at: ArrayLike) -> NDArray[np.float64]:
        """The interpolated cage at each time.

        Parameters
        ----------
        at : (F,) float

        Returns
        -------
        (F, N, dim) float
            Exactly ``poses[k]`` at ``t_k``.
        """
        blend = self.blend_weights(at)
        k_count, n, dim = self.poses.shape
        return (blend @ self.poses.reshape(k_count, n * dim)).reshape(len(blend), n, dim)

    def frame_times(self, frames: int) -> NDArray[np.float64]:
        """``frames`` times spread evenly from the first keyframe to the last (both in)."""
        return frame_times(self.times, frames)


def frame_times(keyframe_times: ArrayLike, frames: int) -> NDArray[np.float64]:
    """(frames,) float: evenly spaced times from the first keyframe time to the last.

    Raises
    ------
    hcvis.HcvisInputError
        If ``frames`` is not a whole number of at least 1 (2 when the keyframes span
        some time: the first and last are always frames).
    """
    times = np.asarray(keyframe_times, dtype=np.float64)
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 1:
        raise HcvisInputError(f"the number of frames must be a whole number >= 1, got {frames!r}")
    if frames == 1:
        return times[:1].copy()
    return np.linspace(times[0], times[-1], int(frames))


@dataclass(frozen=True)
class Frame:
    """One frame of :func:`deform_sequence`.

    Attributes
    ----------
    index : int
        0, 1, ... in order.
    time : float
    cage_vertices : (N, dim) float
        The interpolated cage.
    points : (M, dim) float
        The deformed points (``out`` when it was given: overwritten by the next frame).
    """

    index: int
    time: float
    cage_vertices: NDArray[np.float64]
    points: NDArray[np.float64]


def deform_sequence(
    deformer: Deforms,
    poses: "Sequence[ArrayLike] | PoseSequence",
    *,
    times: ArrayLike | None = None,
    frames: "int | ArrayLike | None" = None,
    interpolation: str = "linear",
    out: NDArray[np.float64] | None = None,
) -> Iterator[Frame]:
    """Deform a bound mesh frame after frame along interpolated poses.

    The mesh is bound once (``deformer``); each frame is one :meth:`hcvis.Deformer.deform`
    of that frame's interpolated cage, so frame ``f`` equals
    ``deformer.deform(sequence.cages_at([t_f])[0])`` bit for bit.

    Parameters
    ----------
    deformer : hcvis.Deformer
    poses : sequence of (N, dim) float, or a PoseSequence
        The keyframes (moved cages). A :class:`PoseSequence` brings its own times and
        interpolation (then ``times`` and ``interpolation`` must not be given).
    times : (K,) float, keyword-only, optional
        Keyframe times (default ``0, 1, ..., K-1``).
    frames : int or (F,) float, keyword-only, optional
        How many frames, spread evenly from the first keyframe time to the last, or the
        times of the frames. Default: one frame per keyframe, at the keyframe times.
    interpolation : {"linear", "catmull-rom"}, keyword-only
    out : (M, dim) float64 array, keyword-only, optional
        Deform into this array every frame (no allocation per frame; each frame's
        ``points`` is this array, overwritten by the next). Default: a new array each frame.

    Yields
    ------
    Frame

    Examples
    --------
    >>> import numpy as np, hcvis
    >>> cage = hcvis.Cage([[0, 0], [2, 0], [2, 1], [0, 1]])
    >>> d = hcvis.Deformer(hcvis.harmonic_field(cage, level=5), [[1.0, 0.5]])
    >>> walk = [cage.vertices, cage.vertices + [1.0, 0.0], cage.vertices + [1.0, 1.0]]
    >>> [np.round(f.points[0], 9).tolist() for f in deform_sequence(d, walk, frames=5)]
    [[1.0, 0.5], [1.5, 0.5], [2.0, 0.5], [2.0, 1.0], [2.0, 1.5]]
    """
    sequence = as_sequence(deformer.cage, poses, times=times, interpolation=interpolation)
    at = _frame_times_of(sequence, frames)
    for index, time in enumerate(at):
        cage_vertices = sequence.cages_at([time])[0]
        points = deformer.deform(cage_vertices, out=out)
        yield Frame(index, float(time), cage_vertices, points)


def as_sequence(
    cage: "Cage",
    poses: "Sequence[ArrayLike] | PoseSequence",
    *,
    times: ArrayLike | None = None,
    interpolation: str = "linear",
) -> PoseSequence:
    """``poses`` as a :class:`PoseSequence` of ``cage`` (checked)."""
    if isinstance(poses, PoseSequence):
        if times is not None:
            raise HcvisInputError("a PoseSequence has its own times: do not give times too")
        if poses.poses.shape[1:] != np.shape(cage.vertices):
            raise HcvisInputError(
                f"the pose sequence's cages have shape {poses.poses.shape[1:]}, the cage "
                f"{np.shape(cage.vertices)}"
            )
        return poses
    return PoseSequence.make(cage, poses, times=times, interpolation=interpolation)


def _frame_times_of(sequence: PoseSequence, frames: "int | ArrayLike | None") -> NDArray[np.float64]:
    if frames is None:
        return np.array(sequence.times)
    if isinstance(frames, (int, np.integer)) and not isinstance(frames, bool):
        return sequence.frame_times(int(frames))
    at = np.asarray(frames, dtype=np.float64)
    if at.ndim != 1 or not np.isfinite(at).all():
        raise HcvisInputError("frames must be a count or a 1-D array of finite times")
    return at


def _check_times(times: ArrayLike | None, count: int) -> NDArray[np.float64]:
    if times is None:
        return np.arange(count, dtype=np.float64)
    try:
        values = np.array(times, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise HcvisInputError(f"keyframe times must be numbers, got {times!r}") from None
    if len(values) != count:
        raise HcvisInputError(f"{len(values)} keyframe times for {count} poses: give one time per pose")
    if not np.isfinite(values).all():
        raise HcvisInputError("keyframe times must be finite numbers")
    steps = np.diff(values)
    if (steps <= 0).any():
        k = int(np.flatnonzero(steps <= 0)[0])
        raise HcvisInputError(
            f"keyframe times must increase: time {k + 1} ({values[k + 1]:g}) is not after "
            f"time {k} ({values[k]:g})"
        )
    return values


def _tangent_matrix(times: NDArray[np.float64]) -> NDArray[np.float64]:
    """(K, K): Catmull-Rom tangents ``m = T @ poses`` for uneven times (rows sum to 0)."""
    k_count = len(times)
    tangents = np.zeros((k_count, k_count))
    for k in range(k_count):
        lo, hi = max(k - 1, 0), min(k + 1, k_count - 1)
        span = times[hi] - times[lo]
        tangents[k, hi] += 1.0 / span
        tangents[k, lo] -= 1.0 / span
    return tangents
