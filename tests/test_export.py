import json

import numpy as np
import pinocchio as pin
import pytest

from pintrack.errors import NameNotFoundError
from pintrack.export import CAMERA_TO_YUP, bvh_joint_nodes, export, read_csv, to_bvh, to_csv, to_json
from pintrack.synth.bvh import read_bvh
from pintrack.synth.motion import taichi_motion


@pytest.fixture(scope="module")
def result(body):
    m = taichi_motion(body, 25)
    return {"q": m.q, "scale": m.scale, "time_s": np.arange(25) / 30.0}


def test_bvh_read_back_matches_forward_kinematics(body, result, tmp_path):
    path = tmp_path / "m.bvh"
    path.write_text(to_bvh(body, result))
    bvh = read_bvh(path)
    assert bvh.motion.shape[0] == 25 and np.isclose(bvh.frame_time, 1 / 30)
    data = body.model.createData()
    groups = {g.name: g for g in body.groups}
    worst = 0.0
    for t in range(25):
        _, pos = bvh.global_transforms(t)
        pin.forwardKinematics(body.model, data, result["q"][t])
        for name in bvh_joint_nodes(body):
            ref = result["q"][t, :3] if name == "root" else data.oMi[groups[name].joint_ids[0]].translation
            worst = max(worst, float(np.linalg.norm(pos[bvh.index(name)] - CAMERA_TO_YUP @ ref)))
    assert worst < 1e-3


def _blender_structure_errors(text):
    """The structure Blender's line-based BVH importer expects (its parsing, restated as checks)."""
    lines = [ln.split() for ln in text.splitlines() if ln.strip()]
    errors, names, i = [], set(), 1
    if lines[0] != ["HIERARCHY"]:
        errors.append("first line is not HIERARCHY")
    while lines[i] != ["MOTION"]:
        head = lines[i][0]
        if head in ("ROOT", "JOINT"):
            if len(lines[i]) != 2 or lines[i][1] in names:
                errors.append(f"bad or repeated name line {lines[i]}")
            names.add(lines[i][1])
            if lines[i + 1] != ["{"] or lines[i + 2][0] != "OFFSET" or len(lines[i + 2]) != 4:
                errors.append(f"{lines[i][1]}: '{{' then OFFSET x y z must follow")
            ch = lines[i + 3]
            if ch[0] != "CHANNELS" or int(ch[1]) != len(ch) - 2:
                errors.append(f"{lines[i][1]}: CHANNELS line malformed")
            if sum(c.endswith("rotation") for c in ch[2:]) not in (0, 3):
                errors.append(f"{lines[i][1]}: rotations must come as three channels")
            i += 4
        elif lines[i] == ["End", "Site"]:
            if lines[i + 1] != ["{"] or lines[i + 2][0] != "OFFSET" or lines[i + 3] != ["}"]:
                errors.append("End Site block malformed")
            i += 4
        elif lines[i] == ["}"]:
            i += 1
        else:
            errors.append(f"unexpected line {lines[i]}")
            i += 1
    if lines[i + 1][0] != "Frames:" or len(lines[i + 1]) != 2 or lines[i + 2][:2] != ["Frame", "Time:"]:
        errors.append("MOTION must be followed by 'Frames: n' and 'Frame Time: dt'")
    return errors


def test_bvh_follows_blenders_importer_structure(body, result):
    text = to_bvh(body, result)
    assert _blender_structure_errors(text) == []
    n_channels = sum(int(ln.split()[1]) for ln in text.splitlines() if ln.strip().startswith("CHANNELS"))
    frames = text.split("Frame Time:")[1].splitlines()[1:]
    assert len(frames) == 25 and all(len(f.split()) == n_channels for f in frames)


def test_bvh_rest_pose_stands_upright_facing_plus_z(body):
    text = to_bvh(body, {"q": body.neutral()[None], "scale": np.ones(1)})
    offsets = {}
    lines = text.splitlines()
    for k, ln in enumerate(lines):
        if ln.strip().startswith(("JOINT", "ROOT")):
            offsets[ln.split()[1]] = np.array(lines[k + 2].split()[1:], float)
    assert offsets["left_shoulder"][0] > 0.1 and offsets["left_shoulder"][1] > 0.4  # left is +X, up is +Y
    assert offsets["left_elbow"][1] < -0.2  # the arm hangs down


def test_csv_and_json_round_trip_exactly(body, result, tmp_path):
    (tmp_path / "m.csv").write_text(to_csv(body, result))
    cols, table = read_csv(tmp_path / "m.csv")
    assert cols[0] == "time_s" and cols[-1] == f"{body.joint_names[-1]}_deg"
    assert np.array_equal(table[:, 9:], np.degrees(result["q"][:, 7:]))
    assert np.array_equal(table[:, 1:8], result["q"][:, :7]) and np.array_equal(table[:, 0], result["time_s"])
    doc = json.loads(to_json(body, result))
    assert np.array_equal(np.array(doc["q"]), result["q"]) and doc["joint_names"] == list(body.joint_names)


def test_unknown_format_names_the_valid_ones(body, result):
    with pytest.raises(NameNotFoundError, match=r"format 'fbx' not in \[bvh, csv, json\]"):
        export(body, result, "fbx")
