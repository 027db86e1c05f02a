import numpy as np

from pintrack.camera import Camera
from pintrack.kernels import interior_pixels
from pintrack.raster import covered, interior_mask, rasterize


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


def test_a_turned_ellipsoid_is_its_silhouette_and_its_near_surface():
    rng = np.random.default_rng(3)
    rot, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    centre, semi = np.array([0.05, -0.02, 2.0]), np.array([0.3, 0.15, 0.1])
    cam = Camera(160, 120, 200.0)
    ras = rasterize(cam, centre[None], rot[None], semi[None])
    quadric = (rot / semi**2) @ rot.T
    # pixel centres inside the projected ellipse (covariance R diag(a^2) R^T, its XY block) are the part's
    cov = ((rot * semi**2) @ rot.T)[:2, :2]
    v, u = np.mgrid[0:120, 0:160]
    xy = np.stack([(u + 0.5 - cam.centre[0]) / 200.0, (v + 0.5 - cam.centre[1]) / 200.0], axis=-1) - centre[:2]
    level = np.einsum("...i,ij,...j->...", xy, np.linalg.inv(cov), xy)
    clear = np.abs(level - 1) > 1e-9
    assert np.array_equal((ras.part_id == 0)[clear], (level <= 1)[clear]) and (ras.part_id == 0).sum() > 500
    # each point is on the surface, on the near side, with the normal's z the quadric gradient's
    d = ras.points[ras.part_id == 0] - centre
    assert np.allclose(np.einsum("ni,ij,nj->n", d, quadric, d), 1.0, atol=1e-9)
    grad = d @ quadric
    assert np.all(grad[:, 2] <= 1e-12)
    assert np.allclose(ras.normal_z[ras.part_id == 0], grad[:, 2] / np.linalg.norm(grad, axis=1), atol=1e-6)


def test_parts_outside_the_image_are_clipped():
    cam = Camera(100, 80, 100.0)
    ras = rasterize(cam, np.array([[0.55, 0.0, 2.0], [5.0, 5.0, 2.0]]), np.repeat(np.eye(3)[None], 2, 0),
                    np.array([[0.2] * 3, [0.1] * 3]))
    assert 0 < (ras.part_id == 0).sum() < np.pi * 400 and not (ras.part_id == 1).any()


def test_covered_is_the_rasters_body_pixels():
    rng = np.random.default_rng(11)
    cam = Camera(160, 120, 150.0)
    for _ in range(5):
        n = 6
        rots = np.array([np.linalg.qr(rng.standard_normal((3, 3)))[0] for _ in range(n)])
        centres = np.column_stack([rng.uniform(-0.6, 0.6, (n, 2)), rng.uniform(1.5, 2.5, n)])
        semi = rng.uniform(0.03, 0.3, (n, 3))
        mask = covered(cam, centres, rots, semi)
        assert mask.shape == (120, 160) and mask.dtype == bool
        assert np.array_equal(mask, rasterize(cam, centres, rots, semi).part_id >= 0) and mask.any()


def test_interior_mask_drops_boundaries():
    pid = np.full((10, 10), -1, dtype=np.int16)
    pid[2:8, 2:8] = 0
    pid[2:8, 5:8] = 1
    m = interior_mask(pid, 1)
    assert m[4, 3] and not m[2, 3] and not m[4, 4] and not m[4, 5] and m[4, 6]


def _eroded(part_id: np.ndarray, margin: int) -> np.ndarray:
    """The interior mask by whole-array numpy steps (the code the compiled loop replaced)."""
    ok = part_id >= 0
    for _ in range(margin):
        pid = part_id
        same = np.ones_like(ok)
        same[1:, :] &= pid[1:, :] == pid[:-1, :]
        same[:-1, :] &= pid[:-1, :] == pid[1:, :]
        same[:, 1:] &= pid[:, 1:] == pid[:, :-1]
        same[:, :-1] &= pid[:, :-1] == pid[:, 1:]
        ok &= same
        part_id = np.where(ok, part_id, -2).astype(np.int16)
    return ok


def test_interior_mask_taken_in_the_bodys_box_is_the_whole_images():
    rng = np.random.default_rng(2)
    for trial in range(40):
        pid = np.full((30, 40), -1, dtype=np.int16)
        r0, c0 = rng.integers(0, 25), rng.integers(0, 35)  # some boxes touch the image's edges
        r1, c1 = rng.integers(r0 + 1, 31), rng.integers(c0 + 1, 41)
        pid[r0:r1, c0:c1] = rng.integers(0, 3, (r1 - r0, c1 - c0)) if trial % 2 else rng.integers(0, 2)
        pid[rng.random(pid.shape) < 0.05] = -1
        for margin in (1, 2, 3):
            assert np.array_equal(interior_mask(pid, margin), interior_pixels(pid, margin))
            assert np.array_equal(interior_pixels(pid, margin), _eroded(pid, margin))
    assert not interior_mask(np.full((5, 5), -1, dtype=np.int16), 2).any()
