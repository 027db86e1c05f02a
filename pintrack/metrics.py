"""Accuracy against ground truth: 2D error of joint and part centres, root-relative 3D error, angle error."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from pintrack.body import Body
from pintrack.camera import Camera


def keypoints(body: Body, q: NDArray[np.float64], data: pin.Data | None = None) -> NDArray[np.float64]:
    """(G + P, 3) float64 camera-frame joint-group centres then part centres at q [m]."""
    data = body.model.createData() if data is None else data
    centres, _ = body.part_poses(q, data)
    joints = np.array([data.oMi[g.joint_ids[0]].translation for g in body.groups])
    return np.vstack([joints, centres])


@dataclass(frozen=True)
class FrameErrors:
    """Per-frame errors of an estimate against ground truth.

    Attributes:
        px: (T,) float64 mean 2D error of joint and part centres [px].
        mm: (T,) float64 mean root-relative 3D error of the same points [mm].
        deg: (T,) float64 mean absolute joint-angle error [deg].
        joint_deg: (T, J) float64 absolute error of each joint angle, in the body's joint order [deg].
    """

    px: NDArray[np.float64]
    mm: NDArray[np.float64]
    deg: NDArray[np.float64]
    joint_deg: NDArray[np.float64]


def frame_errors(
    body: Body,
    q_true: NDArray[np.float64],
    scale_true: NDArray[np.float64],
    q_est: NDArray[np.float64],
    scale_est: NDArray[np.float64],
    size: tuple[int, int],
) -> FrameErrors:
    """Errors of an estimated sequence.

    Args:
        body: the body of both sequences.
        q_true: (T, nq) ground-truth configurations.
        scale_true: (T,) their scales [px/m].
        q_est: (T, nq) estimates.
        scale_est: (T,) their scales [px/m].
        size: (width, height) of the frames [px].
    """
    data = body.model.createData()
    t = len(q_true)
    px, mm = np.zeros(t), np.zeros(t)
    for k in range(t):
        kt = keypoints(body, q_true[k], data)
        ke = keypoints(body, q_est[k], data)
        ut = Camera(size[0], size[1], float(scale_true[k])).project(kt)
        ue = Camera(size[0], size[1], float(scale_est[k])).project(ke)
        px[k] = np.mean(np.linalg.norm(ut - ue, axis=1))
        rt = kt - q_true[k, :3]
        re = ke - q_est[k, :3]
        mm[k] = 1000.0 * np.mean(np.linalg.norm(rt - re, axis=1))
    joint_deg = np.degrees(np.abs(np.asarray(q_true)[:, 7:] - np.asarray(q_est)[:, 7:]))
    deg = joint_deg.mean(axis=1)
    return FrameErrors(px=px, mm=mm, deg=deg, joint_deg=joint_deg)


def shoulder_width_errors(
    projected: NDArray[np.float64], detected: NDArray[np.float64], left_shoulder: NDArray[np.float64],
    right_shoulder: NDArray[np.float64],
) -> NDArray[np.float64]:
    """2D distances between tracked and detected keypoints in shoulder widths (a size-free score for real video).

    Args:
        projected: (T, M, 2) float64 tracked keypoints [px].
        detected: (T, M, 2) float64 keypoints of a detector [px].
        left_shoulder: (T, 2) float64 the detector's left shoulder [px].
        right_shoulder: (T, 2) float64 and right shoulder [px].

    Returns:
        (T, M) float64 errors divided by each frame's detected shoulder width.
    """
    width = np.linalg.norm(left_shoulder - right_shoulder, axis=-1)
    return np.asarray(np.linalg.norm(projected - detected, axis=-1) / np.maximum(width, 1e-9)[:, None])
