import numpy as np
import pinocchio as pin
import pytest

from pintrack.body import Body
from pintrack.errors import BodyError, NameNotFoundError

LINKS = ["torso", "head", "left_upper_arm", "left_forearm", "left_hand", "left_thigh", "left_calf",
         "right_upper_arm", "right_forearm", "right_hand", "right_thigh", "right_calf"]


def test_default_body_follows_conventions(body):
    assert body.nq == 7 + 22 and body.model.nv == 28
    assert sorted(p.name for p in body.parts) == sorted(LINKS)
    spherical = sorted(g.name for g in body.groups if g.spherical)
    assert spherical == ["left_hip", "left_shoulder", "right_hip", "right_shoulder"]
    sizes = {g.name: len(g.joint_ids) for g in body.groups}
    assert sizes["left_elbow"] == 2 and sizes["left_wrist"] == 2 and sizes["left_knee"] == 1
    assert np.all(body.lower < body.upper)


def test_default_body_is_about_170cm_upright(body):
    centres, rots = body.part_poses(body.neutral())
    half = [np.sqrt(((r * p.semi_axes**2) @ r.T)[2, 2]) for r, p in zip(rots, body.parts, strict=True)]
    top = max(c[2] + h for c, h in zip(centres, half, strict=True))
    bottom = min(c[2] - h for c, h in zip(centres, half, strict=True))
    assert 1.6 < top - bottom < 1.8
    # link frame origins are joint centres: the left shoulder is left (+y) and up (+z) of the torso origin
    head = body.parts[body.part_index("left_upper_arm")]
    assert head.centre[2] < 0


def test_unknown_link_names_the_valid_ones(body):
    with pytest.raises(NameNotFoundError, match=r"link 'torsoo' not in \[torso, head"):
        body.part_index("torsoo")


def _write(tmp_path, text):
    p = tmp_path / "b.urdf"
    p.write_text(text)
    return p


def test_bad_urdfs_get_clear_errors(tmp_path):
    with pytest.raises(BodyError, match="not found"):
        Body.from_urdf(tmp_path / "missing.urdf")
    with pytest.raises(BodyError, match="is a folder, not a .urdf file"):
        Body.from_urdf(tmp_path)
    with pytest.raises(BodyError, match="not valid XML"):
        Body.from_urdf(_write(tmp_path, "<robot><link"))
    prismatic = ('<robot name="r"><link name="a"><collision><geometry><sphere radius="0.1"/></geometry>'
                 '</collision></link><link name="b"/><joint name="j" type="prismatic"><parent link="a"/>'
                 '<child link="b"/><axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/>'
                 '</joint></robot>')
    with pytest.raises(BodyError, match="prismatic"):
        Body.from_urdf(_write(tmp_path, prismatic))
    with pytest.raises(BodyError, match="no link with collision or visual geometry"):
        Body.from_urdf(_write(tmp_path, '<robot name="r"><link name="a"/></robot>'))


def test_the_48_dof_xsens_body_loads_with_its_parts_and_groups():
    from conftest import shared_or_skip

    body = Body.from_urdf(shared_or_skip("urdf/humanSubject01_48dof.urdf"))
    assert body.nq == 7 + 48
    names = {p.name for p in body.parts}
    assert {"Pelvis", "Head", "LeftUpperArm", "RightForeArm", "LeftHand", "RightLowerLeg"} <= names
    assert not any(n.endswith("_f1") or n.endswith("_f2") for n in names)  # zero-size placeholders skipped
    assert sum(g.spherical for g in body.groups) >= 4  # shoulders and hips at least
    assert sorted(i for g in body.groups for i in g.q_index) == list(range(7, body.nq))


def test_the_default_body_cuts_into_its_four_limbs(body):
    parts = {c.name: {body.parts[k].name for k in c.parts} for c in body.chains}
    assert parts == {
        "left_hip_flexion": {"left_thigh", "left_calf"},
        "right_hip_flexion": {"right_thigh", "right_calf"},
        "left_shoulder_flexion": {"left_upper_arm", "left_forearm", "left_hand"},
        "right_shoulder_flexion": {"right_upper_arm", "right_forearm", "right_hand"},
    }
    covered = sorted(i for c in body.chains for i in c.q_index)
    assert covered == list(range(7, body.nq))  # the head is fixed to the torso: every angle is in a limb


def _tree_urdf() -> str:
    """A pelvis with two legs and a two-joint spine whose top carries a head and two arms."""
    def link(name: str) -> str:
        return f'<link name="{name}"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>'

    def joint(name: str, parent: str, child: str) -> str:
        return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
                '<origin xyz="0 0 0.2"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
                '</joint>')

    tree = [("lhip", "pelvis", "lthigh"), ("rhip", "pelvis", "rthigh"), ("spine1", "pelvis", "belly"),
            ("spine2", "belly", "chest"), ("neck", "chest", "head"), ("lshoulder", "chest", "larm"),
            ("lelbow", "larm", "lforearm"), ("rshoulder", "chest", "rarm")]
    links = ["pelvis"] + [c for _, _, c in tree]
    return '<robot name="tree">' + "".join(map(link, links)) + "".join(joint(*t) for t in tree) + "</robot>"


def test_chains_run_from_one_branching_to_the_next(tmp_path):
    body = Body.from_urdf(_write(tmp_path, _tree_urdf()))
    chains = {c.name: ({body.parts[k].name for k in c.parts}, len(c.q_index)) for c in body.chains}
    assert chains == {
        "lhip": ({"lthigh"}, 1), "rhip": ({"rthigh"}, 1), "spine1": ({"belly", "chest"}, 2),
        "neck": ({"head"}, 1), "lshoulder": ({"larm", "lforearm"}, 2), "rshoulder": ({"rarm"}, 1),
    }


def test_continuous_joints_become_wide_revolutes(tmp_path):
    urdf = ('<robot name="r"><link name="a"><collision><geometry><sphere radius="0.1"/></geometry></collision>'
            '</link><link name="b"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>'
            '<joint name="spin" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
            '</joint></robot>')
    body = Body.from_urdf(_write(tmp_path, urdf))
    assert body.nq == 8 and body.lower[0] < -6 and body.upper[0] > 6


def test_part_normals_are_the_unit_gradients_of_each_ellipsoid(body):
    """On each ellipsoid's surface the normal is unit, outward, and along the quadric's finite-difference gradient."""
    rng = np.random.default_rng(7)
    for part in body.parts:
        u = rng.normal(size=(20, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        points = part.centre + (u * part.semi_axes) @ part.rotation.T

        def quadric(x, part=part):
            return np.sum(((x - part.centre) @ part.rotation / part.semi_axes) ** 2, axis=1)

        h = 1e-6
        grad = np.stack([(quadric(points + h * e) - quadric(points - h * e)) / (2 * h) for e in np.eye(3)], axis=1)
        normals = part.normals(points)
        assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)
        assert np.allclose(normals, grad / np.linalg.norm(grad, axis=1, keepdims=True), atol=1e-6)
        assert np.all(np.sum(normals * (points - part.centre), axis=1) > 0)


def test_part_centres_are_where_the_joint_placements_put_each_ellipsoid_centre(body):
    """At a random pose, each part's centre from the joint frames as data holds them is Pinocchio's placement
    of the part's joint-frame centre, and what part_poses gives."""
    rng = np.random.default_rng(3)
    q = body.neutral()
    q[7:] = rng.uniform(body.lower, body.upper)
    data = body.model.createData()
    pin.forwardKinematics(body.model, data, q)
    centres = body.part_centres(data)
    placed = np.array([data.oMi[p.joint_id].act(p.centre) for p in body.parts])
    assert np.allclose(centres, placed, atol=1e-12)
    assert np.array_equal(centres, body.part_poses(q, body.model.createData())[0])
