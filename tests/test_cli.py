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
