"""The scaled orthographic camera: pixel = s * (X, Y) + (W/2, H/2).

Camera frame: x right, y down, z forward. Pixel (0, 0) is the top-left pixel, whose centre is at
(0.5, 0.5) in these continuous coordinates. Pyramid level l halves the image l times: a point's level-l
coordinates are its level-0 coordinates divided by 2**l (pixel edges stay aligned), so the level-l camera
has scale s / 2**l and centre (W/2, H/2) / 2**l.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

# The default body frame (x forward, y left, z up) of a body facing the camera, as a rotation into the camera
# frame (x right, y down, z forward): body x -> -z, body y -> +x (the body's left is the image's right),
# body z -> -y.
FACING_CAMERA = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])


@dataclass(frozen=True)
class Camera:
    """A scaled orthographic camera for one image size and scale.

    Attributes:
        width: image width [px].
        height: image height [px].
        scale_px_per_m: the scale s [px/m].
    """

    width: int
    height: int
    scale_px_per_m: float

    @property
    def centre(self) -> NDArray[np.float64]:
        """(2,) float64 image centre (W/2, H/2) [px]."""
        return np.array([self.width / 2.0, self.height / 2.0])

    def project(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Project camera-frame points.

        Args:
            points: (..., 3) camera-frame points [m].

        Returns:
            (..., 2) float64 continuous pixel coordinates (u, v) [px].
        """
        p = np.asarray(points)
        out = np.empty(p.shape[:-1] + (2,))
        # column by column: numpy's element-wise loops over rows of 2 or 3 values cost ten times more
        np.multiply(p[..., 0], self.scale_px_per_m, out=out[..., 0])
        out[..., 0] += self.width / 2.0
        np.multiply(p[..., 1], self.scale_px_per_m, out=out[..., 1])
        out[..., 1] += self.height / 2.0
        return out

    def unproject(self, pixels: NDArray[np.float64], depth: NDArray[np.float64] | float = 0.0) -> NDArray[np.float64]:
        """Camera-frame points that project to ``pixels``.

        Args:
            pixels: (..., 2) pixel coordinates [px].
            depth: (...) or scalar Z of the points [m].

        Returns:
            (..., 3) float64 camera-frame points [m].
        """
        xy = (np.asarray(pixels, dtype=np.float64) - self.centre) / self.scale_px_per_m
        z = np.broadcast_to(np.asarray(depth, dtype=np.float64), xy.shape[:-1])
        return np.concatenate([xy, z[..., None]], axis=-1)

    def at_level(self, level: int) -> Camera:
        """The camera of pyramid level ``level`` (0 is full resolution)."""
        f = 2**level
        return Camera(-(-self.width // f), -(-self.height // f), self.scale_px_per_m / f)
