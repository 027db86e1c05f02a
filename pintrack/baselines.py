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
from pintrack.constraints import motion_model, pixel_flow
from pintrack.image import to_grey
from pintrack.pose import Pose, apply_step
from pintrack.raster import interior_mask, rasterize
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
        rows, cols = np.nonzero(interior_mask(ras.part_id, 1))
        if len(rows) == 0:
            return pose
        if len(rows) > self._max_points:
            pick = np.sort(self._rng.choice(len(rows), self._max_points, replace=False))
            rows, cols = rows[pick], cols[pick]
        part = ras.part_id[rows, cols].astype(np.intp)
        motion = motion_model(body, data, pose.q)
        jac = pixel_flow(motion, ras.points[rows, cols], part, cam.scale_px_per_m, cam.centre)
        a = jac.reshape(-1, jac.shape[2])
        b = flow_img[rows, cols].astype(np.float64).reshape(-1)
        hess = a.T @ a
        reg = 1e-3 * np.diag(np.diag(hess)) + 1e-6 * np.mean(np.diag(hess)) * np.eye(len(hess))
        step = np.linalg.solve(hess + reg, a.T @ b)
        return apply_step(body, data, pose, step)
