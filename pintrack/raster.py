"""Rasterising the body's ellipsoids: per-pixel part id and camera-frame surface point, with a z-buffer.

Under orthographic projection each pixel's viewing ray is the line (X, Y, Z) with X, Y fixed. For an
ellipsoid (x - c)^T M (x - c) = 1 with M = R diag(1/a^2) R^T, the ray meets it where
``M22 t^2 + 2 (M02 dx + M12 dy) t + (M00 dx^2 + 2 M01 dx dy + M11 dy^2 - 1) = 0`` with t = Z - cZ; the smaller
root is the visible (nearest) surface. The projected ellipse's half-extent in X is sqrt((R diag(a^2) R^T)_00).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pintrack.camera import Camera
from pintrack.kernels import covered_pixels, interior_pixels, raster_ellipsoids


@dataclass(frozen=True)
class Raster:
    """What the camera sees of the body at one pose.

    Attributes:
        part_id: (H, W) int16 index of the visible part per pixel, -1 for background.
        points: (H, W, 3) float64 camera-frame surface point per pixel [m] (undefined on background).
        normal_z: (H, W) float32 z component of the outward unit surface normal (-1 faces the camera).
    """

    part_id: NDArray[np.int16]
    points: NDArray[np.float64]
    normal_z: NDArray[np.float32]


def ellipse_extent(rotation: NDArray[np.float64], semi_axes: NDArray[np.float64]) -> NDArray[np.float64]:
    """(2,) float64 half-extent in X and Y of an ellipsoid's orthographic silhouette [m]."""
    cov = (rotation * semi_axes**2) @ rotation.T
    return np.sqrt(np.diag(cov)[:2])


def rasterize(
    camera: Camera,
    centres: NDArray[np.float64],
    rotations: NDArray[np.float64],
    semi_axes: NDArray[np.float64],
) -> Raster:
    """Rasterise ellipsoids at pixel centres with a z-buffer (self-occlusion).

    Parts partly or wholly outside the image are clipped; pixels of no part get id -1.

    Args:
        camera: the camera of the pyramid level to rasterise at.
        centres: (P, 3) camera-frame ellipsoid centres [m].
        rotations: (P, 3, 3) ellipsoid axes (columns) in the camera frame.
        semi_axes: (P, 3) semi-axes [m].
    """
    boxes, quadrics = _boxes_and_quadrics(camera, centres, rotations, semi_axes)
    part_id, points, normal_z = raster_ellipsoids(camera.height, camera.width, camera.scale_px_per_m,
                                                  np.asarray(camera.centre, dtype=np.float64), centres, quadrics,
                                                  boxes)
    return Raster(part_id=part_id, points=points, normal_z=normal_z)


def covered(
    camera: Camera,
    centres: NDArray[np.float64],
    rotations: NDArray[np.float64],
    semi_axes: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """(H, W) bool the pixels some ellipsoid covers: ``rasterize(...).part_id >= 0``, at a fraction of its cost.

    Args: as :func:`rasterize`'s.
    """
    boxes, quadrics = _boxes_and_quadrics(camera, centres, rotations, semi_axes)
    return covered_pixels(camera.height, camera.width, camera.scale_px_per_m,
                          np.asarray(camera.centre, dtype=np.float64), centres, quadrics, boxes)


def _boxes_and_quadrics(
    camera: Camera, centres: NDArray[np.float64], rotations: NDArray[np.float64], semi_axes: NDArray[np.float64],
) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """(P, 4) int each ellipsoid's pixel box (u0, u1, v0, v1) clipped to the image, and (P, 3, 3) its quadric."""
    h, w = camera.height, camera.width
    s = camera.scale_px_per_m
    cx, cy = camera.centre
    n = len(centres)
    boxes = np.zeros((n, 4), dtype=np.intp)
    quadrics = np.zeros((n, 3, 3))
    for k in range(n):
        c, r, a = centres[k], rotations[k], semi_axes[k]
        ext = ellipse_extent(r, a)
        u0 = int(np.floor(s * (c[0] - ext[0]) + cx))
        u1 = int(np.ceil(s * (c[0] + ext[0]) + cx))
        v0 = int(np.floor(s * (c[1] - ext[1]) + cy))
        v1 = int(np.ceil(s * (c[1] + ext[1]) + cy))
        boxes[k] = max(u0, 0), min(u1, w), max(v0, 0), min(v1, h)
        quadrics[k] = (r / a**2) @ r.T
    return boxes, quadrics


def interior_mask(part_id: NDArray[np.int16], margin: int = 1) -> NDArray[np.bool_]:
    """(H, W) bool body pixels at least ``margin`` pixels (4-neighbourhood steps) from any other label.

    Pixels at silhouettes and occlusion boundaries mix two motions (and the background) in their
    gradients and their brightness; they are left out of the constraints on purpose.
    """
    body = part_id >= 0
    rows, cols = np.flatnonzero(body.any(axis=1)), np.flatnonzero(body.any(axis=0))
    out = np.zeros_like(body)
    if not len(rows):
        return out
    # within the body's box and a pixel round it every body pixel has all its neighbours, and the erosion
    # never reaches past the body, so the box alone gives the same mask at a fraction of the frame's cost
    box = np.s_[max(rows[0] - 1, 0):rows[-1] + 2, max(cols[0] - 1, 0):cols[-1] + 2]
    out[box] = interior_pixels(part_id[box], margin)  # compiled: the erosion's steps
    return out
