"""The tracked state of one frame and the update of a pose by a motion-parameter step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from pintrack.body import Body
from pintrack.constraints import N_ROOT
from pintrack.reparam import decompose, reparametrised, rotation_vector_matrix


@dataclass(frozen=True)
class Pose:
    """A body pose under the scaled orthographic camera.

    Attributes:
        q: (nq,) float64 Pinocchio configuration (root position [m], quaternion xyzw, joint angles [rad]).
        scale_px_per_m: the projection scale s [px/m].
    """

    q: NDArray[np.float64]
    scale_px_per_m: float


def quat_xyzw_to_matrix(xyzw: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) rotation of a unit quaternion given as (x, y, z, w)."""
    return pin.Quaternion(np.asarray(xyzw, dtype=np.float64)).normalized().toRotationMatrix()


def matrix_to_quat_xyzw(rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """(4,) float64 unit quaternion (x, y, z, w) of a (3, 3) rotation."""
    quat = pin.Quaternion(np.asarray(rotation, dtype=np.float64))
    quat.normalize()
    return np.asarray(quat.coeffs(), dtype=np.float64).copy()


def apply_step(
    body: Body, data: pin.Data, pose: Pose, theta: NDArray[np.float64], reparam: bool = True,
    twist_torso: bool = False, reparam_from_deg: float = 0.0,
) -> Pose:
    """The pose moved by a step of the motion parameters (see :mod:`pintrack.constraints` for their layout).

    ``data`` must hold the forward kinematics of ``pose.q`` (as left by ``motion_model``). Spherical
    joints (with ``reparam``) turn by the camera-axis rotation vector of their parameters, folded into their
    current rotation and written back as URDF angles; every angle is then clipped to its limits.

    Args:
        body: the body.
        data: Pinocchio data at ``pose.q``.
        pose: the current pose.
        theta: (nv,) float64 step [d log s, vx, vy, wx, wy, wz, joint parameters].
        reparam: whether spherical joints are re-parametrised (must match ``motion_model``).
        twist_torso: the torso's rotation is about the camera origin (must match ``motion_model``); its
            origin then turns with it (its depth, which the image never shows, is kept).
        reparam_from_deg: which spherical joints are re-parametrised (must match ``motion_model``) [deg].
    """
    q = np.array(pose.q, dtype=np.float64)
    s = pose.scale_px_per_m * float(np.exp(theta[0]))
    turn = rotation_vector_matrix(theta[3:6])
    if twist_torso:
        q[:2] = (turn @ q[:3])[:2]
    q[0] += theta[1]
    q[1] += theta[2]
    r_root = turn @ quat_xyzw_to_matrix(q[3:7])
    q[3:7] = matrix_to_quat_xyzw(r_root)
    q[7:] += theta[N_ROOT:]
    if reparam:
        model = body.model
        for g in body.groups:
            if not (g.spherical and reparametrised(g, pose.q, reparam_from_deg)):  # (the cheap test first)
                continue
            iv = [model.idx_vs[j] for j in g.joint_ids]
            iq = list(g.q_index)
            old = pose.q[iq]
            r_parent = data.oMi[model.parents[g.joint_ids[0]]].rotation
            r_rel = data.oMi[model.parents[g.joint_ids[0]]].rotation.T @ data.oMi[g.joint_ids[-1]].rotation
            turn = r_parent.T @ rotation_vector_matrix(theta[iv]) @ r_parent
            lo = body.lower[[i - 7 for i in iq]]
            hi = body.upper[[i - 7 for i in iq]]
            q[iq] = decompose(g, turn @ r_rel, old, lo, hi)
    q[7:] = np.clip(q[7:], body.lower, body.upper)
    return Pose(q=q, scale_px_per_m=s)
