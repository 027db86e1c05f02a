import numpy as np
import pytest

from pintrack.lighting import MAX_LIGHT, light_from_shading, light_step, relit, relit_turn_rate, shading


def _unit(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _about_vertical(deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _turned(seed: int, n: int, deg: float):
    """Template brightness, normals then and now (turned about the camera's vertical y axis)."""
    rng = np.random.default_rng(seed)
    normal_then = _unit(rng, n)
    value = rng.uniform(40, 200, n)
    return value, normal_then, normal_then @ _about_vertical(deg).T


def test_shading_is_the_ambient_on_the_dark_side_and_lambertian_on_the_lit():
    light = np.array([0.0, 0.0, -1.5])
    normals = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.6, 0.0, -0.8]])
    assert np.allclose(shading(normals, light), [2.5, 1.0, 1.0, 1.0 + 1.2])


def test_a_template_relit_for_its_own_normals_is_unchanged():
    value, then, _ = _turned(1, 50, 0.0)
    assert np.allclose(relit(value, then, then, np.array([0.4, -0.9, -1.1])), value)


def test_light_steps_converge_to_the_light_that_relit_the_pixels():
    """Robust Gauss-Newton from no light: slow while the residuals are large against their scale, then fast
    (the analytic slope is right). The clamp at the dark side lets even the light's vertical component show
    through a turn about the vertical."""
    true = np.array([-0.59, -0.92, -1.26])
    value, then, now = _turned(2, 3000, 25.0)
    frame = relit(value, then, now, true)
    ones, zeros = np.ones(len(value)), np.zeros(len(value))
    light = np.zeros(3)
    errors = []
    for _ in range(14):
        light = light_step(value, then, now, light, np.zeros(3), ones, zeros, frame, ones, 1e-6)
        errors.append(float(np.linalg.norm(light - true)))
    assert errors[-1] < 1e-6
    assert errors[-3] < 1e-2 * errors[-6]  # the last steps converge much faster than linearly


def test_pixels_that_do_not_belong_cannot_tilt_the_light():
    true = np.array([-0.5, 0.0, -1.0])
    value, then, now = _turned(3, 3000, 25.0)
    frame = relit(value, then, now, true)
    rng = np.random.default_rng(4)
    lost = rng.random(len(value)) < 0.2  # a fifth of the pixels on the background
    frame[lost] = rng.uniform(0, 255, lost.sum())
    ones, zeros = np.ones(len(value)), np.zeros(len(value))
    light = np.zeros(3)
    for _ in range(8):
        light = light_step(value, then, now, light, np.zeros(3), ones, zeros, frame, ones, 1e-6)
    assert np.allclose(light[[0, 2]], true[[0, 2]], atol=0.05)


def test_the_prior_holds_the_light_without_turning_normals_and_its_strength_is_bounded():
    value, then, now = _turned(5, 500, 0.0)
    ones, zeros = np.ones(len(value)), np.zeros(len(value))
    last = np.array([0.3, -0.2, -0.8])
    # normals that have not turned say nothing of the light: the step stays at the last frame's
    same = light_step(value, then, now, last, last, ones, zeros, 1.1 * value, ones, 100.0)
    assert np.allclose(same, last)
    _, then, now = _turned(5, 500, 40.0)
    far = light_step(value, then, now, np.array([0.0, 0.0, -2.9]), np.array([0.0, 0.0, -2.9]), ones, zeros,
                     relit(value, then, now, np.array([0.0, 0.0, -40.0])), ones, 1e-9)
    assert np.linalg.norm(far) == pytest.approx(MAX_LIGHT)


@pytest.mark.parametrize(("joint", "part"), [("right_elbow_pronation", "right_forearm"),
                                             ("right_shoulder_rotation", "right_upper_arm")])
def test_the_renderers_light_relights_a_rolled_limb_as_the_renderer_shades_it(body, joint, part):
    # a limb rolled under the light, rendered without texture, noise or JPEG: what changes is the shading
    import cv2

    from pintrack.camera import Camera
    from pintrack.image import pyramid
    from pintrack.raster import rasterize
    from pintrack.synth.motion import taichi_motion
    from pintrack.synth.render import Renderer, RenderOptions

    motion = taichi_motion(body, 11)
    q0, s = motion.q[10].copy(), float(motion.scale[10])
    q1 = q0.copy()
    q1[7 + body.joint_names.index(joint)] += np.radians(20.0)
    renderer = Renderer(body, RenderOptions(noise_sigma=0.0, jpeg_quality=0, texture_contrast=0.0))
    before, after = (pyramid(renderer.render(q, s), 1)[0] for q in (q0, q1))
    c0, r0 = body.part_poses(q0)
    c1, r1 = body.part_poses(q1)
    semi = np.array([p.semi_axes for p in body.parts])
    ras = rasterize(Camera(320, 240, s), c0, r0, semi)
    k = [p.name for p in body.parts].index(part)
    rows, cols = np.nonzero(cv2.erode((ras.part_id == k).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
    local = (ras.points[rows, cols] - c0[k]) @ r0[k]  # the part's own frame [m]
    moved = local @ r1[k].T + c1[k]
    seen = after.sample(np.column_stack([s * moved[:, 0] + 160, s * moved[:, 1] + 120]))[0][:, 0]
    value = before.stack[rows, cols, 0].astype(np.float64)
    normal = local / body.parts[k].semi_axes**2  # the quadric's gradient, in the ellipsoid's frame
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    then, now = normal @ r0[k].T, normal @ r1[k].T
    unlit = np.sqrt(np.mean((seen - value) ** 2))
    lit = np.sqrt(np.mean((seen - relit(value, then, now, renderer.light)) ** 2))
    assert unlit > 3.0  # the roll does change the shading the part shows
    assert lit < unlit / 3


def test_the_relit_brightness_turns_at_the_rate_finite_differences_give():
    from scipy.spatial.transform import Rotation

    value, then, now = _turned(5, 400, 30.0)
    light = np.array([0.4, -0.9, -0.6])
    rate = relit_turn_rate(value, then, now, light)
    for axis in np.eye(3):
        h = 1e-6
        turned = now @ Rotation.from_rotvec(h * axis).as_matrix().T
        numeric = (relit(value, then, turned, light) - relit(value, then, now, light)) / h
        kept = np.abs(now @ light) > 1e-3  # away from the shadow's edge, where the rate jumps
        assert np.allclose(rate[kept] @ axis, numeric[kept], rtol=1e-4, atol=1e-3)


def test_one_images_shading_across_parts_of_unknown_albedo_gives_its_light():
    rng = np.random.default_rng(8)
    normal = _unit(rng, 3000)
    normal[:, 2] = -np.abs(normal[:, 2])  # the half that faces the camera
    part = np.sort(rng.integers(0, 6, 3000))
    albedo = rng.uniform(60, 160, 6)
    light = np.array([-0.6, -0.9, -1.2])
    texture = 1.0 + 0.15 * rng.normal(size=3000)
    value = albedo[part] * texture * shading(normal, light)
    fitted = light_from_shading(value, normal, part, np.ones(3000), 6)
    assert np.linalg.norm(fitted - light) < 0.05 * np.linalg.norm(light)
    assert np.allclose(light_from_shading(albedo[part] * texture, normal, part, np.ones(3000), 6), 0.0, atol=0.1)
