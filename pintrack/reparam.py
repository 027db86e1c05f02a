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
from pintrack.kernels import spherical_angles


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
    Where the nearest solution is outside the limits, the in-limit angles of the nearest rotation replace it:
    near the singularity an in-limit rotation can decompose into out-of-limit angles (q1 and q3 trade
    against each other), and clipping them would turn the limb.

    Compiled (:func:`pintrack.kernels.spherical_angles`): the solve calls it for every re-parametrised joint
    at every step, and in numpy its projected Gauss-Newton took 2.6 ms a call, for three unknowns.

    Args:
        group: a spherical group (three orthogonal axes).
        rotation: (3, 3) the group's rotation in the frame before it.
        previous: (3,) angles at the last step [rad].
        lower: (3,) lower limits [rad].
        upper: (3,) upper limits [rad].
    """
    return spherical_angles(group.axes, group.offset, rotation, previous, lower, upper)
