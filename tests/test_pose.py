import numpy as np
import pinocchio as pin
import pytest
from conftest import random_pose

from pintrack.constraints import N_ROOT
from pintrack.pose import Pose, apply_step, matrix_to_quat_xyzw, quat_xyzw_to_matrix
from pintrack.reparam import rotation_vector_matrix


def _stepped(body, q, theta, **kw) -> tuple[Pose, pin.Data]:
    data = body.model.createData()
    pin.forwardKinematics(body.model, data, q)  # apply_step wants the kinematics of the pose it moves
    return apply_step(body, data, Pose(q, 100.0), theta, **kw), data


def _inside(body, rng) -> np.ndarray:
    """A random pose whose angles keep clear of their limits (so no step below is clipped)."""
    q = random_pose(body, rng)
    mid = 0.5 * (body.lower + body.upper)
    q[7:] = mid + 0.6 * (q[7:] - mid)
    return q


def test_quaternions_round_trip_in_xyzw_order():
    rng = np.random.default_rng(0)
    for _ in range(20):
        r = rotation_vector_matrix(rng.normal(size=3))
        xyzw = matrix_to_quat_xyzw(r)
        assert np.isclose(np.linalg.norm(xyzw), 1.0)
        assert np.allclose(quat_xyzw_to_matrix(xyzw), r, atol=1e-12)
        assert np.allclose(quat_xyzw_to_matrix(-xyzw), r, atol=1e-12)  # q and -q are one rotation
    # Pinocchio's order: w last, so a half turn about z is (0, 0, 1, 0)
    assert np.allclose(matrix_to_quat_xyzw(np.diag([-1.0, -1.0, 1.0])) ** 2, [0, 0, 1, 0])


@pytest.mark.parametrize("reparam", [True, False])
def test_a_zero_step_keeps_the_pose(body, reparam):
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = _inside(body, rng)
        moved, _ = _stepped(body, q, np.zeros(body.model.nv), reparam=reparam)
        assert moved.scale_px_per_m == 100.0
        same_rotation = np.allclose(quat_xyzw_to_matrix(moved.q[3:7]), quat_xyzw_to_matrix(q[3:7]), atol=1e-12)
        assert same_rotation and np.allclose(moved.q[:3], q[:3]) and np.allclose(moved.q[7:], q[7:], atol=1e-9)


def test_the_torso_turns_about_its_own_origin_and_translates_apart(body):
    """The paper's decoupled torso: a rotation step leaves the origin where it was; a translation moves it."""
    q = _inside(body, np.random.default_rng(2))
    theta = np.zeros(body.model.nv)
    theta[3:6] = [0.1, -0.2, 0.05]
    turned, _ = _stepped(body, q, theta)
    assert np.allclose(turned.q[:3], q[:3])
    expect = rotation_vector_matrix(theta[3:6]) @ quat_xyzw_to_matrix(q[3:7])
    assert np.allclose(quat_xyzw_to_matrix(turned.q[3:7]), expect, atol=1e-12)
    # with the twist model the same rotation swings the origin about the camera's, its depth kept
    swung, _ = _stepped(body, q, theta, twist_torso=True)
    assert np.allclose(swung.q[:2], (rotation_vector_matrix(theta[3:6]) @ q[:3])[:2]) and swung.q[2] == q[2]
    theta[:] = 0
    theta[:3] = [np.log(2.0), 0.01, -0.02]
    moved, _ = _stepped(body, q, theta)
    assert moved.scale_px_per_m == pytest.approx(200.0)
    assert np.allclose(moved.q[:3], q[:3] + [0.01, -0.02, 0.0]) and np.allclose(moved.q[3:], q[3:])


def test_a_spherical_joint_turns_by_its_camera_axis_rotation_vector(body):
    """Re-parametrised, a 3-revolute joint's step is a rotation vector in camera axes, written back as URDF angles."""
    q = _inside(body, np.random.default_rng(3))
    g = next(g for g in body.groups if g.spherical and g.name == "left_shoulder")
    iv = [body.model.idx_vs[j] for j in g.joint_ids]
    theta = np.zeros(body.model.nv)
    theta[iv] = [0.05, -0.08, 0.03]
    moved, before = _stepped(body, q, theta)
    after = body.model.createData()
    pin.forwardKinematics(body.model, after, moved.q)
    end = g.joint_ids[-1]
    want = rotation_vector_matrix(theta[iv]) @ before.oMi[end].rotation
    assert np.allclose(after.oMi[end].rotation, want, atol=1e-9)
    others = [i for i in range(body.nq - 7) if i + 7 not in g.q_index]
    # the other joints keep their angles (the other spherical ones to rounding: they are decomposed again)
    assert np.allclose(moved.q[7:][others], q[7:][others], atol=1e-9)


def test_a_step_past_a_limit_is_clipped_to_it(body):
    q = _inside(body, np.random.default_rng(4))
    i = body.joint_names.index("left_knee_flexion")
    theta = np.zeros(body.model.nv)
    theta[N_ROOT + i] = 10.0
    moved, _ = _stepped(body, q, theta)
    assert moved.q[7 + i] == body.upper[i]
    theta[N_ROOT + i] = -10.0
    assert _stepped(body, q, theta)[0].q[7 + i] == body.lower[i]
