"""Cages shared by the tests (plain arrays; each test makes its own Cage)."""

from __future__ import annotations

import numpy as np


def star(n_tips: int = 16, inner: float = 0.45) -> np.ndarray:
    """(2 n_tips, 2): a star-shaped concave polygon, counter-clockwise."""
    n = 2 * n_tips
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    radius = np.where(np.arange(n) % 2 == 0, 1.0, inner)
    return np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)


def trefoil(n: int = 48, amplitude: float = 0.2) -> np.ndarray:
    """(n, 2): a smooth concave (three-lobed) polygon with shallow reflex angles."""
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    radius = 1 + amplitude * np.cos(3 * angle)
    return np.stack([radius * np.cos(angle), 0.8 * radius * np.sin(angle)], axis=1)


def horseshoe(gap: float = 0.1, n_arc: int = 12) -> np.ndarray:
    """A U: two arms of width ~0.95 separated by a slot ``gap`` wide, 2 tall.

    Vertex 0 is the tip of the left arm, (-1, 2); the right arm's tip is (1, 2).
    """
    outer_angle = np.linspace(np.pi, 2 * np.pi, n_arc)
    outer = np.stack([np.cos(outer_angle), np.sin(outer_angle)], axis=1)
    inner_angle = np.linspace(2 * np.pi, np.pi, n_arc)[1:-1]
    r = gap / 2
    inner = np.stack([r * np.cos(inner_angle), r * np.sin(inner_angle)], axis=1)
    return np.array(
        [[-1.0, 2.0], *outer, [1.0, 2.0], [r, 2.0], [r, 0.0], *inner, [-r, 0.0], [-r, 2.0]]
    )


def points_near_edges(vertices: np.ndarray, per_edge: int, offset: float, rng) -> np.ndarray:
    """Points at distance ``offset`` from the polygon's edges, on both sides."""
    a = vertices
    b = np.roll(vertices, -1, axis=0)
    s = rng.random((len(a), per_edge))
    p = a[:, None] + s[..., None] * (b - a)[:, None]
    d = b - a
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1)[:, None]
    side = rng.choice([-1.0, 1.0], size=(len(a), per_edge))
    p = p + (side * offset)[..., None] * normal[:, None]
    return p.reshape(-1, 2)
