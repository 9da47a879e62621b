"""Hypothesis strategies for general simple polygons (not only star-shaped ones).

* :func:`untangled_walks` — random points joined in a random order, then made simple
  by 2-opt moves (reverse the chain between two crossing edges: the perimeter shrinks,
  so it ends with no crossing); the result is any simple polygon, spirals and zigzags
  included, not only star-shaped ones;
* :func:`combs` — a bar with teeth of random widths, gaps and heights (deep notches);
* :func:`simple_polygons` — either.

Every polygon is checked here, independently of hcvis's own validator, to be *robustly*
simple: non-adjacent edges at least ``CLEARANCE`` of its size apart, no angle sharper
than ``MIN_ANGLE`` degrees, no vertex in the middle of a straight run. So hcvis must
accept each of them: a test that gets a refusal fails.
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

#: Non-adjacent edges are at least this fraction of the polygon's size apart.
CLEARANCE = 0.01
#: No interior or exterior angle sharper than this (degrees).
MIN_ANGLE = 4.0


def _segment_distance(p0, p1, q0, q1):
    """Distances between segments p0p1 and q0q1 (broadcast (..., 2) arrays)."""

    def point_segment(x, a, b):
        ab = b - a
        t = np.clip(((x - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0, 1)
        return np.linalg.norm(x - (a + t[..., None] * ab), axis=-1)

    d = np.minimum.reduce([point_segment(p0, q0, q1), point_segment(p1, q0, q1),
                           point_segment(q0, p0, p1), point_segment(q1, p0, p1)])
    return np.where(_proper_crossing(p0, p1, q0, q1), 0.0, d)


def _orient(a, b, c):
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def _proper_crossing(p0, p1, q0, q1):
    return ((_orient(p0, p1, q0) > 0) != (_orient(p0, p1, q1) > 0)) & (
        (_orient(q0, q1, p0) > 0) != (_orient(q0, q1, p1) > 0)
    )


def clearance(vertices: np.ndarray) -> float:
    """Smallest distance between two non-adjacent edges, over the polygon's size."""
    v = np.asarray(vertices, dtype=float)
    n = len(v)
    a, b = v, np.roll(v, -1, axis=0)
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))  # edges 0 and n-1 share vertex 0
    i, j = i[keep], j[keep]
    if i.size == 0:
        return np.inf
    size = float(np.ptp(v, axis=0).max())
    return float(_segment_distance(a[i], b[i], a[j], b[j]).min()) / size


def smallest_angle(vertices: np.ndarray) -> float:
    """Smallest angle (degrees) between the two edges at a vertex, either side, and how
    far from a straight run: min over vertices of min(angle, 360 - angle, |180 - angle|)."""
    v = np.asarray(vertices, dtype=float)
    before = np.roll(v, 1, axis=0) - v
    after = np.roll(v, -1, axis=0) - v
    cos = (before * after).sum(1) / (np.linalg.norm(before, axis=1) * np.linalg.norm(after, axis=1))
    angle = np.degrees(np.arccos(np.clip(cos, -1, 1)))  # 0..180
    return float(np.minimum(angle, 180 - angle).min())


def robustly_simple(vertices: np.ndarray) -> bool:
    return clearance(vertices) >= CLEARANCE and smallest_angle(vertices) >= MIN_ANGLE


def _untangle(v: np.ndarray) -> np.ndarray:
    """2-opt: reverse the chain between two properly crossing edges until none cross."""
    v = v.copy()
    n = len(v)
    for _ in range(20 * n * n):
        a, b = v, np.roll(v, -1, axis=0)
        i, j = np.triu_indices(n, k=2)
        keep = ~((i == 0) & (j == n - 1))
        i, j = i[keep], j[keep]
        crossing = _proper_crossing(a[i], b[i], a[j], b[j])
        if not crossing.any():
            return v
        k = int(np.flatnonzero(crossing)[0])
        v[i[k] + 1 : j[k] + 1] = v[i[k] + 1 : j[k] + 1][::-1].copy()
    return v


@st.composite
def untangled_walks(draw, *, min_vertices: int = 4, max_vertices: int = 12):
    """(n, 2) float: a simple polygon through n random points (2-opt untangled)."""
    n = draw(st.integers(min_vertices, max_vertices))
    coordinate = st.floats(0.0, 1.0, allow_nan=False, allow_infinity=False)
    points = np.array(draw(st.lists(st.tuples(coordinate, coordinate), min_size=n, max_size=n)))
    v = _untangle(points)
    assume(np.ptp(v, axis=0).min() > 0.2)  # not a sliver
    assume(robustly_simple(v))
    return v[::-1] if draw(st.booleans()) else v


@st.composite
def combs(draw):
    """(n, 2) float: a bar 0.2 high with 1-5 teeth of random width, gap and height."""
    k = draw(st.integers(1, 5))
    widths = draw(st.lists(st.floats(0.05, 0.3), min_size=k, max_size=k))
    gaps = draw(st.lists(st.floats(0.03, 0.3), min_size=k + 1, max_size=k + 1))
    heights = draw(st.lists(st.floats(0.1, 1.0), min_size=k, max_size=k))
    x = gaps[0]
    top = []  # along the top, left to right: up a tooth, across, down
    for w, g, h in zip(widths, gaps[1:], heights):
        top += [(x, 0.2), (x, 0.2 + h), (x + w, 0.2 + h), (x + w, 0.2)]
        x += w + g
    v = np.array([(0.0, 0.0), (x, 0.0), (x, 0.2), *top[::-1], (0.0, 0.2)])
    assume(robustly_simple(v))
    return v[::-1] if draw(st.booleans()) else v


def simple_polygons():
    """General simple polygons: untangled random walks or combs."""
    return st.one_of(untangled_walks(), combs())
