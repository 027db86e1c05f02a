"""Motions to render: the procedural Tai Chi-like default, and the :class:`Motion` container."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pintrack.body import Body
from pintrack.camera import FACING_CAMERA
from pintrack.errors import OptionError
from pintrack.pose import matrix_to_quat_xyzw
from pintrack.reparam import axis_angle_matrix


@dataclass(frozen=True)
class Motion:
    """A ground-truth motion in the camera frame.

    Attributes:
        q: (T, nq) float64 configurations.
        scale: (T,) float64 projection scales [px/m].
        fps: frames per second.
        name: a short label.
    """

    q: NDArray[np.float64]
    scale: NDArray[np.float64]
    fps: float
    name: str

    def __len__(self) -> int:
        """Number of frames."""
        return len(self.q)


def root_orientation(yaw: float, pitch: float = 0.0, roll: float = 0.0) -> NDArray[np.float64]:
    """(4,) xyzw of a body facing the camera, turned by yaw (about its up axis), pitch and roll [rad]."""
    r = FACING_CAMERA @ axis_angle_matrix(np.array([0.0, 0.0, 1.0]), yaw)
    r = r @ axis_angle_matrix(np.array([0.0, 1.0, 0.0]), pitch) @ axis_angle_matrix(np.array([1.0, 0.0, 0.0]), roll)
    return matrix_to_quat_xyzw(r)


def _standing_height(body: Body) -> float:
    """Camera-frame y of the root that centres the upright neutral body vertically [m]."""
    centres, rots = body.part_poses(body.neutral())
    half = np.array([np.sqrt(((r * p.semi_axes**2) @ r.T)[2, 2]) for r, p in zip(rots, body.parts, strict=True)])
    top, bottom = np.max(centres[:, 2] + half), np.min(centres[:, 2] - half)
    return float((top + bottom) / 2)  # body z up is camera -y: the middle lands on the image centre


def check_motion_timing(n_frames: int, fps: float, speed: float) -> None:
    """Refuse a motion's frame count, frame rate [1/s] or time factor that cannot make frames.

    Raises:
        OptionError: ``n_frames`` is under 1, or ``fps`` or ``speed`` is not positive (or not finite).
    """
    if n_frames < 1:
        raise OptionError(f"frames {n_frames} must be 1 or more")
    for name, value in (("fps", fps), ("speed", speed)):
        if not (np.isfinite(value) and value > 0):
            raise OptionError(f"{name} {value} must be a positive number")


def taichi_motion(
    body: Body, n_frames: int = 120, fps: float = 30.0, scale_px_per_m: float = 100.0, speed: float = 1.0,
    camera_pan: bool = True, crossing: bool = False,
) -> Motion:
    """Slow, large 3D arm and torso rotations in the manner of Tai Chi, with camera pan and depth change.

    The left arm passes through 90 degrees of abduction (the shoulder's gimbal singularity) around t = 2 s.
    Joints of the default body are scripted by name; any other joint (another body's) sways smoothly
    about a point a quarter of the way from rest to mid-range, by 15 % of its range (at most 0.3 rad)
    either way, with a phase and period drawn from a fixed seed. The body stands centred in the image,
    whatever its proportions.

    Args:
        body: the body (joint names of the default body are used where present).
        n_frames: number of frames.
        fps: frame rate [1/s].
        scale_px_per_m: mean projection scale [px/m] (100 px/m: a 1.70 m body is 170 px tall).
        speed: time factor (2 = the same motion twice as fast).
        camera_pan: the camera pans (the whole scene slides sideways); else it stands still.
        crossing: strong self-occlusion instead: both forearms sweep across the front of the torso and
            past each other while the torso turns, hiding much of it and of each other.

    Raises:
        OptionError: ``n_frames`` is under 1, or ``fps`` or ``speed`` is not positive.
    """
    check_motion_timing(n_frames, fps, speed)
    t = speed * np.arange(n_frames) / fps
    w = 2 * np.pi / 6.0
    angles: dict[str, NDArray[np.float64]] = {}
    for side, ph in (("left", 0.0), ("right", np.pi)):
        angles[f"{side}_shoulder_flexion"] = 0.8 + 0.6 * np.sin(w * t + ph)
        angles[f"{side}_shoulder_abduction"] = 0.75 + 0.8 * np.sin(w * t * 0.8 + ph + 0.4)
        angles[f"{side}_shoulder_rotation"] = 0.3 * np.sin(w * t * 1.1 + ph)
        angles[f"{side}_elbow_flexion"] = 0.9 + 0.5 * np.sin(w * t + ph + 1.0)
        angles[f"{side}_elbow_pronation"] = 0.4 * np.sin(w * t * 0.7 + ph)
        angles[f"{side}_wrist_flexion"] = 0.3 * np.sin(w * t * 1.3 + ph)
        angles[f"{side}_wrist_deviation"] = 0.2 * np.sin(w * t * 0.9 + ph)
        angles[f"{side}_hip_flexion"] = 0.25 + 0.15 * np.sin(w * t + ph)
        angles[f"{side}_hip_abduction"] = 0.12 + 0.05 * np.sin(w * t * 0.5 + ph)
        angles[f"{side}_hip_rotation"] = 0.15 * np.sin(w * t * 0.5 + ph)
        angles[f"{side}_knee_flexion"] = 0.45 + 0.2 * np.sin(w * t + ph + 0.5)
    if crossing:
        for side, ph in (("left", 0.0), ("right", np.pi)):
            angles[f"{side}_shoulder_flexion"] = 1.0 + 0.35 * np.sin(w * t + ph)
            angles[f"{side}_shoulder_abduction"] = -0.35 + 0.25 * np.sin(w * t * 1.5 + ph)
            angles[f"{side}_shoulder_rotation"] = -0.55 - 0.45 * np.sin(w * t * 1.5 + ph + 0.5)  # inwards
            angles[f"{side}_elbow_flexion"] = 1.5 + 0.4 * np.sin(w * t + ph + 1.0)
    q = np.tile(body.neutral(), (n_frames, 1))
    rng = np.random.default_rng(7)
    for i, name in enumerate(body.joint_names):
        lo, hi = body.lower[i], body.upper[i]
        if name in angles:
            q[:, 7 + i] = angles[name]
            continue
        rest = np.clip(0.0, lo, hi)
        centre = rest + 0.25 * (0.5 * (lo + hi) - rest)  # a little way from rest towards mid-range
        amp = min(0.15 * (hi - lo), 0.3)
        q[:, 7 + i] = centre + amp * np.sin(w * t * rng.uniform(0.5, 1.2) + rng.uniform(0, 2 * np.pi))
    q[:, 7:] = np.clip(q[:, 7:], body.lower, body.upper)
    yaw = 0.35 + 0.5 * np.sin(w * t * 0.6)
    pitch = 0.08 * np.sin(w * t * 0.9)
    roll = 0.05 * np.sin(w * t * 0.7)
    for k in range(n_frames):
        q[k, 3:7] = root_orientation(yaw[k], pitch[k], roll[k])
    pan = 0.25 * np.sin(w * t * 0.35) * camera_pan  # camera pan: the whole scene slides in the camera frame
    q[:, 0] = 0.12 * np.sin(w * t * 0.5) + pan
    q[:, 1] = _standing_height(body) + 0.03 * (angles["left_knee_flexion"] - 0.45)
    q[:, 2] = 3.0
    scale = scale_px_per_m * (1.0 + 0.06 * np.sin(w * t * 0.4))
    return Motion(q=q, scale=scale, fps=fps, name="crossing" if crossing else "taichi")
