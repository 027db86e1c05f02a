import json
import subprocess
import sys

import numpy as np
import pytest

from pintrack.cli import main
from pintrack.io import read_result


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    out = tmp_path_factory.mktemp("seq")
    assert main(["synth", "--out", str(out), "--frames", "12"]) == 0
    return out


def test_track_writes_one_row_per_frame_with_frame_0_as_given(sequence, tmp_path):
    out = tmp_path / "r.npz"
    assert main(["track", str(sequence / "video.mkv"), "--init", str(sequence / "init.json"), "--out", str(out),
                 "--quiet"]) == 0
    res = read_result(out)
    init = json.loads((sequence / "init.json").read_text())
    truth = read_result(sequence / "truth.npz")
    assert res["q"].shape == truth["q"].shape and res["scale"].shape == (12,)
    assert np.allclose(res["q"][0], init["q"]) and res["scale"][0] == init["scale"]
    assert not bool(res["partial"])
    assert res["part_confidence"].shape == (12, 12) and np.all(np.isnan(res["part_confidence"][0]))


def test_every_method_of_track_runs_from_the_command_line(sequence, tmp_path):
    truth = read_result(sequence / "truth.npz")
    for method in ("fast", "flow", "paper"):
        out = tmp_path / f"{method}.npz"
        assert main(["track", str(sequence / "video.mkv"), "--init", str(sequence / "init.json"), "--out", str(out),
                     "--method", method, "--quiet"]) == 0
        res = read_result(out)
        assert res["q"].shape == truth["q"].shape and np.all(np.isfinite(res["q"]))


def test_track_sets_tracker_options_on_top_of_its_method(sequence, tmp_path):
    def track(*extra: str) -> np.ndarray:
        out = tmp_path / "r.npz"
        assert main(["track", str(sequence / "video.mkv"), "--init", str(sequence / "init.json"), "--out", str(out),
                     "--quiet", *extra]) == 0
        return read_result(out)["q"]

    plain, short = track(), track("--set", "iterations=1", "--set", "fine_iterations=1")
    assert np.array_equal(plain, track("--set", "fine_iterations=8"))  # the default's own value: the same run
    assert not np.allclose(plain, short)


def _run(*args):
    return subprocess.run([sys.executable, "-m", "pintrack", *args], capture_output=True, text=True, timeout=120)


def test_bad_input_is_one_line_and_non_zero(sequence, tmp_path):
    good_init = str(sequence / "init.json")
    (tmp_path / "bad.json").write_text('{"q": [1, 2, 3], "scale": 1}')
    cases = [
        (["track", str(tmp_path / "none.mkv"), "--init", good_init, "--out", str(tmp_path / "o.npz")], "not found"),
        (["track", str(sequence / "video.mkv"), "--init", str(tmp_path / "bad.json"), "--out", "o.npz"], "values"),
        (["track", str(sequence / "video.mkv"), "--init", good_init, "--out", str(tmp_path / "x" / "o.npz")],
         "does not exist"),
        (["track", str(sequence / "video.mkv"), "--init", good_init, "--out", "o.npz", "--body", "nope.urdf"],
         "not found"),
        (["track", str(sequence / "video.mkv"), "--init", good_init, "--out", str(tmp_path / "o.npz"), "--set",
          "recal=true"], "tracker option 'recal' not in"),
        (["synth", "--frames", "0", "--out", str(tmp_path / "s")], "frames 0 must be 1 or more"),
        (["synth", "--width", "8", "--out", str(tmp_path / "s")], "--width 8 must be 32 px or more"),
        (["bench", "--repeats", "0"], "--repeats 0 must be 1 or more"),
        (["bench", "--video", str(tmp_path / "clips")], "video folder '" + str(tmp_path / "clips") + "' not found"),
        (["bench", "--video", str(tmp_path)], "no .mkv or .mp4 videos in"),
        (["track", str(sequence / "video.mkv"), "--init", good_init, "--out", "o.npz", "--body", str(tmp_path)],
         "is a folder, not a .urdf file"),
    ]
    for args, message in cases:
        proc = _run(*args)
        assert proc.returncode != 0, args
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0] and "Traceback" not in proc.stderr, proc.stderr


def test_a_failed_run_keeps_an_earlier_result(sequence, tmp_path):
    out = tmp_path / "r.npz"
    out.write_bytes(b"earlier")
    (tmp_path / "bad.json").write_text("{")
    assert _run("track", str(sequence / "video.mkv"), "--init", str(tmp_path / "bad.json"), "--out",
                str(out)).returncode != 0
    assert out.read_bytes() == b"earlier"


def test_export_plot_and_overlay_commands(sequence, tmp_path):
    truth = str(sequence / "truth.npz")
    for fmt in ("csv", "json", "bvh"):
        out = tmp_path / f"m.{fmt}"
        assert main(["export", truth, "--format", fmt, "--out", str(out)]) == 0
        assert out.stat().st_size > 1000
    assert main(["plot", truth, "--out", str(tmp_path / "a.png")]) == 0
    assert main(["overlay", str(sequence / "video.mkv"), truth, "--out", str(tmp_path / "o.mp4")]) == 0
    assert (tmp_path / "o.mp4").stat().st_size > 10000
    proc = _run("export", truth, "--format", "fbx")
    assert proc.returncode != 0 and "Traceback" not in proc.stderr


def test_an_overlay_of_a_result_shorter_than_its_video_says_how_much_it_drew(sequence, tmp_path, capsys):
    full = np.load(sequence / "truth.npz")
    np.savez(tmp_path / "short.npz", q=full["q"][:5], scale=full["scale"][:5])
    out = tmp_path / "o.mp4"
    assert main(["overlay", str(sequence / "video.mkv"), str(tmp_path / "short.npz"), "--out", str(out)]) == 0
    assert "the result has 5 poses and the video more frames: drew the first 5" in capsys.readouterr().err
    assert out.stat().st_size > 1000


def test_an_initial_pose_outside_the_image_is_refused(sequence, tmp_path):
    init = json.loads((sequence / "init.json").read_text())
    init["q"][0] = 40.0  # 4000 px to the right
    (tmp_path / "far.json").write_text(json.dumps(init))
    proc = _run("track", str(sequence / "video.mkv"), "--init", str(tmp_path / "far.json"), "--out",
                str(tmp_path / "o.npz"))
    assert proc.returncode == 2 and "outside the 320x240 image" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and not (tmp_path / "o.npz").exists()


def test_a_truncated_video_keeps_every_pose_up_to_where_it_stops(sequence, tmp_path):
    data = (sequence / "video.mkv").read_bytes()
    (tmp_path / "cut.mkv").write_bytes(data[: len(data) // 2])
    out = tmp_path / "o.npz"
    proc = _run("track", str(tmp_path / "cut.mkv"), "--init", str(sequence / "init.json"), "--out", str(out),
                "--quiet")
    assert proc.returncode == 1 and "stopped decoding" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    res = read_result(out)
    assert 0 < len(res["q"]) < 12 and bool(res["partial"])


def test_frames_that_change_size_keep_the_poses_before(sequence, tmp_path, monkeypatch, capsys):
    import cv2

    import pintrack.cli
    from pintrack.io import VideoReader

    class Shrinking(VideoReader):
        """The sequence's video, whose frames shrink from frame 3 on (one container cannot hold both sizes)."""

        def __iter__(self):
            for k, frame in enumerate(super().__iter__()):
                yield frame if k < 3 else cv2.resize(frame, (160, 120))

    monkeypatch.setattr(pintrack.cli, "VideoReader", Shrinking)
    out = tmp_path / "o.npz"
    assert main(["track", str(sequence / "video.mkv"), "--init", str(sequence / "init.json"), "--out", str(out),
                 "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "frame 3 is 160x120, the video began at 320x240" in err[0]
    assert "kept the 3 frames before it" in err[0]
    res = read_result(out)
    assert len(res["q"]) == 3 and bool(res["partial"])


def test_ctrl_c_writes_the_frames_tracked_so_far_and_exits_130(tmp_path):
    import signal
    import time

    seq = tmp_path / "long"
    assert main(["synth", "--out", str(seq), "--frames", "150"]) == 0
    out = tmp_path / "o.npz"
    proc = subprocess.Popen([sys.executable, "-m", "pintrack", "track", str(seq / "video.mkv"), "--init",
                             str(seq / "init.json"), "--out", str(out), "--quiet"],
                            stderr=subprocess.PIPE, text=True)
    time.sleep(3.0)
    start = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert time.monotonic() - start < 5.0
    res = read_result(out)
    assert 0 < len(res["q"]) < 150 and bool(res["partial"]) and "interrupted" in err


def _truth_landmarks(body, truth, n_frames: int) -> dict:
    """A MediaPipe landmark file's clip of the sequence's video: the truth's first frames projected."""
    from pintrack.keypoints import MEDIAPIPE_33, read_keypoint_map

    kmap = read_keypoint_map(body)
    every = []
    for q, s in zip(truth["q"][:n_frames], truth["scale"][:n_frames], strict=True):
        frame = [[0.0, 0.0, 0.0]] * 33
        for name, p in zip(kmap.names, kmap.project(body, q, float(s), (320, 240)), strict=True):
            if name in MEDIAPIPE_33:
                frame[MEDIAPIPE_33.index(name)] = [float(p[0]), float(p[1]), 0.95]
        every.append(frame)
    return {"video.mkv": {"landmark_names": list(MEDIAPIPE_33), "width": 320, "height": 240, "frames": every}}


def test_init_from_keypoints_then_track(sequence, tmp_path, body):
    truth = read_result(sequence / "truth.npz")
    kp = tmp_path / "kp.json"
    kp.write_text(json.dumps(_truth_landmarks(body, truth, 1)))
    init = tmp_path / "init.json"
    proc = _run("init", str(sequence / "video.mkv"), "--keypoints", str(kp), "--out", str(init))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(init.read_text())
    assert doc["keypoint_rms_px"] < 3.0 and len(doc["q"]) == body.nq
    assert abs(doc["scale"] - truth["scale"][0]) < 0.1 * truth["scale"][0]
    out = tmp_path / "r.npz"
    assert main(["track", str(sequence / "video.mkv"), "--init", str(init), "--out", str(out), "--quiet"]) == 0
    assert read_result(out)["q"].shape == truth["q"].shape
    urdf = tmp_path / "person.urdf"
    proc = _run("init", str(sequence / "video.mkv"), "--keypoints", str(kp), "--out", str(init),
                "--fit-proportions", str(urdf))
    assert proc.returncode == 0 and urdf.is_file() and urdf.with_suffix(".keypoints.json").is_file(), proc.stderr
    assert json.loads(init.read_text())["body"] == str(urdf)
    assert main(["track", str(sequence / "video.mkv"), "--init", str(init), "--out", str(out), "--body", str(urdf),
                 "--quiet"]) == 0
    for args, message in [
        (["init", str(sequence / "video.mkv"), "--keypoints", str(tmp_path / "no.json"), "--out", str(init)],
         "not found"),
        (["init", str(sequence / "video.mkv"), "--keypoints", str(kp), "--clip", "x.mkv", "--out", str(init)],
         "clip 'x.mkv' not in [video.mkv]"),
        (["init", str(sequence / "video.mkv"), "--keypoints", str(kp), "--frame", "3", "--out", str(init)],
         "out of range"),
    ]:
        proc = _run(*args)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode != 0 and len(lines) == 1 and message in lines[0], proc.stderr


def test_a_real_clip_is_benched_again_from_jittered_starts(sequence, tmp_path, body):
    """``bench --video`` scores a clip against its keypoints, here the truth's own, once from the pose
    fitted to frame 0's and once more from a copy of it jittered by 1e-9 rad."""
    import shutil

    truth = read_result(sequence / "truth.npz")
    clips = tmp_path / "clips"
    clips.mkdir()
    shutil.copy(sequence / "video.mkv", clips / "video.mkv")
    (clips / "mediapipe_landmarks.json").write_text(json.dumps(_truth_landmarks(body, truth, len(truth["q"]))))
    out = tmp_path / "real.md"
    assert main(["bench", "--video", str(clips), "--methods", "pintrack", "--jitter", "1", "--out", str(out)]) == 0
    rows = [line.split(" | ") for line in out.read_text().splitlines() if line.startswith("| video.mkv")]
    assert [r[0] for r in rows] == ["| video.mkv", "| video.mkv, jitter 1"]
    assert all(float(r[4]) < 0.2 for r in rows)  # tracked near the truth from both starts [SW]


@pytest.mark.parametrize("wrapped", [False, True])
def test_a_ctrl_c_inside_compiled_code_keeps_the_frames_before_it(sequence, tmp_path, monkeypatch, capsys, wrapped):
    """A Ctrl-C at frame 4 keeps frames 0-3 and exits 130, whether it arrives as a KeyboardInterrupt or, as
    numba raises it when interrupted loading a cached function, as a SystemError caused by one; a SystemError
    of any other cause is not taken for an interrupt."""
    from pintrack.cli import _from_interrupt
    from pintrack.tracker import Tracker

    real_step = Tracker.step

    def step(self, frame):
        if self._index == 3:
            if not wrapped:
                raise KeyboardInterrupt
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt as exc:
                raise SystemError("returned a result with an exception set") from exc
        return real_step(self, frame)

    monkeypatch.setattr(Tracker, "step", step)
    out = tmp_path / "o.npz"
    assert main(["track", str(sequence / "video.mkv"), "--init", str(sequence / "init.json"), "--out", str(out),
                 "--quiet"]) == 130
    assert "interrupted: wrote the 4 frames" in capsys.readouterr().err
    res = read_result(out)
    assert len(res["q"]) == 4 and bool(res["partial"])
    assert not _from_interrupt(SystemError("another failure"))
