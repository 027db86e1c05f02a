import numpy as np
from conftest import taichi_pair

from pintrack.baselines import FlowFitTracker, StaticTracker
from pintrack.metrics import frame_errors
from pintrack.pose import Pose
from pintrack.synth.render import RenderOptions
from pintrack.synth.sequence import frames


def test_the_static_baseline_holds_the_initial_pose_clipped_to_the_limits(body):
    q = body.neutral()
    i = body.joint_names.index("left_knee_flexion")
    q[7 + i] = body.upper[i] + 1.0  # past its limit
    results = list(StaticTracker(body, Pose(q, 120.0)).track(np.zeros((4, 24, 32, 3), np.uint8)))
    assert [r.index for r in results] == [0, 1, 2, 3]
    held = body.clip(q)
    assert held[7 + i] == body.upper[i]
    assert all(np.array_equal(r.q, held) and r.scale_px_per_m == 120.0 for r in results)


def test_the_two_stage_baseline_follows_a_known_small_motion(body):
    pair = taichi_pair(body)  # the core tracker's own test pair
    render = RenderOptions(noise_sigma=0, jpeg_quality=0)
    res = list(FlowFitTracker(body, Pose(pair.q[0], float(pair.scale[0]))).track(frames(body, pair, render)))
    q = np.array([r.q for r in res])
    s = np.array([r.scale_px_per_m for r in res])
    err = frame_errors(body, pair.q, pair.scale, q, s, (render.width, render.height))
    static = frame_errors(body, pair.q, pair.scale, pair.q[[0, 0]], pair.scale[[0, 0]], (render.width, render.height))
    assert np.array_equal(res[0].q, body.clip(pair.q[0]))  # frame 0 as given
    # one fit to DIS's flow takes about half of a few pixels' motion (0.96 px left of 2.0 here; the tracker,
    # iterating on the brightness itself, leaves under a third): the baseline moves with the body, no further
    assert static.px[1] > 1.0 and err.px[1] < 0.6 * static.px[1]
