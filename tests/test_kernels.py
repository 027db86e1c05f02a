import numpy as np
import pytest

from pintrack.camera import Camera
from pintrack.image import pyramid
from pintrack.kernels import (
    appearance_ncc,
    coverage_sums,
    distinct_best,
    feature_maps,
    photometric_residuals,
    pixel_flow_rows,
    relight_factors,
    robust_sums,
)
from pintrack.lighting import relit, shading
from pintrack.options import TrackerOptions
from pintrack.search import ChainKinematics


def _grid_points(cam: Camera, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """(N, 3) camera-frame points [m] that project to the centres of the pixels (rows, cols), at depth 0."""
    return cam.unproject(np.stack([cols + 0.5, rows + 0.5], axis=1))


def _identity_frames(n_parts: int) -> np.ndarray:
    """(P, 4, 3) joint frames at the camera frame: [p, 1] @ F = p."""
    return np.repeat(np.vstack([np.eye(3), np.zeros((1, 3))])[None], n_parts, axis=0)


def test_the_samples_and_points_are_those_of_the_level_and_the_frames():
    """Points carried by their part's frame and projected; the frame sampled there as ``Level.sample`` does."""
    rng = np.random.default_rng(3)
    img = pyramid(rng.uniform(0, 255, (48, 64)).astype(np.float32), 1)[0]
    cam = Camera(64, 48, 100.0)
    n = 500
    part = np.sort(rng.integers(0, 3, n))
    local = np.concatenate([rng.uniform(-0.3, 0.3, (n, 1)), rng.uniform(-0.25, 0.25, (n, 1)),
                            rng.uniform(-0.1, 0.1, (n, 1))], axis=1)
    rot = [np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(3)]
    origin = rng.uniform(-0.02, 0.02, (3, 3))
    frames = np.stack([np.vstack([r.T, o]) for r, o in zip(rot, origin, strict=True)])
    ones = np.ones(n)
    pts, grad, seen, w, expected, res = photometric_residuals(
        img.stack, frames, local, part, ones, ones, part, np.ones(3), np.zeros(3), cam.scale_px_per_m, cam.centre,
        None, np.zeros((n, 3)), np.zeros((n, 3)), None)
    want = np.einsum("nj,nij->ni", local, np.stack(rot)[part]) + origin[part]
    assert np.allclose(pts, want, atol=1e-12)
    samp, inside = img.sample(cam.project(want))
    assert 0 < inside.sum() < n  # some points fall off the image, with weight 0
    assert np.array_equal(w > 0, inside)
    # the same bilinear samples as OpenCV's remap, to its single precision, inside the image and out
    assert np.allclose(seen, samp[:, 0], atol=1e-3) and np.allclose(grad, samp[:, 1:], atol=1e-3)
    assert np.allclose(res, seen - 1.0) and np.array_equal(expected, ones)


def test_the_brightness_fit_recovers_shading_and_cannot_fade_a_mismatch():
    """Within the gain range a part's gain and offset are found exactly; a part whose pixels no longer match its
    template (slid off its texture) cannot fade the template's contrast below the range to hide it."""
    rng = np.random.default_rng(5)
    cam = Camera(20, 20, 100.0)
    rows, cols = np.divmod(np.arange(400), 20)
    part = np.repeat([0, 1], 200)
    value = rng.uniform(40, 200, 400)
    frame = np.where(part == 0, 0.8 * value + 10.0, rng.uniform(40, 200, 400))  # part 1: unrelated pixels
    stack = np.zeros((20, 20, 3), dtype=np.float32)
    stack[rows, cols, 0] = frame
    low, high = TrackerOptions().gain_range
    gain, bias = np.ones(2), np.zeros(2)
    ones = np.ones(400)
    *_, res = photometric_residuals(stack, _identity_frames(2), _grid_points(cam, rows, cols), part, value, ones,
                                    part, gain, bias, 100.0, cam.centre, None, np.zeros((400, 3)),
                                    np.zeros((400, 3)), (low, high))
    assert gain[0] == pytest.approx(0.8, abs=2e-3) and bias[0] == pytest.approx(10.0, abs=0.5)
    assert gain[1] == pytest.approx(low)  # the unconstrained fit is near 0 (no correlation)
    assert np.allclose(res, frame - (gain[part] * value + bias[part]), atol=1e-3)  # float32 frame
    faded = frame[part == 1] - np.mean(frame[part == 1])  # what a free gain of 0 would leave
    assert np.std(res[part == 1]) > 1.15 * np.std(faded)  # with a floor of 0.5 it would be 1.12


def test_the_template_is_relit_for_its_normals_turn():
    rng = np.random.default_rng(8)
    n = 300
    cam = Camera(20, 15, 100.0)
    rows, cols = np.divmod(np.arange(n), 20)
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    then = rng.normal(size=(n, 3))
    then /= np.linalg.norm(then, axis=1, keepdims=True)
    turn = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    frames = _identity_frames(1)
    frames[0, :3] = turn.T
    local = _grid_points(cam, rows, cols) @ turn  # lands on the pixel centres after the turn
    value = rng.uniform(40, 200, n)
    light = np.array([0.3, -0.5, -0.8])
    part = np.zeros(n, dtype=np.intp)
    _, _, _, _, expected, _ = photometric_residuals(
        np.zeros((15, 20, 3), dtype=np.float32), frames, local, part, value, np.ones(n), part, np.ones(1),
        np.zeros(1), 100.0, cam.centre, light, normal, then, None)
    assert np.allclose(expected, relit(value, then, normal @ turn.T, light))


def test_each_pixel_is_relit_by_its_own_parts_turn_in_whatever_order_the_parts_come():
    rng = np.random.default_rng(9)
    n, n_parts = 240, 3
    part = rng.integers(0, n_parts, n)  # runs of every length, a part coming back after others
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    then = rng.normal(size=(n, 3))
    then /= np.linalg.norm(then, axis=1, keepdims=True)
    turns = [np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(n_parts)]
    frames = _identity_frames(n_parts)
    for k, turn in enumerate(turns):
        frames[k, :3] = turn.T
    value = rng.uniform(40, 200, n)
    light = np.array([0.3, -0.5, -0.8])
    _, _, _, _, expected, _ = photometric_residuals(
        np.zeros((15, 20, 3), dtype=np.float32), frames, rng.normal(size=(n, 3)) * 0.01, part, value, np.ones(n),
        part, np.ones(n_parts), np.zeros(n_parts), 100.0, np.array([10.0, 7.5]), light, normal, then, None)
    now = np.array([turns[k] @ normal[i] for i, k in enumerate(part)])
    assert np.allclose(expected, relit(value, then, now, light))
    assert not np.allclose(expected, value)


def test_the_robust_sums_are_the_cauchy_cost_and_its_weights():
    rng = np.random.default_rng(2)
    n = 1000
    res = rng.standard_t(2, n) * 10
    w = rng.uniform(0, 1, n) * (rng.uniform(size=n) > 0.1)
    source = rng.integers(0, 2, n)
    part = rng.integers(0, 5, n)
    scale = np.array([12.0, 30.0])
    rw, cost, sq, total, inl, npx, evidence, part_cost = robust_sums(res, w, scale, source, part, 5)
    c = scale[source]
    r2 = (res / c) ** 2
    rho = w * 0.5 * c**2 * np.log1p(r2)
    assert np.allclose(rw, w / (1 + r2)) and cost == pytest.approx(rho.sum())
    assert sq == pytest.approx(np.sum(w * res**2)) and total == pytest.approx(w.sum()) and npx == np.sum(w > 0)
    assert inl == pytest.approx(np.sum(w * (1 / (1 + r2) > 0.5)))
    assert np.allclose(evidence, np.bincount(part, w / (1 + r2), 5))
    assert np.allclose(part_cost, np.bincount(part, rho, 5))
    # without scales, plain least squares
    rw, cost, *_ = robust_sums(res, w, None, source, part, 5)
    assert np.array_equal(rw, w) and cost == pytest.approx(np.sum(0.5 * w * res**2))


def test_the_silhouette_rows_sample_the_distance_as_the_level_does_and_are_its_cauchy_cost():
    """The distance and its gradient at each kept point are ``Level.sample``'s, its cost the Cauchy cost of the
    distance, its weight the Cauchy weight, summed per part; points off the frame, without weight, or deep in
    the foreground (distance and gradient 0: rows of zeros) are left out."""
    from pintrack.kernels import outside_rows

    rng = np.random.default_rng(5)
    dist_image = rng.uniform(0, 12, (48, 64)).astype(np.float32)
    dist_image[:, :20] = 0.0  # foreground: no distance, and no gradient a few pixels in
    level = pyramid(dist_image, 1)[0]
    cam = Camera(64, 48, 100.0)
    n = 400
    pts = np.concatenate([rng.uniform(-0.4, 0.4, (n, 1)), rng.uniform(-0.3, 0.3, (n, 1)), np.zeros((n, 1))], axis=1)
    part = rng.integers(0, 3, n)
    rows = rng.uniform(size=n) < 0.8
    weight = np.where(rng.uniform(size=n) < 0.9, 1.0, 0.0)
    (index, grad, w, dist), cost, part_cost = outside_rows(level.stack, pts, part, rows, weight,
                                                           cam.scale_px_per_m, cam.centre, 20.0, 3.0, 3)
    samp, inside = level.sample(cam.project(pts))
    zero = (samp[:, 0] == 0) & (samp[:, 1] == 0) & (samp[:, 2] == 0)
    assert np.array_equal(index, np.flatnonzero(rows & (weight > 0) & inside & ~zero))
    assert np.any(rows & (weight > 0) & inside & zero) and np.any(rows & (weight > 0) & ~inside)
    assert np.allclose(dist, samp[index, 0], atol=1e-3) and np.allclose(grad, samp[index, 1:], atol=1e-3)
    rho = 20.0 * 0.5 * 9.0 * np.log1p((dist / 3.0) ** 2)
    assert np.isclose(cost, rho.sum()) and np.allclose(part_cost, np.bincount(part[index], rho, minlength=3))
    assert np.allclose(w, 20.0 / (1.0 + (dist / 3.0) ** 2))


def _chain(body, name: str) -> tuple[ChainKinematics, np.ndarray]:
    """A chain's kinematics and its parent's placement (4, 4) [m]: turned as at the neutral pose, at the origin."""
    import pinocchio as pin

    kin = ChainKinematics.of(body, next(c for c in body.chains if c.name.startswith(name)))
    data = body.model.createData()
    pin.forwardKinematics(body.model, data, body.neutral())
    parent = data.oMi[kin.parent].homogeneous.copy()
    parent[:3, 3] = 0.0
    return kin, parent


def test_the_appearance_scores_are_the_parts_weighted_correlations_at_the_composed_frames(body):
    """Against numpy: the chain's frames composed as ``ChainKinematics.frames`` (itself checked against
    Pinocchio), the frame sampled bilinearly at pixel centres (scipy's order-1 interpolation, the border
    replicated), the model relit, each part's weighted correlation over its facing points inside the image."""
    from scipy.ndimage import map_coordinates

    rng = np.random.default_rng(7)
    kin, parent = _chain(body, "left_shoulder")
    cam = Camera(160, 120, 180.0)
    stack = pyramid(rng.uniform(0, 255, (120, 160)).astype(np.float32), 1)[0].stack
    n, n_j = 400, len(kin.joints)
    joint = np.sort(rng.integers(0, n_j, n))
    part = np.minimum(joint // 2, 2)
    local = rng.normal(0.0, 0.05, (n, 3))
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    value, weight = rng.uniform(20, 230, n), rng.uniform(0.2, 1.0, n)
    light = np.array([0.4, -0.9, -0.6])
    normal_then = rng.normal(size=(n, 3))
    normal_then /= np.linalg.norm(normal_then, axis=1, keepdims=True)
    then = shading(normal_then, light)
    angles = rng.uniform(kin.lower, kin.upper, (25, n_j))
    got = appearance_ncc(stack, parent, kin.placements, kin.axes, angles, joint, part, local, normal, value, then,
                         weight, cam.scale_px_per_m, cam.centre, 0.2, light)
    frames = kin.frames(parent, angles)
    for h in range(len(angles)):
        f = frames[h, joint]
        pts = np.einsum("nij,nj->ni", f[:, :3, :3], local) + f[:, :3, 3]
        nrm = np.einsum("nij,nj->ni", f[:, :3, :3], normal)
        xy = cam.project(pts) - 0.5
        inside = (xy >= 0).all(axis=1) & (xy[:, 0] <= 159) & (xy[:, 1] <= 119)
        seen = map_coordinates(stack[:, :, 0].astype(np.float64), [xy[:, 1], xy[:, 0]], order=1, mode="nearest")
        x = value * shading(nrm, light) / then
        w = weight * ((-nrm[:, 2] > 0.2) & inside)
        want = 0.0
        for k in range(3):
            wk, xk, yk = w[part == k], x[part == k], seen[part == k]
            if wk.sum() > 5:
                c = np.cov(xk, yk, aweights=wk, bias=True)
                want += c[0, 1] / np.sqrt(c[0, 0] * c[1, 1]) * wk.sum()
        assert abs(got[h] - want / weight.sum()) < 1e-9
    assert np.ptp(got) > 0.05  # the samples differ: the check is not of a constant


def test_the_coverage_is_the_silhouettes_area_times_their_mean_evidence(body):
    """With evidence 1 everywhere, each sample's coverage is the sum of its parts' projected ellipse areas,
    pi sqrt(det) of the image block of s^2 R diag(a^2) R^T; with evidence 1 on the left half of the image and
    0 on the right, each part counts its area times the share of its disc points that land on the left."""
    rng = np.random.default_rng(8)
    kin, parent = _chain(body, "right_hip")
    cam = Camera(320, 240, 100.0)
    k = 3
    joint = np.array([0, 2, len(kin.joints) - 1])
    centre = rng.normal(0.0, 0.05, (k, 3))
    rotation = np.stack([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(k)])
    semi = rng.uniform(0.03, 0.12, (k, 3))
    disc = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5], [-0.5, -0.5]])
    angles = rng.uniform(kin.lower, kin.upper, (10, len(kin.joints)))
    frames = kin.frames(parent, angles)[:, joint]
    rot_cam = frames[..., :3, :3] @ rotation
    cov = np.einsum("hkia,ka,hkja->hkij", rot_cam[..., :2, :], semi**2, rot_cam[..., :2, :]) * cam.scale_px_per_m**2
    areas = np.pi * np.sqrt(np.linalg.det(cov))  # (H, K) [px^2]
    got = coverage_sums(np.ones((240, 320), np.float32), parent, kin.placements, kin.axes, angles, joint, centre,
                        rotation, semi, cam.scale_px_per_m, cam.centre, disc)
    assert np.allclose(got, areas.sum(axis=1), rtol=1e-9)
    left = np.zeros((240, 320), np.float32)
    left[:, :160] = 1.0
    u = cam.project(np.einsum("hkij,kj->hki", frames[..., :3, :3], centre) + frames[..., :3, 3])[..., 0]
    # the disc's point (dx, dy) lands at x = u + sqrt(cov_xx) dx, whatever the ellipse's tilt
    share_left = (np.floor(u[..., None] + np.sqrt(cov[..., 0, 0])[..., None] * disc[:, 0]) < 160).mean(axis=-1)
    halves = coverage_sums(left, parent, kin.placements, kin.axes, angles, joint, centre, rotation, semi,
                           cam.scale_px_per_m, cam.centre, disc)
    assert np.allclose(halves, (areas * share_left).sum(axis=1), rtol=1e-9)
    assert 0 < share_left.mean() < 1


def test_the_distinct_picks_are_the_best_not_within_reach_of_a_better_one():
    """Against a plain Python loop over the samples, best first, on the compared joints only."""
    rng = np.random.default_rng(9)
    pool = rng.uniform(-1, 1, (300, 5))
    order = np.argsort(-rng.random(300))
    joints = np.array([True, False, True, True, False])
    for apart, keep in ((0.3, 6), (0.9, 4), (2.5, 3)):
        want: list[int] = []
        for i in order:
            if all(np.abs(pool[i, joints] - pool[j, joints]).max() > apart for j in want):
                want.append(int(i))
            if len(want) == keep:
                break
        got = distinct_best(pool, order, joints, apart, keep)
        assert got.tolist() == want
        assert len(want) == (1 if apart > 2 else keep)


def _twists(rng: np.random.Generator, n_parts: int = 5, n: int = 12) -> tuple[np.ndarray, ...]:
    """A random (P, n) activity mask and (n, 3) linear and angular twists, column 0 (the scale's) zero."""
    active = rng.uniform(size=(n_parts, n)) < 0.6
    active[:, :6] = True
    linear, angular = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    linear[0] = angular[0] = 0.0
    return active, linear, angular


def test_the_pixel_flow_is_each_points_image_motion_under_each_twist():
    """Column j > 0 is s * P (V_j + W_j x p) where j moves the point's part, else 0; column 0 is s * (X, Y)."""
    rng = np.random.default_rng(11)
    active, linear, angular = _twists(rng)
    points, part = rng.normal(size=(40, 3)), rng.integers(0, 5, 40)
    flow = pixel_flow_rows(active, linear, angular, points, part, 80.0)
    moved = linear[None] + np.cross(angular[None], points[:, None])  # (N, n, 3) v + w x p
    expected = 80.0 * moved[:, :, :2].transpose(0, 2, 1) * active[part][:, None, :]
    expected[:, :, 0] = 80.0 * points[:, :2]
    assert np.allclose(flow, expected, rtol=1e-12, atol=1e-12)
    assert np.all(flow[:, :, 1:][~np.repeat(active[part][:, None, 1:], 2, axis=1)] == 0.0)


def test_the_feature_maps_are_each_parts_twists_masked_below_the_scale_row():
    """T_k: row 0 picks the scale column, rows 1-5 are [Vx, Vy, Wx, Wy, Wz] where j moves part k, else 0."""
    rng = np.random.default_rng(12)
    active, linear, angular = _twists(rng)
    maps = feature_maps(active, linear, angular)
    twists = np.concatenate([linear[:, :2], angular], axis=1).T  # (5, n)
    expected = np.zeros((5, 6, 12))
    expected[:, 0, 0] = 1.0
    expected[:, 1:, 1:] = twists[None, :, 1:] * active[:, None, 1:]
    assert np.array_equal(maps, expected)


def test_the_relight_factors_are_minus_the_gain_times_the_value_over_the_shading():
    rng = np.random.default_rng(13)
    gain, group = rng.uniform(0.7, 1.4, 6), rng.integers(0, 6, 50)
    value, shade = rng.uniform(0, 255, 50), rng.uniform(1.0, 2.5, 50)
    assert np.array_equal(relight_factors(gain, group, value, shade), -gain[group] * value / shade)
