import numpy as np

from pintrack.camera import Camera
from pintrack.raster import interior_mask, rasterize


def test_sphere_area_depth_and_occlusion():
    cam = Camera(200, 200, 100.0)
    eye = np.eye(3)[None]
    # a front sphere (z = 2) half covering a back sphere (z = 3)
    centres = np.array([[0.0, 0.0, 3.0], [0.2, 0.0, 2.0]])
    ras = rasterize(cam, centres, np.repeat(eye, 2, axis=0), np.array([[0.3] * 3, [0.2] * 3]))
    front = ras.part_id == 1
    assert abs(front.sum() - np.pi * 20**2) < 0.02 * np.pi * 20**2
    # the front sphere's nearest point faces the camera at z = 2 - r
    assert np.isclose(ras.points[front][:, 2].min(), 1.8, atol=1e-3)
    assert np.all(ras.normal_z[front] < 0)
    back = ras.part_id == 0
    assert back.sum() < np.pi * 30**2 * 0.9  # occluded part


def test_parts_outside_the_image_are_clipped():
    cam = Camera(100, 80, 100.0)
    ras = rasterize(cam, np.array([[0.55, 0.0, 2.0], [5.0, 5.0, 2.0]]), np.repeat(np.eye(3)[None], 2, 0),
                    np.array([[0.2] * 3, [0.1] * 3]))
    assert 0 < (ras.part_id == 0).sum() < np.pi * 400 and not (ras.part_id == 1).any()


def test_interior_mask_drops_boundaries():
    pid = np.full((10, 10), -1, dtype=np.int16)
    pid[2:8, 2:8] = 0
    pid[2:8, 5:8] = 1
    m = interior_mask(pid, 1)
    assert m[4, 3] and not m[2, 3] and not m[4, 4] and not m[4, 5] and m[4, 6]
