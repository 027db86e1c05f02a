import json

import numpy as np
import pytest

from pintrack.errors import InitError, ResultError, VideoError
from pintrack.io import ResultLog, VideoReader, read_init, read_result, result_arrays, write_init, write_result
from pintrack.pose import Pose


def test_init_round_trip(body, tmp_path):
    q = body.neutral()
    q[7] = 0.3
    write_init(tmp_path / "i.json", Pose(q, 123.0))
    pose = read_init(tmp_path / "i.json", body)
    assert np.allclose(pose.q, q) and pose.scale_px_per_m == 123.0


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{", "not valid JSON"),
        ('{"q": [1, 2]}', "must be an object with 'q' and 'scale'"),
        ('{"q": [1, 2], "scale": 100}', "has 2 values, the body needs 29"),
        ('{"q": "abc", "scale": 100}', "must be a list"),
        ('{"q": [NaN], "scale": 100}', "must be finite"),
        ("Q", "not valid JSON"),
    ],
)
def test_bad_init_files(body, tmp_path, text, message):
    p = tmp_path / "i.json"
    p.write_text(text)
    with pytest.raises(InitError, match=message):
        read_init(p, body)


def test_non_positive_scale_and_missing_init(body, tmp_path):
    p = tmp_path / "i.json"
    p.write_text(json.dumps({"q": list(body.neutral()), "scale": 0}))
    with pytest.raises(InitError, match="positive"):
        read_init(p, body)
    with pytest.raises(InitError, match="not found"):
        read_init(tmp_path / "none.json", body)


def test_result_is_written_atomically_and_read_back(body, tmp_path):
    out = tmp_path / "r.npz"
    q = np.tile(body.neutral(), (3, 1))
    write_result(out, body, {"q": q, "scale": np.ones(3)})
    res = read_result(out)
    assert res["q"].shape == (3, body.nq) and list(res["joint_names"]) == list(body.joint_names)
    assert [p.name for p in tmp_path.iterdir()] == ["r.npz"]  # no temporary left behind
    with pytest.raises(ResultError, match="does not exist"):
        write_result(tmp_path / "no" / "r.npz", body, {"q": q, "scale": np.ones(3)})


def test_result_arrays_are_what_the_command_line_writes_and_read_back_unchanged(body, tmp_path):
    from pintrack.tracker import FrameResult

    rng = np.random.default_rng(4)
    q = rng.normal(size=(3, body.nq))
    n_parts = len(body.parts)
    # frame 0 is the given pose and has no per-part confidence; the others have one per part
    results = [FrameResult(0, q[0], 100.0)] + [
        FrameResult(k, q[k], 100.0 + k, residual=2.0 * k, inlier_fraction=0.9, n_pixels=500 + k, confidence=0.8,
                    lost=k == 2, part_confidence=np.full(n_parts, 0.1 * k)) for k in (1, 2)]
    arrays = result_arrays(results, fps=25.0, partial=True)
    assert np.array_equal(arrays["q"], q) and np.array_equal(arrays["scale"], [100.0, 101.0, 102.0])
    assert arrays["part_confidence"].shape == (3, n_parts) and np.all(np.isnan(arrays["part_confidence"][0]))
    assert np.allclose(arrays["part_confidence"][2], 0.2) and arrays["lost"].tolist() == [False, False, True]
    assert np.allclose(arrays["time_s"], [0.0, 0.04, 0.08]) and bool(arrays["partial"])
    write_result(tmp_path / "r.npz", body, arrays)
    back = read_result(tmp_path / "r.npz")
    for key, value in arrays.items():
        assert np.array_equal(back[key], value, equal_nan=value.dtype.kind == "f"), key
    assert back["joint_names"].tolist() == list(body.joint_names)


def test_the_result_log_packs_every_frame_as_the_results_were_and_refuses_a_mismatch(body):
    from pintrack.tracker import FrameResult

    rng = np.random.default_rng(6)
    n, n_parts = 150, len(body.parts)  # past the log's first capacity, twice
    q = rng.normal(size=(n, body.nq))
    parts = rng.uniform(-1, 1, (n, n_parts))
    results = [FrameResult(0, q[0], 90.0)] + [
        FrameResult(k, q[k], 90.0 + 0.1 * k, residual=float(rng.uniform(0, 9)), inlier_fraction=float(rng.uniform()),
                    n_pixels=int(rng.integers(0, 6000)), confidence=float(rng.uniform(-1, 1)), lost=bool(k % 7 == 0),
                    part_confidence=parts[k]) for k in range(1, n)]
    log = ResultLog()
    for r in results:
        log.append(r)
    arrays = log.arrays(fps=30.0)
    assert len(log) == n and arrays["q"].shape == (n, body.nq) and np.array_equal(arrays["q"], q)
    assert np.array_equal(arrays["n_pixels"], [r.n_pixels for r in results]) and arrays["n_pixels"].dtype == np.int64
    assert arrays["lost"].dtype == bool and arrays["lost"].tolist() == [r.lost for r in results]
    for key, field in (("scale", "scale_px_per_m"), ("residual", "residual"), ("inlier_fraction", "inlier_fraction"),
                       ("confidence", "confidence")):
        assert np.array_equal(arrays[key], [getattr(r, field) for r in results]), key
    assert np.all(np.isnan(arrays["part_confidence"][0])) and np.array_equal(arrays["part_confidence"][1:], parts[1:])
    with pytest.raises(ResultError, match="part confidences"):
        log.append(FrameResult(n, q[0], 90.0, part_confidence=np.zeros(3)))
    with pytest.raises(ResultError, match="values of q"):
        log.append(FrameResult(n, q[0, :7], 90.0))


def test_bad_result_files(body, tmp_path):
    with pytest.raises(ResultError, match="not found"):
        read_result(tmp_path / "none.npz")
    np.save(tmp_path / "lone.npy", np.zeros(3))  # an array, not an archive
    (tmp_path / "video.mkv").write_bytes(b"\x1aE\xdf\xa3" + b"not a result" * 50)
    for name in ("lone.npy", "video.mkv"):
        with pytest.raises(ResultError, match=r"is not a \.npz archive"):
            read_result(tmp_path / name)
    np.savez(tmp_path / "noq.npz", scale=np.ones(3))
    with pytest.raises(ResultError, match="has no 'q' array"):
        read_result(tmp_path / "noq.npz")


def test_bad_videos(tmp_path):
    with pytest.raises(VideoError, match="not found"):
        VideoReader(tmp_path / "v.mkv")
    (tmp_path / "e.mkv").write_bytes(b"")
    with pytest.raises(VideoError, match="empty"):
        VideoReader(tmp_path / "e.mkv")
    (tmp_path / "t.mkv").write_bytes(b"this is not a video" * 100)
    with pytest.raises(VideoError, match="not a readable video"):
        VideoReader(tmp_path / "t.mkv")


def test_video_frames_come_in_order_and_an_early_stop_ends_the_decoder(tmp_path):
    import threading

    import cv2

    from pintrack.viz.overlay import VideoWriter

    path = tmp_path / "v.mkv"
    rng = np.random.default_rng(0)
    with VideoWriter(path, 30.0, (64, 48)) as writer:
        for k in range(20):
            writer.write(np.full((48, 64, 3), 10 * k, dtype=np.uint8) + rng.integers(0, 5, (48, 64, 3), dtype=np.uint8))
    cap = cv2.VideoCapture(str(path))
    direct = []
    while True:
        ok, raw = cap.read()
        if not ok:
            break
        direct.append(raw)
    cap.release()
    frames = list(VideoReader(path))
    assert len(frames) == len(direct) == 20
    assert all(np.array_equal(a, b) for a, b in zip(frames, direct, strict=True))
    before = threading.active_count()
    reader = iter(VideoReader(path))
    assert np.array_equal(next(reader), direct[0]) and np.array_equal(next(reader), direct[1])
    reader.close()  # what a consumer's break or exception does to the generator
    assert threading.active_count() == before
