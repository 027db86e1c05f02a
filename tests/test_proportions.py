import numpy as np
import pytest

from pintrack.body import Body, default_body_path
from pintrack.errors import BodyError
from pintrack.proportions import scale_urdf


def test_scaled_body_has_the_new_proportions(body, tmp_path):
    small = Body.from_urdf(scale_urdf(default_body_path(), tmp_path / "s.urdf", length=0.9, girth=1.2))
    assert small.nq == body.nq and [p.name for p in small.parts] == [p.name for p in body.parts]
    for a, b in zip(body.parts, small.parts, strict=True):
        assert np.allclose(b.semi_axes, a.semi_axes * [1.2, 1.2, 0.9])
    ja, jb = body.joint_centres(body.neutral()), small.joint_centres(small.neutral())
    assert np.allclose(jb, 0.9 * ja)


def test_bad_factors_are_refused(tmp_path):
    with pytest.raises(BodyError, match="positive"):
        scale_urdf(default_body_path(), tmp_path / "s.urdf", length=0.0)
