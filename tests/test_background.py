import numpy as np

from pintrack.background import BackgroundMosaic


def _scene(shape: tuple[int, int], seed: int = 0) -> np.ndarray:
    """A smooth random texture four times the frame's size, float32 grey levels in about [60, 200]."""
    import cv2

    h, w = shape
    rng = np.random.default_rng(seed)
    big = cv2.GaussianBlur(rng.uniform(0, 255, (4 * h, 4 * w)).astype(np.float32), (0, 0), 4.0)
    return (128 + (big - big.mean()) * (60 / big.std())).astype(np.float32)


def _view(scene: np.ndarray, origin: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The frame of ``shape`` whose pixel x shows the scene at ``x + origin`` (bilinear)."""
    import cv2

    h, w = shape
    mat = np.float32([[1, 0, origin[0]], [0, 1, origin[1]]])
    return cv2.warpAffine(scene, mat, (w, h), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)


def _box(shape: tuple[int, int], x0: int, y0: int, size: int) -> np.ndarray:
    mask = np.zeros(shape, dtype=bool)
    mask[y0:y0 + size, x0:x0 + size] = True
    return mask


def test_the_mosaic_tells_the_performer_from_a_moving_background_it_has_seen():
    """A textured backdrop drifts 1.3 px right and 0.4 px down a frame (the camera pans the other way), far
    enough over 40 frames that the mosaic is recentred, while a flat grey square (the performer) walks
    across it. In the next frame the square's pixels that differ from the backdrop are evidence of
    foreground (where the backdrop behind it was ever seen), the backdrop's are evidence of background, and
    the corner hidden in every frame is unknown."""
    shape = (60, 80)
    scene = _scene(shape)
    origin = np.array([100.0, 80.0])
    step = np.array([-1.3, -0.4])  # the scene point seen at x moves to x + 1.3, y + 0.4
    mosaic = BackgroundMosaic(shape, margin=20)
    for k in range(41):
        body = _box(shape, 10 + k, 20, 16) | _box(shape, 0, 0, 6)  # a corner the body always hides
        frame = np.where(body, 90.0, _view(scene, origin, shape)).astype(np.float32)
        if k == 40:
            break
        mosaic.add(frame, ~body, -step)
        origin = origin + step
    evidence = mosaic.foreground(frame)
    assert evidence.shape == shape and evidence.dtype == np.float32
    square = _box(shape, 50 + 2, 22, 12)
    differs = np.abs(_view(scene, origin, shape) - 90.0) > 20
    on_square = evidence[square & differs]
    assert np.all(on_square >= 0.0) and np.mean(on_square == 1.0) > 0.85  # the rest: behind it in every frame
    backdrop = ~cv2_dilate(body, 3)
    backdrop[:2], backdrop[-2:], backdrop[:, :2], backdrop[:, -2:] = False, False, False, False
    assert np.mean(evidence[backdrop] == -1.0) > 0.95
    assert np.all(evidence[:4, :4] == 0.0)  # never seen


def cv2_dilate(mask: np.ndarray, px: int) -> np.ndarray:
    import cv2

    return cv2.dilate(mask.astype(np.uint8), np.ones((2 * px + 1, 2 * px + 1), np.uint8)) > 0


def test_a_limb_the_tracker_has_lost_is_kept_out_of_the_mosaic():
    """A square moving unlike the backdrop, but outside the pixels the tracker gives the body (a lost limb),
    is not written: the next frame still shows it as foreground where it differs from the backdrop."""
    shape = (60, 80)
    scene = _scene(shape, seed=1)
    origin = np.array([100.0, 80.0])
    step = np.array([-0.7, 0.0])
    mosaic = BackgroundMosaic(shape)
    for k in range(13):
        limb = _box(shape, 20, 10 + 2 * k, 12)  # moves 2 px down a frame, the backdrop 0.7 px right
        frame = np.where(limb, 60.0 + 8 * (k % 2), _view(scene, origin, shape))
        frame = frame.astype(np.float32)
        if k == 12:
            break
        mosaic.add(frame, np.ones(shape, dtype=bool), -step)
        origin = origin + step
    evidence = mosaic.foreground(frame)
    differs = np.abs(_view(scene, origin, shape) - frame) > 20
    inner = _box(shape, 22, 10 + 2 * 12 + 2, 8)
    assert np.mean(evidence[inner & differs] == 1.0) > 0.9


def test_a_background_motion_not_measured_empties_the_mosaic():
    shape = (30, 40)
    mosaic = BackgroundMosaic(shape)
    frame = _scene(shape)[:30, :40].copy()
    mosaic.add(frame, np.ones(shape, dtype=bool), np.zeros(2))
    assert np.any(mosaic.foreground(frame) == -1.0)
    mosaic.add(frame, np.ones(shape, dtype=bool), None)
    assert np.all(mosaic.foreground(frame) == 0.0)


def test_the_distance_outside_the_foreground_is_zero_on_it_and_euclidean_beyond():
    """A disc of foreground with a few pixels inside it that match the background by chance: the distance is 0
    over the whole disc (the holes closed), the distance to the disc's edge outside it, at most the cap, and
    0 where the background was never seen."""
    from pintrack.background import distance_outside

    h, w = 120, 160
    rows, cols = np.mgrid[0:h, 0:w]
    radius = np.hypot(cols - 80.0, rows - 60.0)
    evidence = np.where(radius <= 25, 1.0, -1.0).astype(np.float32)
    rng = np.random.default_rng(0)
    inside = np.flatnonzero(radius.ravel() <= 22)
    evidence.ravel()[rng.choice(inside, 60, replace=False)] = -1.0  # isolated background-like pixels
    evidence[:, :10] = 0.0  # never seen
    dist = distance_outside(evidence, cap_px=12.0)
    assert dist.dtype == np.float32 and dist.shape == (h, w)
    assert np.all(dist[radius <= 24] == 0.0)
    ring = (radius > 27) & (radius < 35) & (cols >= 10)
    assert np.allclose(dist[ring], radius[ring] - 25.0, atol=1.0)
    assert dist.max() == 12.0 and np.all(dist[(radius > 38) & (cols >= 23)] == 12.0)
    assert np.all(dist[:, :10] == 0.0)
