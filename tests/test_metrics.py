import numpy as np
import pytest
from conftest import random_pose

from pintrack.camera import Camera
from pintrack.metrics import frame_errors, keypoints, shoulder_width_errors

SIZE = (320, 240)


def _poses(body, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.array([random_pose(body, rng) for _ in range(n)])


def test_a_sequence_against_itself_has_no_error(body):
    q = _poses(body, 3)
    s = np.array([90.0, 100.0, 110.0])
    err = frame_errors(body, q, s, q.copy(), s.copy(), SIZE)
    assert err.px.shape == err.mm.shape == err.deg.shape == (3,)
    assert np.all(err.px == 0) and np.all(err.mm == 0) and np.all(err.deg == 0)


def test_a_root_shift_is_all_image_error_and_no_root_relative_error(body):
    q = _poses(body, 2, seed=1)
    s = np.array([100.0, 80.0])
    shifted = q.copy()
    shifted[:, :3] += [0.03, -0.04, 0.5]  # 5 cm in the image plane; depth never shows
    err = frame_errors(body, q, s, shifted, s, SIZE)
    assert np.allclose(err.px, s * 0.05)
    assert np.allclose(err.mm, 0, atol=1e-9) and np.all(err.deg == 0)


def test_a_scale_error_grows_with_each_point_s_distance_from_the_image_centre(body):
    q = _poses(body, 1, seed=2)
    s_true, s_est = np.array([100.0]), np.array([110.0])
    err = frame_errors(body, q, s_true, q, s_est, SIZE)
    xy = keypoints(body, q[0])[:, :2]
    assert err.px[0] == pytest.approx(0.1 * 100.0 * np.mean(np.linalg.norm(xy, axis=1)))
    assert err.mm[0] == 0


def test_one_joint_off_moves_only_the_points_it_carries(body):
    q = _poses(body, 1, seed=3)
    i = body.joint_names.index("left_elbow_flexion")
    off = q.copy()
    off[0, 7 + i] += 0.2
    err = frame_errors(body, q, np.array([100.0]), off, np.array([100.0]), SIZE)
    assert err.deg[0] == pytest.approx(np.degrees(0.2) / (body.nq - 7))
    assert err.joint_deg.shape == (1, body.nq - 7)
    assert err.joint_deg[0, i] == pytest.approx(np.degrees(0.2))
    assert np.all(np.delete(err.joint_deg[0], i) == 0)
    cam = Camera(*SIZE, 100.0)
    moved = np.linalg.norm(cam.project(keypoints(body, q[0])) - cam.project(keypoints(body, off[0])), axis=1)
    names = [g.name for g in body.groups] + [p.name for p in body.parts]
    carried = {"left_wrist", "left_forearm", "left_hand"}
    assert all(moved[k] > 0.5 for k, n in enumerate(names) if n in carried)
    assert all(moved[k] < 1e-9 for k, n in enumerate(names) if n not in carried)
    assert err.px[0] == pytest.approx(np.mean(moved)) and err.mm[0] > 0


def test_shoulder_width_errors_are_in_shoulder_widths():
    detected = np.zeros((2, 3, 2))
    projected = detected.copy()
    projected[0, 1] = [30.0, 40.0]  # 50 px off
    left = np.array([[0.0, 0.0], [0.0, 0.0]])
    right = np.array([[100.0, 0.0], [0.0, 25.0]])
    out = shoulder_width_errors(projected, detected, left, right)
    assert out.shape == (2, 3)
    assert out[0, 1] == pytest.approx(0.5) and out[0, 0] == 0 and np.all(out[1] == 0)
    right[1] = left[1]  # a frame whose shoulders coincide stays finite
    assert np.all(np.isfinite(shoulder_width_errors(projected, detected, left, right)))
