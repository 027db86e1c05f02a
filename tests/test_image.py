import numpy as np

from pintrack.image import Level, pyramid


def _ramp_level(h: int = 40, w: int = 60) -> Level:
    """A level whose three channels are planes, so bilinear sampling is exact."""
    rows, cols = np.mgrid[0:h, 0:w].astype(np.float32)
    return Level(np.dstack([2.0 * cols + 3.0 * rows, cols, rows]).astype(np.float32))


def test_sampling_is_bilinear_at_pixel_centres_plus_half():
    level = _ramp_level()
    uv = np.array([[0.5, 0.5], [10.75, 3.25], [59.5, 39.5]])
    samp, inside = level.sample(uv)
    x, y = uv[:, 0] - 0.5, uv[:, 1] - 0.5
    assert np.allclose(samp[:, 0], 2 * x + 3 * y, atol=1e-3)
    assert np.allclose(samp[:, 1:], np.stack([x, y], axis=1), atol=1e-3)
    assert inside.all()
    assert not level.sample(np.array([[-1.0, 5.0], [5.0, 40.5]]))[1].any()


def test_sampling_more_points_than_remap_takes_in_one_column():
    level = _ramp_level()
    rng = np.random.default_rng(0)
    uv = rng.uniform([0.5, 0.5], [59.5, 39.5], size=(70_001, 2))
    samp, inside = level.sample(uv)
    assert samp.shape == (70_001, 3) and inside.all()
    assert np.allclose(samp[:, 0], 2 * (uv[:, 0] - 0.5) + 3 * (uv[:, 1] - 0.5), atol=1e-2)


def test_pyramid_halves_each_level_and_differentiates():
    frame = np.tile((np.arange(64, dtype=np.float32) * 2.0)[None, :], (48, 1))
    levels = pyramid(frame, 3)
    assert [lv.shape for lv in levels] == [(48, 64), (24, 32), (12, 16)]
    # a ramp of 2 grey levels per pixel has Ix = 2 away from the borders (4 a pixel one level up)
    assert np.allclose(levels[0].stack[10:-10, 10:-10, 1], 2.0, atol=1e-3)
    assert np.allclose(levels[1].stack[6:-6, 6:-6, 1], 4.0, atol=1e-2)
    assert np.allclose(levels[0].stack[10:-10, 10:-10, 2], 0.0, atol=1e-3)
