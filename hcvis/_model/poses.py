"""Named poses of a model: what the window's pose list and timeline hold.

A :class:`Pose` is a moved cage kept under a name, at a time on the timeline. A model
keeps its poses as a tuple in time order (strictly increasing times); the functions here
make the new tuple for each edit and check it, so :class:`hcvis.model.Model` can put the
old one on its undo list and emit one event. No Qt, no plotting.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import HcvisInputError

__all__ = ["Pose", "MAX_NAME", "added", "renamed", "removed", "retimed", "next_name"]

#: The longest pose name.
MAX_NAME = 100


@dataclass(frozen=True, eq=False)
class Pose:
    """A kept cage.

    Attributes
    ----------
    name : str
    vertices : (N, dim) float, read-only
    time : float
        Seconds on the timeline.
    """

    name: str
    vertices: NDArray[np.float64]
    time: float

    def same(self, other: "Pose") -> bool:
        return (self.name == other.name and self.time == other.time
                and np.array_equal(self.vertices, other.vertices))


def check_name(name: object, poses: Sequence[Pose], *, skip: int | None = None) -> str:
    """``name`` stripped, or a one-line error (empty, too long, control characters,
    taken by another pose)."""
    if not isinstance(name, str):
        raise HcvisInputError(f"a pose name is text, got {type(name).__name__}")
    clean = name.strip()
    if not clean:
        raise HcvisInputError("a pose needs a name")
    if len(clean) > MAX_NAME:
        raise HcvisInputError(f"a pose name has at most {MAX_NAME} characters, got {len(clean)}")
    if any(ord(c) < 32 for c in clean):
        raise HcvisInputError("a pose name cannot hold line breaks or control characters")
    for i, pose in enumerate(poses):
        if i != skip and pose.name == clean:
            raise HcvisInputError(f"there is already a pose called {clean!r}")
    return clean


def check_time(time: object) -> float:
    if isinstance(time, bool) or not isinstance(time, (int, float, np.integer, np.floating)):
        raise HcvisInputError(f"a pose time is a number of seconds, got {time!r}")
    value = float(time)
    if not math.isfinite(value) or value < 0:
        raise HcvisInputError(f"a pose time is a finite number of seconds >= 0, got {value:g}")
    return value


def next_name(poses: Sequence[Pose]) -> str:
    """``"pose 1"``, ``"pose 2"``, ...: the first not taken."""
    taken = {p.name for p in poses}
    k = len(poses) + 1
    while f"pose {k}" in taken:
        k += 1
    return f"pose {k}"


def _in_order(poses: list[Pose]) -> tuple[Pose, ...]:
    poses = sorted(poses, key=lambda p: p.time)
    for a, b in zip(poses, poses[1:]):
        if a.time == b.time:
            raise HcvisInputError(
                f"poses {a.name!r} and {b.name!r} would both be at {a.time:g} s: give each "
                "pose its own time"
            )
    return tuple(poses)


def added(poses: Sequence[Pose], vertices: NDArray[np.float64], *, name: str | None,
          time: float | None) -> tuple[tuple[Pose, ...], int]:
    """The poses with a new one (default name ``pose K``, default time one second after
    the last), and its index in time order."""
    name = next_name(poses) if name is None else check_name(name, poses)
    if time is None:
        time = 0.0 if not poses else max(p.time for p in poses) + 1.0
    kept = np.array(vertices, dtype=np.float64)
    kept.setflags(write=False)
    pose = Pose(name, kept, check_time(time))
    new = _in_order([*poses, pose])
    return new, new.index(pose)


def renamed(poses: Sequence[Pose], index: int, name: str) -> tuple[Pose, ...]:
    index = check_index(poses, index)
    clean = check_name(name, poses, skip=index)
    old = poses[index]
    return tuple(Pose(clean, old.vertices, old.time) if i == index else p for i, p in enumerate(poses))


def retimed(poses: Sequence[Pose], index: int, time: float) -> tuple[Pose, ...]:
    index = check_index(poses, index)
    old = poses[index]
    return _in_order([Pose(old.name, old.vertices, check_time(time)) if i == index else p
                      for i, p in enumerate(poses)])


def removed(poses: Sequence[Pose], index: int) -> tuple[Pose, ...]:
    index = check_index(poses, index)
    return tuple(p for i, p in enumerate(poses) if i != index)


def check_index(poses: Sequence[Pose], index: object) -> int:
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) \
            or not 0 <= int(index) < len(poses):
        raise HcvisInputError(f"no pose {index!r}: there are {len(poses)} poses")
    return int(index)


def same_poses(a: Sequence[Pose], b: Sequence[Pose]) -> bool:
    return len(a) == len(b) and all(x.same(y) for x, y in zip(a, b))
