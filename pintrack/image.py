"""Image preparation: grey levels, the coarse-to-fine pyramid, gradients and sub-pixel sampling."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class Level:
    """One pyramid level of a frame.

    Attributes:
        stack: (H, W, 3) float32 smoothed brightness and its gradients (I, Ix, Iy) [grey, grey/px].
    """

    stack: NDArray[np.float32]

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of the level."""
        return self.stack.shape[0], self.stack.shape[1]

    def at_pixels(self, rows: NDArray[np.intp], cols: NDArray[np.intp]) -> NDArray[np.float32]:
        """(N, 3) float32 (I, Ix, Iy) at integer pixels (pixel centres)."""
        return self.stack[rows, cols]

    def sample(self, uv: NDArray[np.float64]) -> tuple[NDArray[np.float32], NDArray[np.bool_]]:
        """Bilinear (I, Ix, Iy) at continuous pixel coordinates.

        Args:
            uv: (N, 2) float64 continuous coordinates (pixel centres at +0.5) [px].

        Returns:
            (N, 3) float32 samples and (N,) bool whether each point lies inside the image.
        """
        h, w = self.shape
        if len(uv) == 0:
            return np.zeros((0, 3), dtype=np.float32), np.zeros(0, dtype=bool)
        n = len(uv)
        # the points folded into rows of 64: remap runs a third faster on such maps than on one column, and
        # its maps must have fewer than 2**15 rows (wider rows past two million points)
        width = 64 * (1 + n // (64 * 32767))
        flat_x = np.zeros(n + (-n % width), dtype=np.float32)
        flat_y = np.zeros_like(flat_x)
        x, y = flat_x[:n], flat_y[:n]
        np.subtract(uv[:, 0], 0.5, out=x, casting="unsafe")
        np.subtract(uv[:, 1], 0.5, out=y, casting="unsafe")
        inside = (x >= 0) & (y >= 0) & (x <= w - 1) & (y <= h - 1)
        mx, my = flat_x.reshape(-1, width), flat_y.reshape(-1, width)
        out = cv2.remap(self.stack, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        return np.asarray(out, dtype=np.float32).reshape(-1, 3)[:n], inside


def to_grey(frame: NDArray[np.generic]) -> NDArray[np.float32]:
    """(H, W) float32 grey levels in [0, 255] of a (H, W) or (H, W, 3) BGR frame."""
    arr = np.asarray(frame)
    if arr.ndim == 3:
        arr = cv2.cvtColor(arr.astype(np.uint8) if arr.dtype != np.uint8 else arr, cv2.COLOR_BGR2GRAY)
    return arr.astype(np.float32)


def pyramid(frame: NDArray[np.generic], levels: int, sigma: float = 0.8) -> list[Level]:
    """The frame's pyramid, level 0 first, each level smoothed and differentiated.

    Args:
        frame: (H, W) or (H, W, 3) image.
        levels: number of levels (1 = full resolution only).
        sigma: Gaussian pre-smoothing [px] applied at every level before the gradients.
    """
    grey = to_grey(frame)
    out = []
    img = grey
    for k in range(levels):
        if k:
            img = np.asarray(cv2.pyrDown(img), dtype=np.float32)
        sm = cv2.GaussianBlur(img, (0, 0), sigma) if sigma > 0 else img
        ix = cv2.Sobel(sm, cv2.CV_32F, 1, 0, ksize=3, scale=1 / 8)
        iy = cv2.Sobel(sm, cv2.CV_32F, 0, 1, ksize=3, scale=1 / 8)
        out.append(Level(np.dstack([sm, ix, iy])))
    return out
