import numpy as np
import pytest
from conftest import shared_or_skip

from pintrack.camera import FACING_CAMERA
from pintrack.errors import KeypointError
from pintrack.keypoint_fit import fit_keypoints
from pintrack.keypoints import Keypoints, read_keypoint_map, read_keypoints
from pintrack.pose import matrix_to_quat_xyzw
from pintrack.reparam import axis_angle_matrix

SIZE = (640, 480)


def _posed(body, rng):
    """A plausible upper-body pose: torso turned a little, arms in front, legs straight."""
    q = body.neutral()
    q[:3] = [0.05, -0.1, 0.0]
    q[3:7] = matrix_to_quat_xyzw(FACING_CAMERA @ axis_angle_matrix(np.array([0.0, 0.0, 1.0]), rng.uniform(-0.2, 0.2)))
    for name, lo, hi in (("shoulder_flexion", 0.2, 0.9), ("shoulder_abduction", 0.0, 0.5),
                         ("elbow_flexion", 0.5, 1.5)):
        for side in ("left", "right"):
            q[7 + body.joint_index(f"{side}_{name}")] = rng.uniform(lo, hi)
    return q


def _keypoints(body, kmap, q, scale, rng, noise_px=0.0, hidden=()):
    uv = kmap.project(body, q, scale, SIZE)
    uv = uv + rng.normal(0, noise_px, uv.shape) if noise_px else uv
    vis = np.array([0.0 if n in hidden else 0.9 for n in kmap.names])
    return Keypoints(kmap.names, uv, vis, *SIZE)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_fit_reproduces_keypoints_of_a_known_pose(body, seed):
    rng = np.random.default_rng(seed)
    kmap = read_keypoint_map(body)
    q = _posed(body, rng)
    fit = fit_keypoints(body, kmap, _keypoints(body, kmap, q, 300.0, rng), *SIZE)
    assert fit.rms_px < 2.0
    # the scale and the wrists' image positions are what a single view fixes
    assert fit.pose.scale_px_per_m == pytest.approx(300.0, rel=0.05)
    wrists = ("left_wrist", "right_wrist")
    assert np.allclose(kmap.project(body, fit.pose.q, fit.pose.scale_px_per_m, SIZE, wrists),
                       kmap.project(body, q, 300.0, SIZE, wrists), atol=3.0)


def test_noise_shows_in_the_residual_and_hidden_legs_stay_neutral(body):
    rng = np.random.default_rng(3)
    kmap = read_keypoint_map(body)
    q = _posed(body, rng)
    legs = {"left_knee", "right_knee", "left_ankle", "right_ankle"}
    fit = fit_keypoints(body, kmap, _keypoints(body, kmap, q, 300.0, rng, noise_px=3.0, hidden=legs), *SIZE)
    assert 1.0 < fit.rms_px < 5.0 and not legs & set(fit.names)
    for side in ("left", "right"):
        assert abs(fit.pose.q[7 + body.joint_index(f"{side}_knee_flexion")]) < 0.05


def test_too_few_keypoints_is_a_clear_error(body):
    kmap = read_keypoint_map(body)
    kp = Keypoints(("nose", "left_wrist"), np.array([[100.0, 100.0], [120.0, 200.0]]), np.ones(2), *SIZE)
    with pytest.raises(KeypointError, match="only 2 keypoints"):
        fit_keypoints(body, kmap, kp, *SIZE)


@pytest.mark.parametrize("clip", ["book.mkv", "sister.mkv", "walk.mkv"])
def test_real_frame_0_landmarks_are_reproduced_within_8_px_rms(body, clip):
    track = read_keypoints(shared_or_skip("video/mediapipe_landmarks.json"), clip)
    fit = fit_keypoints(body, read_keypoint_map(body), track.frame(0), track.width, track.height)
    assert fit.rms_px <= 8.0 and len(fit.names) >= 12


def test_proportions_are_fitted_and_written_as_a_body(body, tmp_path):
    from pintrack.body import Body
    from pintrack.keypoint_fit import FitOptions, write_proportions
    from pintrack.proportions import scale_links

    # a person with narrower shoulders and longer upper arms than the default body
    joints = {f"{s}_shoulder_flexion": [1.0, 0.88, 1.0] for s in ("left", "right")}
    joints |= {f"{s}_elbow_flexion": [1.0, 1.0, 1.12] for s in ("left", "right")}
    person = Body.from_urdf(scale_links(body.path, tmp_path / "person.urdf", joints, {}))
    kmap = read_keypoint_map(body)
    q = body.neutral()  # arms hanging in the image plane: their lengths are seen in full
    q[3:7] = matrix_to_quat_xyzw(FACING_CAMERA)
    kp = _keypoints(person, kmap, q, 300.0, np.random.default_rng(4))
    plain = fit_keypoints(body, kmap, kp, *SIZE)
    fit = fit_keypoints(body, kmap, kp, *SIZE, FitOptions(proportions=True))
    assert fit.rms_px < 1.5 < plain.rms_px
    factor = {(body.model.names[i], a): f for kind, i, a, f in fit.offsets if kind == "joint"}
    assert factor[("left_shoulder_flexion", 1)] == pytest.approx(0.88, abs=0.03)
    assert factor[("right_elbow_flexion", 2)] == pytest.approx(1.12, abs=0.03)
    adapted = Body.from_urdf(write_proportions(body, fit, tmp_path / "fitted.urdf"))
    refit = fit_keypoints(adapted, read_keypoint_map(adapted), kp, *SIZE)
    assert refit.rms_px < 1.5 and adapted.nq == body.nq
