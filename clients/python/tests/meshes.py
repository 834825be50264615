"""Small meshes for the tests."""

from __future__ import annotations

from typing import Tuple

import numpy as np


def grid(n: int, size: float = 1.0) -> Tuple[np.ndarray, np.ndarray]:
    """An n x n vertex grid in the unit square: (triangles (T, 3) int64, uv (V, 2) float64)."""
    xs = np.linspace(0.0, size, n)
    X, Y = np.meshgrid(xs, xs)
    uv = np.stack([X.ravel(), Y.ravel()], axis=1)
    j, i = np.mgrid[0 : n - 1, 0 : n - 1]
    a = (j * n + i).ravel()
    b, c, d = a + 1, a + n, a + n + 1
    tris = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
    return tris.astype(np.int64), uv


def flat(uv: np.ndarray, z: float = 0.0) -> np.ndarray:
    """Positions of a flat sheet at height z."""
    return np.column_stack([uv, np.full(len(uv), z)])


def crossing_sheets(n: int = 6) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two square sheets in one mesh, the second standing upright through the first's middle.

    Returns (triangles, uv, positions): the sheets intersect along a line from boundary to
    boundary of the upright sheet.
    """
    tri, uv = grid(n)
    v = len(uv)
    tris = np.concatenate([tri, tri + v])
    uvs = np.concatenate([uv, uv + [2.0, 0.0]])
    a = flat(uv)
    # Upright sheet: x in [0.2, 0.8]... spans z in [-0.5, 0.5] at y = 0.5 + small offset.
    b = np.column_stack([0.1 + 0.8 * uv[:, 0], np.full(v, 0.5 + 1e-3 * np.pi), uv[:, 1] - 0.5])
    return tris, uvs, np.concatenate([a, b])
