import numpy as np
import yourdfpy

from pintrack.geometry import ellipsoid_from_geometry, ellipsoid_from_vertices


def test_primitive_rules(tmp_path):
    origin = np.eye(4)
    origin[:3, 3] = [0.1, 0.2, 0.3]
    box = yourdfpy.Geometry(box=yourdfpy.Box(size=np.array([0.2, 0.4, 0.6])))
    e = ellipsoid_from_geometry(box, origin, tmp_path)
    assert np.allclose(e.semi_axes, [0.1, 0.2, 0.3]) and np.allclose(e.centre, [0.1, 0.2, 0.3])
    cyl = yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=0.05, length=0.4))
    assert np.allclose(ellipsoid_from_geometry(cyl, np.eye(4), tmp_path).semi_axes, [0.05, 0.05, 0.2])
    sph = yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=0.07))
    assert np.allclose(ellipsoid_from_geometry(sph, np.eye(4), tmp_path).semi_axes, [0.07] * 3)


def test_principal_axes_of_a_box_cloud():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1, 1, (4000, 3)) * [0.3, 0.1, 0.05]
    rot = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    centre, r, semi = ellipsoid_from_vertices(pts @ rot.T + [1, 2, 3])
    assert np.allclose(np.sort(semi), [0.05, 0.1, 0.3], atol=0.01)
    assert np.allclose(centre, [1, 2, 3], atol=0.01)
    assert np.isclose(abs(r[:, np.argmax(semi)] @ rot[:, 0]), 1, atol=1e-3)
