import json

import numpy as np
import pytest

from pintrack.errors import KeypointError, NameNotFoundError
from pintrack.keypoints import COCO_17, MEDIAPIPE_33, read_keypoint_map, read_keypoints


def _mediapipe_clip(n_frames: int, rng: np.random.Generator, names: bool = True) -> dict:
    frames = np.concatenate([rng.uniform(0, 300, (n_frames, 33, 2)), rng.uniform(0, 1, (n_frames, 33, 1))], axis=2)
    clip = {"width": 320, "height": 240, "frames": frames.tolist()}
    if names:
        clip["landmark_names"] = list(MEDIAPIPE_33)
    return clip


def test_a_multi_clip_mediapipe_file_reads_the_clip_named_by_its_video(tmp_path):
    rng = np.random.default_rng(0)
    doc = {"a.mkv": _mediapipe_clip(3, rng), "b.mkv": _mediapipe_clip(5, rng)}
    path = tmp_path / "kp.json"
    path.write_text(json.dumps(doc))
    track = read_keypoints(path, "some/folder/b.mkv")
    assert len(track) == 5 and track.names == MEDIAPIPE_33 and (track.width, track.height) == (320, 240)
    px, vis = track.frame(4).get("left_wrist")
    assert np.allclose(px, doc["b.mkv"]["frames"][4][15][:2]) and vis == pytest.approx(doc["b.mkv"]["frames"][4][15][2])
    with pytest.raises(NameNotFoundError, match=r"clip 'c.mkv' not in \[a.mkv, b.mkv\]"):
        read_keypoints(path, "c.mkv")
    with pytest.raises(KeypointError, match="several clips"):
        read_keypoints(path)
    with pytest.raises(KeypointError, match="out of range"):
        track.frame(5)


def test_a_clip_without_names_takes_the_layout_from_its_point_count(tmp_path):
    path = tmp_path / "kp.json"
    path.write_text(json.dumps(_mediapipe_clip(2, np.random.default_rng(1), names=False)))
    assert read_keypoints(path).names == MEDIAPIPE_33
    path.write_text(json.dumps({"frames": [[[1.0, 2.0, 0.5]] * 17]}))
    assert read_keypoints(path).names == COCO_17
    path.write_text(json.dumps({"frames": [[[1.0, 2.0, 0.5]] * 20]}))
    with pytest.raises(KeypointError, match="mediapipe .33. and coco .17."):
        read_keypoints(path)


def test_coco_annotations_keep_unlabelled_points_out(tmp_path):
    kp = []
    for k in range(17):
        kp += [10.0 * k, 5.0 * k, 0 if k == 3 else 2]
    path = tmp_path / "coco.json"
    path.write_text(json.dumps([{"keypoints": kp, "num_keypoints": 16}]))
    track = read_keypoints(path)
    assert track.names == COCO_17 and len(track) == 1
    assert track.visibility[0, 3] == 0 and track.visibility[0, 4] == 1
    assert np.allclose(track.frame(0).get("left_shoulder")[0], [50.0, 25.0])


@pytest.mark.parametrize("text, message", [
    ("{", "not valid JSON"),
    ('{"frames": "x"}', "list of frames"),
    ('{"frames": [[[1, 2, 3]]], "landmark_names": ["a", "b"]}', "1 points but 2 landmark names"),
    ('{"other": 1}', "no 'frames'"),
    ('[{"keypoints": [1, 2]}]', "51 numbers"),
])
def test_malformed_keypoint_files_get_one_clear_error(tmp_path, text, message):
    path = tmp_path / "kp.json"
    path.write_text(text)
    with pytest.raises(KeypointError, match=message):
        read_keypoints(path)
    with pytest.raises(KeypointError, match="not found"):
        read_keypoints(tmp_path / "missing.json")


def test_the_default_body_map_covers_both_layouts_on_real_links(body):
    kmap = read_keypoint_map(body)
    assert set(COCO_17) <= set(kmap.names) and set(kmap.links) <= set(body.link_names)
    # a keypoint at a link origin projects where that joint's centre does
    q = body.neutral()
    uv = kmap.project(body, q, 100.0, (320, 240), ("left_elbow",))
    oMi = body.joint_placements(q)
    centre = oMi[body.parts[body.part_index("left_forearm")].joint_id].translation
    assert np.allclose(uv[0], 100.0 * centre[:2] + [160, 120])


def test_a_map_naming_a_missing_link_names_the_valid_ones(body, tmp_path):
    path = tmp_path / "map.json"
    path.write_text(json.dumps({"nose": {"link": "heda", "point": [0, 0, 0]}}))
    with pytest.raises(NameNotFoundError, match=r"link 'heda' not in \[torso, "):
        read_keypoint_map(body, path)
    path.write_text(json.dumps({"nose": {"link": "head", "point": [0, 0]}}))
    with pytest.raises(KeypointError, match="entry 'nose'"):
        read_keypoint_map(body, path)
