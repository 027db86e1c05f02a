"""The brightness-constancy constraints: image gradients times the motion model, as rows of [A | B].

A body pixel with spatial gradient (Ix, Iy) and temporal difference It gives ``Ix u + Iy v + It = 0``, its
flow (u, v) linear in the motion parameters theta (n,) = [d log s, vx, vy, wx, wy, wz, joint parameters]:

- the torso (the paper's eq. 16, decoupled): d log s scales the projection about the image centre,
  (vx, vy) translate in the image plane [m], and w [rad] rotates about the torso's own origin o, the world
  twist (o x w, w), so rotation and translation stay decoupled (Bregler and Malik's twist about the camera
  origin would couple them);
- each joint parameter j has a world (camera-frame) twist xi_j = (V_j, W_j): for a revolute, its column of
  Pinocchio's WORLD-frame joint Jacobian (the spatial manipulator Jacobian); for a re-parametrised spherical
  joint, rotation about camera axis e_k through the joint centre c, i.e. (c x e_k, e_k) (see reparam).

A surface point p (X, Y, Z) [m] of a part moved by parameter j (when j is an ancestor of the part) moves by
V_j + W_j x p, so its pixel moves by s * (P (V_j + W_j x p)). Dotted with (Ix, Iy) this is
``s * [Ix, Iy, -Iy Z, Ix Z, Iy X - Ix Y] . [Vx, Vy, Wx, Wy, Wz]`` (the paper's B_ij = [Ix, Iy] P xi'_j p_i),
and the scale column is ``Ix (u - cx) + Iy (v - cy)``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from pintrack.body import Body
from pintrack.kernels import Rows, feature_maps, part_grams, pixel_flow_rows
from pintrack.reparam import reparametrised

N_ROOT = 6  # d log s, vx, vy, wx, wy, wz
_EYE3 = np.eye(3)


@dataclass(frozen=True)
class MotionModel:
    """The camera-frame twists of every motion parameter at one pose.

    Attributes:
        linear: (n, 3) float64 V_j, linear part of each parameter's twist at the camera origin [m/unit].
        angular: (n, 3) float64 W_j, angular part [rad/unit].
        active: (P, n) bool whether parameter j moves part k.
    """

    linear: NDArray[np.float64]
    angular: NDArray[np.float64]
    active: NDArray[np.bool_]


def motion_model(
    body: Body, data: pin.Data, q: NDArray[np.float64], reparam: bool = True, twist_torso: bool = False,
    reparam_from_deg: float = 0.0,
) -> MotionModel:
    """Twists of the motion parameters at pose q (runs Pinocchio's forward kinematics and Jacobians on data).

    Args:
        body: the body.
        data: a ``pin.Data`` of ``body.model`` (overwritten).
        q: (nq,) configuration.
        reparam: spherical joints move by camera-axis rotations about their centre (True) or by their URDF
            angles (False, exponential coordinates of each revolute; singular where a middle axis is at 90 deg).
        twist_torso: the torso rotates about the camera origin, a twist (Bregler and Malik), instead of about
            its own origin: a baseline that couples the torso's rotation and translation.
        reparam_from_deg: with ``reparam``, only spherical joints whose middle angle is beyond this are
            re-parametrised (see :func:`pintrack.reparam.reparametrised`) [deg].
    """
    model = body.model
    n = model.nv
    pin.computeJointJacobians(model, data, q)
    lin = np.zeros((n, 3))
    ang = np.zeros((n, 3))
    o = np.asarray(q[:3], dtype=np.float64)
    lin[1, 0] = 1.0
    lin[2, 1] = 1.0
    # the twist of a rotation about camera axis e_k through point o is (o x e_k, e_k), and o x e_k is
    # column k of skew(o): written out, as np.cross costs more than the whole product for 3-vectors
    lin[3:6] = 0.0 if twist_torso else _skew(o).T
    ang[3:6] = np.eye(3)
    # data.J holds every joint's column of the WORLD-frame Jacobian (what getJointJacobian slices from)
    lin[N_ROOT:] = data.J[:3, N_ROOT:].T
    ang[N_ROOT:] = data.J[3:, N_ROOT:].T
    if reparam:
        for g in body.groups:
            # (the spherical test first: most groups are not, and this runs at every evaluation)
            if not (g.spherical and reparametrised(g, q, reparam_from_deg)):
                continue
            sk = _skew(np.asarray(data.oMi[g.joint_ids[0]].translation))
            for k, j in enumerate(g.joint_ids):
                iv = model.idx_vs[j]
                lin[iv] = sk[:, k]
                ang[iv] = _EYE3[k]
    return MotionModel(linear=lin, angular=ang, active=body.moved_by)


def _skew(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) matrix of the cross product with v (3,): skew(v) @ x == v x x."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def pixel_flow(
    motion: MotionModel, points: NDArray[np.float64], part: NDArray[np.intp], scale_px_per_m: float,
    centre: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Pixel displacement per unit of each motion parameter.

    Args:
        motion: the twists at the current pose.
        points: (N, 3) camera-frame surface points [m].
        part: (N,) part index of each point.
        scale_px_per_m: the scale s of the image level [px/m].
        centre: (2,) image centre of that level [px].

    Returns:
        (N, 2, n) float64 d(u, v)/d theta [px/unit].
    """
    # column j > 0 is s * P (V_j + W_j x p) where j moves the point's part, else 0; column 0 (d log s) is
    # s * (X, Y), the scaling about the image centre (compiled: pintrack.kernels.pixel_flow_rows)
    return pixel_flow_rows(motion.active, motion.linear, motion.angular, points, part, scale_px_per_m)


def _features(points: NDArray[np.float64], grad: NDArray[np.floating], scale_px_per_m: float) -> NDArray[np.float64]:
    """(N, 6) float64 a pixel's features s [Ix X + Iy Y, Ix, Iy, -Iy Z, Ix Z, Iy X - Ix Y].

    Returned as the transpose of a (6, N) array: each feature is filled as one contiguous row, which costs
    half as much as stacking columns, and the per-part sums of :func:`normal_equations` read rows.
    """
    f = np.empty((6, len(points)))
    ix, iy = grad[:, 0], grad[:, 1]
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    np.multiply(ix, x, out=f[0])
    f[0] += iy * y
    f[1] = ix
    f[2] = iy
    np.multiply(iy, z, out=f[3])
    np.negative(f[3], out=f[3])
    np.multiply(ix, z, out=f[4])
    np.multiply(iy, x, out=f[5])
    f[5] -= ix * y
    f *= scale_px_per_m
    return f.T


def _feature_maps(motion: MotionModel) -> NDArray[np.float64]:
    """(P, 6, n) float64 each part's feature-to-row matrix T_k: a pixel's row is its features times T_k.

    Row 0 picks the scale column; rows 1-5 are the part's twists [Vx, Vy, Wx, Wy, Wz] with the scale
    column cleared (the scale's row is the feature Ix X + Iy Y alone).
    """
    return feature_maps(motion.active, motion.linear, motion.angular)


def _part_blocks(
    motion: MotionModel, part: NDArray[np.intp]
) -> Iterator[tuple[slice | NDArray[np.intp], NDArray[np.float64]]]:
    """Per part with pixels: their indices (a slice when ``part`` is sorted) and its (6, n) matrix T_k."""
    maps = _feature_maps(motion)
    ordered = bool(np.all(part[1:] >= part[:-1]))  # pixels grouped by part (as the tracker keeps them): slices
    order = None if ordered else np.argsort(part, kind="stable")
    bounds = np.searchsorted(part if order is None else part[order], np.arange(maps.shape[0] + 1))
    for k in range(maps.shape[0]):
        a, b = int(bounds[k]), int(bounds[k + 1])
        if b > a:
            yield (slice(a, b) if order is None else order[a:b]), maps[k]


def constraint_rows(
    motion: MotionModel,
    points: NDArray[np.float64],
    part: NDArray[np.intp],
    grad: NDArray[np.float64],
    scale_px_per_m: float,
) -> NDArray[np.float64]:
    """The rows s * [A | B] of the global linear system, one per pixel, vectorised per part.

    Args:
        motion: the twists at the current pose.
        points: (N, 3) camera-frame surface points [m].
        part: (N,) part index of each point.
        grad: (N, 2) image gradient (Ix, Iy) at each point [grey/px].
        scale_px_per_m: the scale s of the image level [px/m].

    Returns:
        (N, n) float64 d(brightness)/d theta [grey/unit].
    """
    feats = _features(points, grad, scale_px_per_m)
    rows = np.zeros((len(points), motion.linear.shape[0]))
    for idx, t in _part_blocks(motion, part):
        rows[idx] = feats[idx] @ t
    return rows


def normal_equations(
    motion: MotionModel,
    points: NDArray[np.float64],
    part: NDArray[np.intp],
    grad: NDArray[np.floating],
    scale_px_per_m: float,
    weights: NDArray[np.float64],
    residual: NDArray[np.float64],
    relight: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None,
    extra: Rows | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``J^T W J`` and ``J^T W r`` of the rows of :func:`constraint_rows` (same arguments), without forming J.

    Each row is a pixel's six features times its part's (6, n) matrix T_k, so
    ``J^T W J = sum_k T_k^T (G_k^T W G_k) T_k``: a 6x6 product per pixel instead of an n x n one
    (n = 28 on the default body), the same sums in another order.

    Args:
        motion: the twists at the current pose.
        points: (N, 3) camera-frame surface points [m].
        part: (N,) their parts.
        grad: (N, 2) float32 or float64 their image gradients [grey/px].
        scale_px_per_m: the level's scale s [px/m].
        weights: (N,) weight of each row.
        residual: (N,) residual of each row [grey].
        relight: the relit template's turn rates for the first rows (see :func:`pintrack.kernels.part_grams`),
            or None.
        extra: more rows at some of the points (:class:`pintrack.kernels.Rows`: the silhouette term's), or None.

    Returns:
        (n, n) float64 normal matrix and (n,) float64 gradient vector.
    """
    n = motion.linear.shape[0]
    gram, rhs = part_grams(points, grad, weights, residual, part, motion.active.shape[0], scale_px_per_m, relight,
                           extra)
    maps = _feature_maps(motion)
    flat = maps.reshape(-1, n)  # (P * 6, n): sum_k T_k^T M_k is one product of the stacked blocks
    return flat.T @ np.matmul(gram, maps).reshape(-1, n), flat.T @ rhs.reshape(-1)
