import numpy as np

from pintrack.camera import Camera


def test_projection_convention_and_round_trip():
    cam = Camera(320, 240, 100.0)
    assert np.allclose(cam.project(np.array([0.0, 0.0, 5.0])), [160, 120])
    assert np.allclose(cam.project(np.array([0.1, -0.2, 1.0])), [170, 100])
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(50, 3))
    assert np.allclose(cam.unproject(cam.project(pts), pts[:, 2]), pts)


def test_pyramid_levels_keep_pixel_edges_aligned():
    cam = Camera(320, 240, 100.0)
    p = np.array([0.33, 0.21, 2.0])
    assert np.allclose(cam.at_level(2).project(p), cam.project(p) / 4)
