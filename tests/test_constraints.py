import numpy as np
import pinocchio as pin
import pytest
from conftest import random_pose

from pintrack.camera import Camera
from pintrack.constraints import constraint_rows, motion_model, normal_equations, pixel_flow
from pintrack.kernels import Rows
from pintrack.lighting import relit_turn_rate
from pintrack.pose import Pose, apply_step
from pintrack.reparam import reparametrised


def test_pinocchio_world_jacobian_columns_match_finite_differences(body):
    rng = np.random.default_rng(0)
    model, data = body.model, body.model.createData()
    q = random_pose(body, rng)
    pin.computeJointJacobians(model, data, q)
    part = body.parts[body.part_index("left_hand")]
    p_local = part.centre
    pin.forwardKinematics(model, data, q)
    p0 = data.oMi[part.joint_id].act(p_local)
    mm = motion_model(body, data, q, reparam=False)
    k = body.part_index("left_hand")
    for iv in range(6, model.nv):
        dq = np.zeros(model.nv)
        dq[iv] = 1e-6
        pin.forwardKinematics(model, data, pin.integrate(model, q, dq))
        fd = (data.oMi[part.joint_id].act(p_local) - p0) / 1e-6
        pred = (mm.linear[iv] + np.cross(mm.angular[iv], p0)) * mm.active[k, iv]
        assert np.allclose(fd, pred, atol=1e-5), body.model.names[iv - 4]


@pytest.mark.parametrize(("reparam", "twist", "from_deg"),
                         [(True, False, 0.0), (False, False, 0.0), (True, True, 0.0), (True, False, 60.0)])
def test_flow_of_a_small_motion_of_all_28_dof(body, reparam, twist, from_deg):
    rng = np.random.default_rng(1)
    data = body.model.createData()
    q = random_pose(body, rng)
    if from_deg:  # one shoulder near its singularity (re-parametrised), the other far from it (URDF angles)
        spherical = [next(g for g in body.groups if g.name == n) for n in ("left_shoulder", "right_shoulder")]
        q[spherical[0].q_index[1]] = np.radians(80.0)
        q[spherical[1].q_index[1]] = np.radians(10.0)
        assert [reparametrised(g, q, from_deg) for g in spherical] == [True, False]
    pose = Pose(q, 100.0)
    part = np.repeat(np.arange(len(body.parts)), 8)
    local = rng.normal(size=(len(part), 3)) * 0.05

    def world(qq):
        pin.forwardKinematics(body.model, data, qq)
        return np.array([data.oMi[body.parts[k].joint_id].act(x) for k, x in zip(part, local, strict=False)])

    p0 = world(q)
    mm = motion_model(body, data, q, reparam, twist, from_deg)
    cam = Camera(320, 240, 100.0)
    flow = pixel_flow(mm, p0, part, 100.0, cam.centre)
    theta = rng.normal(size=body.model.nv) * 2e-4
    motion_model(body, data, q, reparam, twist, from_deg)
    moved = apply_step(body, data, pose, theta, reparam, twist, from_deg)
    true = Camera(320, 240, moved.scale_px_per_m).project(world(moved.q)) - cam.project(p0)
    pred = flow @ theta
    assert np.abs(true).max() > 0.01
    assert np.abs(true - pred).max() < 1e-3 * np.abs(true).max() + 1e-6
    # the rows of [A | B] are the gradient dotted with that flow
    grad = rng.normal(size=(len(part), 2))
    rows = constraint_rows(mm, p0, part, grad, 100.0)
    assert np.allclose(rows, np.einsum("nc,ncj->nj", grad, flow))
    # and the tracker's normal equations, summed without forming the rows, are those of the rows
    w, r = rng.uniform(0.1, 1.0, len(part)), rng.normal(size=len(part))
    hess, vec = normal_equations(mm, p0, part, grad, 100.0, w, r)
    assert np.allclose(hess, (rows * w[:, None]).T @ rows) and np.allclose(vec, (rows * w[:, None]).T @ r)
    # pixels in any order (not grouped by part) give the same sums
    mix = rng.permutation(len(part))
    hess_mixed, vec_mixed = normal_equations(mm, p0[mix], part[mix], grad[mix], 100.0, w[mix], r[mix])
    assert np.allclose(hess_mixed, hess) and np.allclose(vec_mixed, vec)
    # the relit template's turn rate (its brightness's change as its part turns under the light) adds to
    # each of the first rows that rate times the part's angular velocity per parameter
    from scipy.spatial.transform import Rotation

    n_parts, n_lit = mm.active.shape[0], len(part) - 5  # the last rows without (as the silhouette term's)
    frames = np.concatenate([Rotation.random(n_parts, random_state=3).as_matrix().transpose(0, 2, 1),
                             np.zeros((n_parts, 1, 3))], axis=1)
    normal = rng.normal(size=(n_lit, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    light, coef = np.array([-0.5, -0.8, -1.1]), rng.uniform(-150.0, -50.0, n_lit)
    now = np.einsum("ni,nij->nj", normal, frames[part[:n_lit], :3])
    angular = np.zeros((len(part), 3))
    # the turn rate finite differences check (test_lighting), with coef for the value and no shading then
    angular[:n_lit] = relit_turn_rate(coef, np.zeros((n_lit, 3)), now, light)
    turned = rows + np.einsum("nc,ncj->nj", angular, mm.angular.T[None, :, :] * mm.active[part][:, None, :])
    hess_turn, vec_turn = normal_equations(mm, p0, part, grad, 100.0, w, r, (normal, frames, light, coef))
    assert np.allclose(hess_turn, (turned * w[:, None]).T @ turned)
    assert np.allclose(vec_turn, (turned * w[:, None]).T @ r)
    # more rows at some of the points (the silhouette term's) sum as if concatenated to the pixels', to the bit
    idx = rng.choice(len(part), 7)
    extra = Rows(idx, rng.normal(size=(7, 2)), rng.uniform(0.1, 1.0, 7), rng.normal(size=7))
    for relight in (None, (normal, frames, light, coef)):
        hess_extra, vec_extra = normal_equations(mm, p0, part, grad, 100.0, w, r, relight, extra)
        hess_cat, vec_cat = normal_equations(mm, np.concatenate([p0, p0[idx]]), np.concatenate([part, part[idx]]),
                                             np.concatenate([grad, extra.gradient]), 100.0,
                                             np.concatenate([w, extra.weight]), np.concatenate([r, extra.residual]),
                                             relight)
        assert np.array_equal(hess_extra, hess_cat) and np.array_equal(vec_extra, vec_cat)
