import numpy as np
import pinocchio as pin

from pintrack.reparam import decompose, group_rotation, reparametrised


def test_decomposition_reproduces_rotations_including_the_singularity(body):
    rng = np.random.default_rng(1)
    data = body.model.createData()
    wide = np.full(3, -10.0), np.full(3, 10.0)
    for g in [g for g in body.groups if g.spherical]:
        for k in range(60):
            ang = rng.uniform(-1.4, 1.4, 3)
            if k % 4 == 0:
                ang[1] = np.pi / 2 * (1 if k % 8 else -1)
            q = body.neutral()
            q[list(g.q_index)] = ang
            pin.forwardKinematics(body.model, data, q)
            parent = body.model.parents[g.joint_ids[0]]
            rot = data.oMi[parent].rotation.T @ data.oMi[g.joint_ids[-1]].rotation
            assert np.allclose(group_rotation(g, ang), rot)
            rec = decompose(g, rot, ang + rng.normal(0, 0.05, 3), *wide)
            assert np.allclose(group_rotation(g, rec), rot, atol=1e-7)


def test_out_of_limit_decomposition_is_projected_not_clipped(body):
    g = next(g for g in body.groups if g.name == "left_shoulder")
    lo = body.lower[[i - 7 for i in g.q_index]]
    hi = body.upper[[i - 7 for i in g.q_index]]
    ang = np.array([0.6, 1.5, 1.5])  # near the singularity, within limits
    rot = group_rotation(g, ang)
    rec = decompose(g, rot, np.array([0.0, 1.5, 0.0]), lo, hi)
    assert np.all(rec >= lo - 1e-9) and np.all(rec <= hi + 1e-9)
    assert np.allclose(group_rotation(g, rec), rot, atol=1e-4)


def test_only_spherical_joints_near_their_singularity_are_reparametrised(body):
    shoulder = next(g for g in body.groups if g.name == "left_shoulder")
    elbow = next(g for g in body.groups if g.name == "left_elbow")
    q = body.neutral()
    assert reparametrised(shoulder, q, 0.0) and not reparametrised(shoulder, q, 60.0)
    q[shoulder.q_index[1]] = np.radians(-61.0)
    assert reparametrised(shoulder, q, 60.0) and not reparametrised(shoulder, q, 62.0)
    assert not reparametrised(elbow, q, 0.0)
