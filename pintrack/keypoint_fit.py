"""The initial pose from 2D keypoints: scaled-orthographic inverse kinematics on Pinocchio.

The unknowns are the scale s, the root's image position, its rotation and every joint angle. Each keypoint
with a map entry and enough visibility gives two residuals, s * (R_k p_k + t_k)_xy + c - u_k [px], weighted
by its visibility. What one view cannot settle is settled by priors, as residuals in the same pixel units:

- a joint-angle prior pulls every angle towards the body's neutral pose (arms hanging, legs straight), so a
  chain without keypoints (legs below the picture) stays neutral and an elbow that could bend towards or away
  from the camera bends the way a relaxed arm does (the other way usually needs a joint at its limit);
- a torso prior pulls the root towards facing the camera upright, which settles turning (yaw) against
  shoulder width when the hips are out of view.

The fit starts from a few arm postures and keeps the one with the least cost, since depth ambiguities give
local minima a single start can fall into.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.optimize import least_squares

from pintrack.body import Body
from pintrack.camera import FACING_CAMERA
from pintrack.errors import KeypointError
from pintrack.keypoints import KeypointMap, Keypoints
from pintrack.pose import Pose, matrix_to_quat_xyzw
from pintrack.reparam import rotation_vector_matrix


@dataclass(frozen=True)
class FitOptions:
    """Weights of the keypoint fit.

    Attributes:
        min_visibility: keypoints below this confidence are not used.
        joint_prior_px_per_rad: weight of the pull of each joint angle towards neutral [px/rad].
        torso_prior_px_per_rad: weight of the pull of the root towards facing the camera upright [px/rad].
        depth_m: the root's depth q[2], which the image never shows [m].
    """

    min_visibility: float = 0.5
    joint_prior_px_per_rad: float = 8.0
    torso_prior_px_per_rad: float = 20.0
    depth_m: float = 0.0


@dataclass(frozen=True)
class KeypointFit:
    """The fitted pose and how well it reproduces the keypoints.

    Attributes:
        pose: the fitted pose.
        names: (M,) the keypoints used.
        residual_px: (M, 2) float64 projected minus detected position of each [px].
        rms_px: root mean square over the used keypoints of the 2D error [px].
    """

    pose: Pose
    names: tuple[str, ...]
    residual_px: NDArray[np.float64]
    rms_px: float


class _Problem:
    """The residual function of one fit (root rotation as a rotation vector about the facing-camera pose)."""

    def __init__(self, body: Body, kmap: KeypointMap, keypoints: Keypoints, width: int, height: int,
                 options: FitOptions) -> None:
        self.body, self.options = body, options
        self.data = body.model.createData()
        self.centre = np.array([width / 2.0, height / 2.0])
        frames, points, targets, weights, names = [], [], [], [], []
        for name, link, point in zip(kmap.names, kmap.links, kmap.points, strict=True):
            if name not in keypoints.names:
                continue
            px, vis = keypoints.get(name)
            inside = 0 <= px[0] <= width and 0 <= px[1] <= height
            if vis < options.min_visibility or not inside:
                continue
            frames.append(body.model.getFrameId(link))
            points.append(point)
            targets.append(px)
            weights.append(vis)
            names.append(name)
        self.frames, self.names = frames, tuple(names)
        self.points = np.array(points).reshape(-1, 3)
        self.targets = np.array(targets).reshape(-1, 2)
        self.sqrt_w = np.sqrt(np.array(weights))
        self.neutral = body.neutral()[7:]

    def q_of(self, x: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
        s = float(np.exp(x[0]))
        q = np.empty(self.body.nq)
        q[0:2] = (x[1:3] - self.centre) / s
        q[2] = self.options.depth_m
        q[3:7] = matrix_to_quat_xyzw(FACING_CAMERA @ rotation_vector_matrix(x[3:6]))
        q[7:] = x[6:]
        return q, s

    def project(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        q, s = self.q_of(x)
        pin.framesForwardKinematics(self.body.model, self.data, q)
        world = np.array([self.data.oMf[f].act(p) for f, p in zip(self.frames, self.points, strict=True)])
        return s * world.reshape(-1, 3)[:, :2] + self.centre

    def residuals(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        image = ((self.project(x) - self.targets) * self.sqrt_w[:, None]).ravel()
        joints = self.options.joint_prior_px_per_rad * (x[6:] - self.neutral)
        torso = self.options.torso_prior_px_per_rad * x[3:6]
        return np.concatenate([image, joints, torso])


def _starts(body: Body, problem: _Problem) -> list[NDArray[np.float64]]:
    """Initial guesses: the neutral pose and arm postures (bent forward, raised) placed on the keypoints."""
    lo, hi = body.lower, body.upper
    span = problem.targets.max(0) - problem.targets.min(0) if len(problem.targets) > 1 else np.ones(2)
    centres, _ = body.part_poses(body.neutral())
    height_m = np.ptp(centres[:, 2]) + 1e-6
    base = np.concatenate([[np.log(max(span.max(), 1.0) / height_m)], problem.targets.mean(0), np.zeros(3),
                           problem.neutral])
    out = [base]
    for pattern, value in (("elbow_flexion", 1.6), ("shoulder_flexion", 1.2), ("shoulder_abduction", 1.4)):
        x = base.copy()
        for i, name in enumerate(body.joint_names):
            if pattern in name:
                x[6 + i] = np.clip(value, lo[i], hi[i])
        out.append(x)
    return out


def fit_keypoints(
    body: Body, kmap: KeypointMap, keypoints: Keypoints, width: int, height: int,
    options: FitOptions | None = None,
) -> KeypointFit:
    """Fit a body pose to one frame's 2D keypoints.

    Args:
        body: the body.
        kmap: where each keypoint sits on the body.
        keypoints: the detected keypoints of the frame.
        width: image width [px].
        height: image height [px].
        options: the fit's weights.

    Raises:
        KeypointError: fewer than three usable keypoints on the body.
    """
    options = options or FitOptions()
    problem = _Problem(body, kmap, keypoints, width, height, options)
    if len(problem.names) < 3:
        raise KeypointError(f"only {len(problem.names)} keypoints are visible and on the body "
                            f"({', '.join(problem.names) or 'none'}); a pose needs at least 3")
    n = body.nq - 7
    lower = np.concatenate([[-np.inf] * 6, body.lower])
    upper = np.concatenate([[np.inf] * 6, body.upper])
    best = None
    for x0 in _starts(body, problem):
        x0 = np.clip(x0, lower + 1e-9, upper - 1e-9)
        sol = least_squares(problem.residuals, x0, bounds=(lower, upper), x_scale="jac", max_nfev=400)
        if best is None or sol.cost < best.cost:
            best = sol
    assert best is not None and len(best.x) == n + 6
    q, s = problem.q_of(best.x)
    residual = problem.project(best.x) - problem.targets
    rms = float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))
    return KeypointFit(Pose(q=body.clip(q), scale_px_per_m=s), problem.names, residual, rms)
