import numpy as np

from pintrack.camera import Camera
from pintrack.constraints import motion_model, pixel_flow
from pintrack.flowfit import flow_step
from pintrack.raster import rasterize
from pintrack.synth.motion import taichi_motion


def test_the_fit_recovers_the_motion_that_made_a_flow_field(body):
    q = taichi_motion(body, 1).q[0]
    cam = Camera(320, 240, 100.0)
    data = body.model.createData()
    centres, rots = body.part_poses(q, data)
    ras = rasterize(cam, centres, rots, np.array([p.semi_axes for p in body.parts]))
    rng = np.random.default_rng(0)
    theta = np.zeros(body.model.nv)
    theta[:6] = [0.01, 0.004, -0.003, 0.02, -0.01, 0.015]
    theta[6:] = rng.normal(0, 0.02, body.model.nv - 6)
    motion = motion_model(body, data, q)
    rows, cols = np.nonzero(ras.part_id >= 0)
    jac = pixel_flow(motion, ras.points[rows, cols], ras.part_id[rows, cols].astype(np.intp), 100.0, cam.centre)
    flow = np.zeros((240, 320, 2), dtype=np.float32)
    flow[rows, cols] = jac @ theta
    step = flow_step(body, data, q, cam, ras, flow, rng, max_points=20000)
    assert step is not None
    exact = np.linalg.norm(jac @ step - jac @ theta, axis=1)
    assert np.median(exact) < 0.02 and np.percentile(exact, 95) < 0.05
    # a patch of wrong flow (a shadow, the background leaking in): reweighting outvotes most of it
    flow[rows[:200], cols[:200]] += 6.0
    plain = flow_step(body, data, q, cam, ras, flow, rng, max_points=20000, reweight=1)
    robust = flow_step(body, data, q, cam, ras, flow, rng, max_points=20000)
    assert plain is not None and robust is not None
    err_plain = np.median(np.linalg.norm(jac @ plain - jac @ theta, axis=1))
    err_robust = np.median(np.linalg.norm(jac @ robust - jac @ theta, axis=1))
    assert err_robust < 0.5 * err_plain


def test_too_few_pixels_give_no_step(body):
    q = body.neutral()
    q[0] = 50.0  # far outside the picture
    cam = Camera(320, 240, 100.0)
    data = body.model.createData()
    centres, rots = body.part_poses(q, data)
    ras = rasterize(cam, centres, rots, np.array([p.semi_axes for p in body.parts]))
    flow = np.zeros((240, 320, 2), dtype=np.float32)
    assert flow_step(body, data, q, cam, ras, flow, np.random.default_rng(0)) is None
