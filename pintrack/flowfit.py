"""The articulated motion that best explains a dense optical flow field at the body's pixels.

Used twice: by the tracker to predict each frame's pose from OpenCV's DIS flow (``TrackerOptions.flow``),
and by the two-stage baseline, which stops there. The flow of a body pixel is linear in the motion
parameters (:func:`pintrack.constraints.pixel_flow`), so the fit is a (Cauchy-reweighted) damped least
squares of those Jacobians against the measured flow.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from pintrack.body import Body
from pintrack.camera import Camera
from pintrack.constraints import motion_model, pixel_flow
from pintrack.raster import Raster, interior_mask


def flow_step(
    body: Body, data: pin.Data, q: NDArray[np.float64], cam: Camera, ras: Raster, flow: NDArray[np.float32],
    rng: np.random.Generator, max_points: int = 5000, reweight: int = 3, reparam: bool = True,
    twist_torso: bool = False, reparam_from_deg: float = 0.0,
) -> NDArray[np.float64] | None:
    """The motion-parameter step that moves the body's pixels along ``flow``.

    Args:
        body: the body.
        data: Pinocchio data (overwritten with the kinematics of q).
        q: (nq,) the current configuration.
        cam: the camera of the flow's image.
        ras: the body rasterised at q on that camera.
        flow: (H, W, 2) float32 displacement of each pixel to the next frame [px].
        rng: picks at most ``max_points`` pixels.
        max_points: pixels used at most.
        reweight: least-squares passes; after the first, each pixel is Cauchy-weighted by its residual
            (scale 2 px), since the flow smooths across occlusion edges and leaks background in.
        reparam: spherical joints as camera-axis rotations (must match the step's use).
        twist_torso: Bregler and Malik's torso twist (must match the step's use).
        reparam_from_deg: which spherical joints are re-parametrised (must match the step's use) [deg].

    Returns:
        (nv,) float64 step [d log s, vx, vy, wx, wy, wz, joint parameters], or None with under 50 pixels.
    """
    rows, cols = np.nonzero(interior_mask(ras.part_id, 1))
    if len(rows) < 50:
        return None
    if len(rows) > max_points:
        pick = np.sort(rng.choice(len(rows), max_points, replace=False))
        rows, cols = rows[pick], cols[pick]
    part = ras.part_id[rows, cols].astype(np.intp)
    motion = motion_model(body, data, q, reparam, twist_torso, reparam_from_deg)
    jac = pixel_flow(motion, ras.points[rows, cols], part, cam.scale_px_per_m, cam.centre)
    a = jac.reshape(-1, jac.shape[2])
    b = flow[rows, cols].astype(np.float64).reshape(-1)
    w: NDArray[np.float64] = np.ones(len(b))
    step: NDArray[np.float64] = np.zeros(a.shape[1])
    for _ in range(max(reweight, 1)):
        aw = a * w[:, None]
        hess = aw.T @ a
        reg = 1e-3 * np.diag(np.diag(hess)) + 1e-6 * max(float(np.mean(np.diag(hess))), 1e-9) * np.eye(len(hess))
        step = np.asarray(np.linalg.solve(hess + reg, aw.T @ b), dtype=np.float64)
        dist = np.repeat(np.linalg.norm((a @ step - b).reshape(-1, 2), axis=1), 2)
        w = np.asarray(1.0 / (1.0 + (dist / 2.0) ** 2), dtype=np.float64)
    return np.asarray(step, dtype=np.float64)
