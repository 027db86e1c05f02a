"""The scene behind the performer: a mosaic of the background's brightness, and where a frame departs from it.

The background moves as one (the camera pans, a backdrop drifts): the tracker measures its image motion
from frame to frame (``Tracker._background_shift``). Each frame's background pixels are written into a
mosaic held in the background's own coordinates, so a stretch of background hidden by the performer now
is still known from the frames that saw it. Predicted into a new frame, the mosaic says where that frame
shows background and where something else (the performer) stands in front of it: the evidence that tells
a limb placed on its pixels from one placed on the background or on the torso, which its first-frame
appearance alone cannot always do (BENCHMARKS.md).
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

_STILL_GREY = 6.0  # a pixel moved with the background if the frame before explains it within this [grey]


class BackgroundMosaic:
    """The background's brightness in its own coordinates, gathered from the frames' background pixels.

    A pixel ``x`` of the frame last added lies at ``x - offset + margin`` in the mosaic. Its state is the
    mosaic, a flag per mosaic pixel whether it was ever seen, and the last frame with its motion; memory
    is fixed by the frame size.

    Args:
        shape: (H, W) of the frames [px].
        margin: how far [px] the background may move before the mosaic is recentred (an integer shift of
            the mosaic, which loses what falls off its edge and never resamples it).
    """

    def __init__(self, shape: tuple[int, int], margin: int | None = None) -> None:
        """An empty mosaic for frames of ``shape``."""
        h, w = shape
        self.margin = int(margin if margin is not None else max(h, w) // 2)
        m = self.margin
        self._mosaic = np.zeros((h + 2 * m, w + 2 * m), dtype=np.float32)
        self._seen = np.zeros((h + 2 * m, w + 2 * m), dtype=np.uint8)
        self._offset = np.zeros(2)  # (2,) float64 [px], of the next frame once add has been given its shift
        self._shape = (h, w)
        self._last: NDArray[np.float32] | None = None  # the frame before the one added last
        self._last_shift: NDArray[np.float64] | None = None  # its background motion to the one added last

    def add(self, grey: NDArray[np.float32], background: NDArray[np.bool_], shift: NDArray[np.float64] | None) -> None:
        """Write a frame's background pixels into the mosaic, then move on by the background's motion.

        A pixel is written if ``background`` holds it (at least two pixels clear of the body) and, when the
        frame before is known, it moved with the background from there to within ``_STILL_GREY``: a limb the
        tracker has lost stands where its raster is not, and this keeps most of it out of the mosaic.

        Args:
            grey: (H, W) float32 the frame's smoothed brightness [grey].
            background: (H, W) bool the pixels the tracker holds to be background.
            shift: (2,) float64 the background's image motion from this frame to the next [px]; None where
                it could not be measured, which empties the mosaic (it can no longer be placed).
        """
        h, w = self._shape
        m = self.margin
        write = cv2.erode(background.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
        if self._last is not None and self._last_shift is not None:
            write &= np.abs(grey - _moved(self._last, self._last_shift)) < _STILL_GREY
        # mosaic pixel c shows frame pixel c + offset - margin
        to_frame = _translation(self._offset - m)
        size = (w + 2 * m, h + 2 * m)
        inverse = cv2.WARP_INVERSE_MAP
        value = cv2.warpAffine(grey, to_frame, size, flags=cv2.INTER_LINEAR | inverse, borderValue=0)
        # a mosaic pixel is written only where its whole bilinear footprint lies in the frame and is written
        keep = cv2.warpAffine(cv2.erode(write.astype(np.uint8), np.ones((3, 3), np.uint8), borderValue=0),
                              to_frame, size, flags=cv2.INTER_NEAREST | inverse, borderValue=0) > 0
        self._mosaic[keep] = value[keep]
        self._seen[keep] = 1
        self._last = grey
        self._last_shift = shift
        if shift is None:
            self._seen[:] = 0
            return
        self._offset = self._offset + shift
        if np.max(np.abs(self._offset)) > m / 2:
            self._recentre(np.round(self._offset).astype(int))

    def _recentre(self, by: NDArray[np.int_]) -> None:
        """Shift the mosaic by the integer ``by`` (2,) [px] so that the offset is near zero again."""
        dx, dy = int(by[0]), int(by[1])
        mosaic, seen = np.zeros_like(self._mosaic), np.zeros_like(self._seen)
        hh, ww = self._mosaic.shape
        # new pixel c + by holds old pixel c (the frame's pixel x now lies at x - (offset - by) + margin)
        src = np.s_[max(0, -dy):min(hh, hh - dy), max(0, -dx):min(ww, ww - dx)]
        dst = np.s_[max(0, dy):min(hh, hh + dy), max(0, dx):min(ww, ww + dx)]
        mosaic[dst], seen[dst] = self._mosaic[src], self._seen[src]
        self._mosaic, self._seen = mosaic, seen
        self._offset = self._offset - by

    def foreground(self, grey: NDArray[np.float32], low: float = 4.0, high: float = 12.0) -> NDArray[np.float32]:
        """(H, W) float32 evidence, in [-1, 1], that each pixel of the next frame is not background.

        The frame's departure from the mosaic predicted into it: -1 within ``low`` grey levels (background),
        +1 beyond ``high`` (something in front of it), linear between, and 0 where the mosaic never saw
        the background (no evidence either way).

        Args:
            grey: (H, W) float32 the next frame's smoothed brightness [grey] (the one ``add``'s shift led to).
            low: departures up to this are background [grey].
            high: departures beyond this are foreground [grey].
        """
        h, w = self._shape
        m = self.margin
        to_mosaic = _translation(m - self._offset)
        inverse = cv2.WARP_INVERSE_MAP
        predicted = cv2.warpAffine(self._mosaic, to_mosaic, (w, h), flags=cv2.INTER_LINEAR | inverse, borderValue=0)
        known = cv2.warpAffine(cv2.erode(self._seen, np.ones((3, 3), np.uint8), borderValue=0), to_mosaic, (w, h),
                               flags=cv2.INTER_NEAREST | inverse, borderValue=0) > 0
        evidence = np.clip((np.abs(grey - predicted) - 0.5 * (low + high)) / (0.5 * (high - low)), -1.0, 1.0)
        return np.where(known, evidence, 0.0).astype(np.float32)


def distance_outside(evidence: NDArray[np.float32], cap_px: float) -> NDArray[np.float32]:
    """(H, W) float32 each pixel's distance to the nearest pixel not held to be background [px], at most ``cap_px``.

    A pixel is held to be background where its evidence (:meth:`BackgroundMosaic.foreground`) is negative;
    where the mosaic never saw the background (evidence 0) it is not, so a place the background says nothing
    about costs nothing. The background is opened by 5 px first (the foreground closed): some of the
    performer's pixels match the background behind them by chance, and those holes would otherwise give the
    body's interior distances of a pixel or two.

    Args:
        evidence: (H, W) float32 foreground evidence in [-1, 1].
        cap_px: the largest distance reported [px] (beyond it a pixel is as far as can be told).
    """
    kernel = np.ones((5, 5), np.uint8)
    held = cv2.dilate(cv2.erode((evidence < 0).astype(np.uint8), kernel, borderValue=1), kernel, borderValue=0)
    return np.minimum(cv2.distanceTransform(held, cv2.DIST_L2, 3), cap_px).astype(np.float32)


def _moved(grey: NDArray[np.float32], shift: NDArray[np.float64]) -> NDArray[np.float32]:
    """(H, W) float32 ``grey`` moved by ``shift`` (2,) [px]: what the next frame's background would show."""
    h, w = grey.shape
    mat = _translation(-shift)
    return np.asarray(cv2.warpAffine(grey, mat, (w, h), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                     borderMode=cv2.BORDER_REPLICATE), dtype=np.float32)


def _translation(by: NDArray[np.float64]) -> NDArray[np.float32]:
    """(2, 3) float32 the affine map x -> x + ``by`` (2,) [px], for ``cv2.warpAffine``'s inverse map."""
    return np.array([[1.0, 0.0, by[0]], [0.0, 1.0, by[1]]], dtype=np.float32)
