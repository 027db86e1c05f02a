"""Baselines a user could choose instead of pintrack, with the tracker's interface (for the benchmark).

- :class:`StaticTracker`: the initial pose held (the floor every method must beat).
- :class:`FlowFitTracker`: two stages, OpenCV's DIS dense optical flow between consecutive frames, then a
  least-squares fit of the articulated motion to that flow at the body's pixels (no brightness model).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import cv2
import numpy as np
from numpy.typing import NDArray

from pintrack.body import Body
from pintrack.camera import Camera
from pintrack.flowfit import flow_step
from pintrack.image import to_grey
from pintrack.pose import Pose, apply_step
from pintrack.raster import rasterize
from pintrack.tracker import FrameResult


class StaticTracker:
    """Reports the initial pose for every frame."""

    def __init__(self, body: Body, pose: Pose) -> None:
        """Hold ``pose``."""
        self.pose = Pose(body.clip(pose.q), pose.scale_px_per_m)

    def track(self, frames: Iterable[NDArray[np.generic]]) -> Iterator[FrameResult]:
        """One result per frame, all the initial pose."""
        for k, _ in enumerate(frames):
            yield FrameResult(k, self.pose.q.copy(), self.pose.scale_px_per_m)


class FlowFitTracker:
    """Dense optical flow (DIS), then the articulated motion fitted to it by damped least squares."""

    def __init__(self, body: Body, pose: Pose, max_points: int = 5000) -> None:
        """Start from ``pose``."""
        self.body = body
        self.pose = Pose(body.clip(pose.q), pose.scale_px_per_m)
        self._data = body.model.createData()
        self._dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)  # type: ignore[attr-defined]
        self._max_points = max_points
        self._rng = np.random.default_rng(0)

    def track(self, frames: Iterable[NDArray[np.generic]]) -> Iterator[FrameResult]:
        """One result per frame; the first is the initial pose."""
        prev: NDArray[np.uint8] | None = None
        for k, frame in enumerate(frames):
            grey = np.clip(to_grey(frame), 0, 255).astype(np.uint8)
            if prev is not None:
                self.pose = self._step(prev, grey)
            prev = grey
            yield FrameResult(k, self.pose.q.copy(), self.pose.scale_px_per_m)

    def _step(self, prev: NDArray[np.uint8], grey: NDArray[np.uint8]) -> Pose:
        body, data, pose = self.body, self._data, self.pose
        flow_img = self._dis.calc(prev, grey, None)
        cam = Camera(grey.shape[1], grey.shape[0], pose.scale_px_per_m)
        centres, rots = body.part_poses(pose.q, data)
        ras = rasterize(cam, centres, rots, np.array([p.semi_axes for p in body.parts]))
        step = flow_step(body, data, pose.q, cam, ras, flow_img, self._rng, self._max_points, reweight=1)
        return pose if step is None else apply_step(body, data, pose, step)
