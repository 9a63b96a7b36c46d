"""The centroid of the feasible tensions when r − d = 2, one instance at a time: the compiled twin of
:func:`distributors.methods.tension.centres.barycentres` after its null-space basis and minimum-norm start.

In the null-space coordinates z (τ = τ₀ + Nz) the feasible set is the polygon
{z : nᵢ·z ≤ oᵢ} of the 2r lines of the bounds. Its vertices are the
intersections of pairs of lines that satisfy every bound (each line with its
own tolerance), and the answer is the polygon's area centroid, or the mean of
its vertices where it is flat (Gouttefarde et al. 2015). The rules and
tolerances are the numpy reference's, which the tests hold this to; the sums
are taken in another order, so the answers agree to round-off.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from distributors.kernels.warmup import read_only, warm_up


@njit(cache=True, nogil=True, error_model="numpy")
def _centroid_one(normals, offsets, tolerance, vertices, usable, angles, centre):
    """The centroid (into ``centre``) of the polygon {z : normals·z ≤ offsets}; False where it has no vertex."""
    lines = normals.shape[0]
    count = 0
    pair = 0
    for i in range(lines):
        for j in range(i + 1, lines):
            a, b, c, d = normals[i, 0], normals[i, 1], normals[j, 0], normals[j, 1]
            det = a * d - b * c
            solvable = abs(det) > 1e-12
            safe = det if solvable else 1.0
            x = (offsets[i] * d - offsets[j] * b) / safe
            y = (a * offsets[j] - c * offsets[i]) / safe
            vertices[pair, 0], vertices[pair, 1] = x, y
            inside = solvable
            if inside:
                for k in range(lines):
                    if not (offsets[k] - (normals[k, 0] * x + normals[k, 1] * y) >= -tolerance[k]):
                        inside = False
                        break
            usable[pair] = inside
            count += inside
            pair += 1
    if count == 0:
        return False
    mean_x, mean_y = 0.0, 0.0
    for p in range(pair):
        if usable[p]:
            mean_x += vertices[p, 0]
            mean_y += vertices[p, 1]
    mean_x /= count
    mean_y /= count
    extent = 0.0
    for p in range(pair):
        vertices[p, 0] -= mean_x
        vertices[p, 1] -= mean_y
        if usable[p]:
            angles[p] = np.arctan2(vertices[p, 1], vertices[p, 0])
            extent = max(extent, abs(vertices[p, 0]), abs(vertices[p, 1]))
        else:
            angles[p] = np.inf
    order = np.argsort(angles[:pair])
    area, moment_x, moment_y = 0.0, 0.0, 0.0
    for q in range(count):  # the usable vertices by angle, then back to the first: unused slots add no area
        p, s = order[q], order[(q + 1) % count]
        x0, y0, x1, y1 = vertices[p, 0], vertices[p, 1], vertices[s, 0], vertices[s, 1]
        cross = x0 * y1 - x1 * y0
        area += cross
        moment_x += (x0 + x1) * cross
        moment_y += (y0 + y1) * cross
    area *= 0.5
    centre[0], centre[1] = mean_x, mean_y
    if abs(area) > 1e-12 * max(extent, 1e-300) ** 2:
        centre[0] += moment_x / (6.0 * area)
        centre[1] += moment_y / (6.0 * area)
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def _centroids(normals, offsets, tolerance, centres, found):
    lines = normals.shape[1]
    pairs = lines * (lines - 1) // 2
    vertices = np.empty((pairs, 2))
    usable = np.empty(pairs, dtype=np.bool_)
    angles = np.empty(pairs)
    for n in range(normals.shape[0]):
        found[n] = _centroid_one(normals[n], offsets[n], tolerance[n], vertices, usable, angles, centres[n])


def polygon_centroids(normals: np.ndarray, offsets: np.ndarray, tolerance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centroids (N, 2) of the polygons {z : normals·z ≤ offsets} (normals (N, L, 2), offsets and tolerances (N, L)),
    and where each has a vertex; see :func:`distributors.methods.tension.centres.barycentres`."""
    arrays = (np.ascontiguousarray(array, dtype=np.float64) for array in (normals, offsets, tolerance))
    normals, offsets, tolerance = read_only(*arrays)
    centres = np.zeros((normals.shape[0], 2))
    found = np.zeros(normals.shape[0], dtype=np.bool_)
    _centroids(normals, offsets, tolerance, centres, found)
    return centres, found


@warm_up
def _warm_up() -> None:
    square = np.array([[[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]])
    polygon_centroids(square, np.ones((1, 4)), np.full((1, 4), 1e-9))
