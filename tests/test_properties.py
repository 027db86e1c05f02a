"""Property-based tests (hypothesis) of the loaders and the projection."""

import json
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pintrack.body import Body
from pintrack.camera import Camera
from pintrack.errors import BodyError, InitError
from pintrack.io import read_init

FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

json_values = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=True) | st.integers() | st.text(max_size=5),
    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=5), kids, max_size=4),
    max_leaves=12,
)


@FAST
@given(q=st.one_of(json_values, st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=29, max_size=29)),
       scale=json_values | st.floats(allow_nan=True, allow_infinity=True))
def test_init_loader_accepts_valid_poses_and_refuses_the_rest_clearly(body, tmp_path, q, scale):
    path = tmp_path / "init.json"
    path.write_text(json.dumps({"q": q, "scale": scale}))
    try:
        pose = read_init(path, body)
    except InitError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    assert pose.q.shape == (body.nq,) and np.all(np.isfinite(pose.q)) and pose.scale_px_per_m > 0
    assert math.isclose(np.linalg.norm(pose.q[3:7]), 1.0)


_GEOMS = st.sampled_from(["none", "sphere", "box", "cylinder", "zero_box"])
_JOINTS = st.sampled_from(["revolute", "revolute", "fixed", "prismatic", "continuous"])


def _urdf(links):
    out = ['<robot name="r">']
    for k, (geom, size, _, _) in enumerate(links):
        g = {
            "none": "",
            "sphere": f'<sphere radius="{size}"/>',
            "box": f'<box size="{size} {size / 2} {size * 2}"/>',
            "cylinder": f'<cylinder radius="{size / 3}" length="{size}"/>',
            "zero_box": '<box size="0 0 0"/>',
        }[geom]
        body = f"<collision><geometry>{g}</geometry></collision>" if g else ""
        out.append(f'<link name="l{k}">{body}</link>')
    for k, (_, _, kind, axis) in enumerate(links[1:], start=1):
        limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>' if kind in ("revolute", "prismatic") else ""
        out.append(f'<joint name="j{k}" type="{kind}"><parent link="l{k - 1}"/><child link="l{k}"/>'
                   f'<origin xyz="0 0 -0.2"/><axis xyz="{axis}"/>{limit}</joint>')
    out.append("</robot>")
    return "".join(out)


@FAST
@given(links=st.lists(st.tuples(_GEOMS, st.floats(0.01, 0.5), _JOINTS, st.sampled_from(["1 0 0", "0 1 0", "0 0 1"])),
                      min_size=1, max_size=6))
def test_urdf_loader_builds_a_body_or_says_why(tmp_path, links):
    path = tmp_path / "b.urdf"
    path.write_text(_urdf(links))
    kinds = [k for _, _, k, _ in links[1:]]
    try:
        body = Body.from_urdf(path)
    except BodyError as exc:
        msg = str(exc)
        assert "\n" not in msg
        assert ("prismatic" in kinds and "prismatic" in msg) or "no link with collision or visual geometry" in msg
        return
    assert body.nq == 7 + kinds.count("revolute") + kinds.count("continuous")
    assert len(body.parts) == sum(g in ("sphere", "box", "cylinder") for g, _, _, _ in links)
    covered = sorted(i for g in body.groups for i in g.q_index)
    assert covered == list(range(7, body.nq))  # every revolute belongs to exactly one group


@FAST
@given(w=st.integers(8, 2000), h=st.integers(8, 2000), s=st.floats(1.0, 5000.0),
       pts=st.lists(st.tuples(*[st.floats(-5, 5)] * 3), min_size=1, max_size=20), level=st.integers(0, 3))
def test_projection_round_trips(w, h, s, pts, level):
    cam = Camera(w, h, s)
    p = np.array(pts)
    assert np.allclose(cam.unproject(cam.project(p), p[:, 2]), p, atol=1e-9 * max(1.0, s))
    if w % 2**level == 0 and h % 2**level == 0:
        assert np.allclose(cam.at_level(level).project(p), cam.project(p) / 2**level)
