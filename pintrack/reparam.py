"""Re-initialisation of spherical joints: rotations in, URDF angles out.

While tracking, a 3-revolute joint near its singularity is moved by a small rotation about fixed camera-frame
axes applied to its current rotation, i.e. its exponential coordinates are restarted at zero at every step
(the current rotation folded into the reference). That parametrisation has no singularity. After each step
the rotation is written back into the URDF's own angles by the decomposition below. Away from the
singularity the joint steps in its own URDF angles (see :func:`reparametrised`).

Derivation: with joint placements Rp_k and axes a_k, the group's rotation relative to the joint before it
is ``Rp1 E(a1 q1) Rp2 E(a2 q2) Rp3 E(a3 q3) = E(b1 q1) E(b2 q2) E(b3 q3) P`` where ``b1 = Rp1 a1``,
``b2 = Rp1 Rp2 a2``, ``b3 = Rp1 Rp2 Rp3 a3`` and ``P = Rp1 Rp2 Rp3`` (because ``Rp E(a, q) = E(Rp a, q) Rp``).
For mutually orthogonal b_k, in the basis C = [b1, b2, b1 x b2] this is Rx(q1) Ry(q2) Rz(lam q3) with
lam = b3 . (b1 x b2) = +-1, a Tait-Bryan factorisation with two solutions, singular where cos q2 = 0.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pintrack.body import JointGroup


def axis_angle_matrix(axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """(3, 3) rotation by ``angle`` [rad] about unit ``axis`` (3,) (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def rotation_vector_matrix(w: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) rotation exp([w]x) of a rotation vector w (3,) [rad]."""
    theta = float(np.linalg.norm(w))
    if theta < 1e-12:
        return np.eye(3)
    return axis_angle_matrix(w / theta, theta)


def group_rotation(group: JointGroup, angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) rotation of a joint group for its URDF angles (k,) [rad], in the frame before the group."""
    r = np.eye(3)
    for k in range(group.axes.shape[1]):
        r = r @ axis_angle_matrix(group.axes[:, k], float(angles[k]))
    return r @ group.offset


def reparametrised(group: JointGroup, q: NDArray[np.float64], from_deg: float = 0.0) -> bool:
    """Whether a joint group steps by camera-axis rotations (else by its URDF angles) at configuration q.

    Only a spherical group can be re-parametrised, and only while its middle angle is more than
    ``from_deg`` from zero, i.e. within ``90 - from_deg`` degrees of the singularity at 90 degrees (0: always).
    Elsewhere the URDF angles are well conditioned and better: their limits are exact box bounds that the
    step is clipped to coordinate by coordinate, where a rotation pushed past a limit has to be projected
    back to the nearest rotation within the limits, which turns the limb (on the 48-DOF Xsens body, whose
    arms and neck sit at their limits, that projection made the arms jump by 20 px in one frame), and
    they cost no decomposition.

    Args:
        group: the joint group.
        q: (nq,) configuration.
        from_deg: the middle angle beyond which the group is re-parametrised [deg].
    """
    if not group.spherical:
        return False
    return from_deg <= 0.0 or abs(float(q[group.q_index[1]])) > np.radians(from_deg)


def _wrap_near(angle: float, ref: float) -> float:
    return ref + (angle - ref + np.pi) % (2 * np.pi) - np.pi


def decompose(
    group: JointGroup,
    rotation: NDArray[np.float64],
    previous: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
) -> NDArray[np.float64]:
    """URDF angles (3,) [rad] of a spherical group that reproduce ``rotation``, nearest to ``previous``.

    Of the two Tait-Bryan solutions (each wrapped to the 2 pi copy nearest ``previous``) the one inside the
    limits and nearest the previous angles wins. At the singularity (cos q2 = 0) only q1 + lam q3 or
    q1 - lam q3 is defined; q1 keeps its previous value and q3 takes the rest, so the angles stay continuous.

    Args:
        group: a spherical group (three orthogonal axes).
        rotation: (3, 3) the group's rotation in the frame before it.
        previous: (3,) angles at the last step [rad].
        lower: (3,) lower limits [rad].
        upper: (3,) upper limits [rad].
    """
    b = group.axes
    b1, b2 = b[:, 0], b[:, 1]
    c = np.column_stack([b1, b2, [b1[1] * b2[2] - b1[2] * b2[1], b1[2] * b2[0] - b1[0] * b2[2],
                                  b1[0] * b2[1] - b1[1] * b2[0]]])
    lam = float(np.sign(b[:, 2] @ c[:, 2]))
    m = c.T @ rotation @ group.offset.T @ c
    s2 = float(np.clip(m[0, 2], -1.0, 1.0))
    cands = []
    if abs(s2) > 1.0 - 1e-10:
        q2 = np.arcsin(s2)
        # Rx(q1) Ry(+pi/2) Rz(c) has row 1 = (sin(c + q1), cos(c + q1), 0) and Rx(q1) Ry(-pi/2) Rz(c) has
        # (sin(c - q1), cos(c - q1), 0), with c = lam q3: only that sum or difference is defined.
        combo = np.arctan2(m[1, 0], m[1, 1])
        q1 = float(previous[0])
        q3 = lam * (combo - q1 if s2 > 0 else combo + q1)
        cands.append(np.array([q1, q2, q3]))
    else:
        q2a = np.arcsin(s2)
        for q2 in (q2a, np.pi - q2a):
            cb = np.cos(q2)
            q1 = np.arctan2(-m[1, 2] / cb, m[2, 2] / cb)
            q3 = lam * np.arctan2(-m[0, 1] / cb, m[0, 0] / cb)
            cands.append(np.array([q1, q2, q3]))
    best, best_cost = None, np.inf
    for cand in cands:
        cand = np.array([_wrap_near(float(a), float(p)) for a, p in zip(cand, previous, strict=True)])
        over = np.sum(np.maximum(lower - cand, 0.0) + np.maximum(cand - upper, 0.0))
        cost = 100.0 * over + float(np.sum((cand - previous) ** 2))
        if cost < best_cost:
            best, best_cost = cand, cost
    assert best is not None
    if np.all(best >= lower) and np.all(best <= upper):
        return best
    return _nearest_within_limits(group, rotation, np.clip(best, lower, upper), lower, upper)


def _nearest_within_limits(
    group: JointGroup,
    rotation: NDArray[np.float64],
    start: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Angles within the limits whose rotation is nearest ``rotation``.

    Near the singularity an in-limit rotation can decompose into out-of-limit angles (q1 and q3 trade
    against each other); clipping them would turn the limb. A bounded least squares on the rotation finds
    the in-limit angles of (nearly) the same rotation instead: projected Gauss-Newton with the analytic
    Jacobian, a fraction of a millisecond where a general solver costs ten for these three unknowns.
    """
    lo = np.minimum(lower, upper - 1e-9)
    a = np.clip(start, lo, upper)
    r_rot = group_rotation(group, a)
    r = (r_rot - rotation).ravel()
    for _ in range(15):
        # d/dq_k of E(b1 q1) E(b2 q2) E(b3 q3) P is [c_k]x R with c_k = E(b1 q1)..E(b_{k-1} q_{k-1}) b_k
        jac = np.empty((9, 3))
        turn = np.eye(3)
        for k in range(3):
            c = turn @ group.axes[:, k]
            jac[:, k] = (np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]]) @ r_rot).ravel()
            turn = turn @ axis_angle_matrix(group.axes[:, k], float(a[k]))
        # coordinates held at a bound with the step pushing outwards are fixed for this step
        step = np.linalg.lstsq(jac, -r, rcond=None)[0]
        free = ~(((a <= lo) & (step < 0)) | ((a >= upper) & (step > 0)))
        if not np.any(free):
            break
        step = np.zeros(3)
        step[free] = np.linalg.lstsq(jac[:, free], -r, rcond=None)[0]
        trial = np.clip(a + step, lo, upper)
        t_rot = group_rotation(group, trial)
        r_trial = (t_rot - rotation).ravel()
        if r_trial @ r_trial >= r @ r - 1e-18:
            break
        a, r, r_rot = trial, r_trial, t_rot
    return np.asarray(a, dtype=np.float64)
