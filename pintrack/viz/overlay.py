"""Overlay drawing: the body's ellipsoid outlines and skeleton on video frames."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from pintrack.body import Body
from pintrack.camera import Camera
from pintrack.errors import ResultError

_COLOURS = {"left": (230, 120, 40), "right": (40, 60, 230), "centre": (60, 220, 220)}  # BGR


def ellipse_outline(
    camera: Camera, centre: NDArray[np.float64], rotation: NDArray[np.float64], semi_axes: NDArray[np.float64],
    n: int = 48,
) -> NDArray[np.float64]:
    """(n, 2) float64 pixel outline of an ellipsoid's orthographic silhouette.

    The silhouette of x = c + R diag(a) u (|u| = 1) projected by P is the ellipse with covariance
    P R diag(a^2) R^T P^T; its boundary is c' + L (cos t, sin t) with L L^T that 2x2 covariance.
    """
    cov = ((rotation * semi_axes**2) @ rotation.T)[:2, :2]
    chol = np.linalg.cholesky(cov + 1e-12 * np.eye(2))
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pts = centre[:2][None, :] + (chol @ np.stack([np.cos(t), np.sin(t)])).T
    return camera.scale_px_per_m * pts + camera.centre


def draw_pose(frame: NDArray[np.uint8], body: Body, q: NDArray[np.float64], scale_px_per_m: float) -> NDArray[np.uint8]:
    """A copy of a (H, W, 3) uint8 BGR frame with the body's outlines and skeleton at (q, scale) drawn on it."""
    out = frame.copy()
    cam = Camera(out.shape[1], out.shape[0], scale_px_per_m)
    data = body.model.createData()
    centres, rots = body.part_poses(q, data)
    for k, part in enumerate(body.parts):
        poly = ellipse_outline(cam, centres[k], rots[k], part.semi_axes)
        cv2.polylines(out, [np.round(poly * 4).astype(np.int32)], True, _COLOURS[part.side], 1, cv2.LINE_AA, 2)
    model = body.model
    for g in body.groups:
        j = g.joint_ids[0]
        a = cam.project(data.oMi[model.parents[j]].translation)
        b = cam.project(data.oMi[j].translation)
        cv2.line(out, tuple(np.round(a * 4).astype(int)), tuple(np.round(b * 4).astype(int)), (255, 255, 255), 1,
                 cv2.LINE_AA, 2)
        cv2.circle(out, tuple(np.round(b * 4).astype(int)), 8, (255, 255, 255), -1, cv2.LINE_AA, 2)
    return out


class VideoWriter:
    """Writes (H, W, 3) uint8 BGR frames to a video file (MPEG-4 for .mp4, lossless FFV1 for .mkv)."""

    def __init__(self, path: str | Path, fps: float, size: tuple[int, int]) -> None:
        """Open ``path`` for frames of ``size`` = (width, height).

        Raises:
            ResultError: the file cannot be opened for writing.
        """
        self.path = Path(path)
        fourcc = "FFV1" if self.path.suffix.lower() == ".mkv" else "mp4v"
        code = cv2.VideoWriter_fourcc(*fourcc)  # type: ignore[attr-defined]  # missing from OpenCV's stubs
        self._w = cv2.VideoWriter(str(self.path), code, float(fps), size)
        if not self._w.isOpened():
            raise ResultError(f"cannot write video {str(self.path)!r}")

    def write(self, frame: NDArray[np.uint8]) -> None:
        """Append one frame."""
        self._w.write(frame)

    def close(self) -> None:
        """Finish the file."""
        self._w.release()

    def __enter__(self) -> VideoWriter:
        """Context manager entry."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close on exit."""
        self.close()
