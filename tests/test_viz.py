import shutil
import subprocess

import numpy as np
import pytest

from pintrack.camera import Camera
from pintrack.raster import rasterize
from pintrack.synth.motion import taichi_motion
from pintrack.viz.overlay import draw_pose, ellipse_outline
from pintrack.viz.plot import plot_angles
from pintrack.viz.preview import write_page


def test_outline_is_the_silhouette_of_each_part(body):
    m = taichi_motion(body, 1)
    cam = Camera(320, 240, float(m.scale[0]))
    centres, rots = body.part_poses(m.q[0])
    for k, part in enumerate(body.parts):
        ras = rasterize(cam, centres[k : k + 1], rots[k : k + 1], part.semi_axes[None])
        inside = ras.part_id == 0
        poly = ellipse_outline(cam, centres[k], rots[k], part.semi_axes)
        c = cam.project(centres[k])
        for f, expect in ((0.85, True), (1.15, False)):
            pts = c + f * (poly - c)
            cols = np.clip(np.floor(pts[:, 0]).astype(int), 0, 319)
            rows = np.clip(np.floor(pts[:, 1]).astype(int), 0, 239)
            assert np.mean(inside[rows, cols] == expect) > 0.9, (part.name, f)


def test_overlay_draws_on_the_frame_where_the_body_is(body):
    m = taichi_motion(body, 1)
    frame = np.zeros((240, 320, 3), np.uint8)
    drawn = draw_pose(frame, body, m.q[0], float(m.scale[0])).any(axis=2)
    cam = Camera(320, 240, float(m.scale[0]))
    uv = cam.project(body.part_poses(m.q[0])[0])
    assert drawn.sum() > 300 and not frame.any()
    for u, v in uv:  # a drawn pixel within 12 px of every part centre (its outline or the skeleton)
        r, c = int(v), int(u)
        assert drawn[max(r - 12, 0) : r + 12, max(c - 12, 0) : c + 12].any()


def test_plot_writes_a_png(body, tmp_path):
    m = taichi_motion(body, 30)
    out = plot_angles(tmp_path / "a.png", body, {"q": m.q, "scale": m.scale})
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20000


def _chromium():
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("no chromium on this machine (.ci/run installs Debian's chromium)")
    if subprocess.run(["unshare", "-n", "true"], capture_output=True).returncode != 0:
        pytest.skip("cannot turn the network off for the browser (unshare -n needs root)")
    return exe


def _screenshot(exe, page, out, ms, profile):
    cmd = ["unshare", "-n", exe, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
           "--enable-unsafe-swiftshader", f"--user-data-dir={profile}", "--no-first-run",
           "--disable-background-networking", "--window-size=480,360", f"--virtual-time-budget={ms}",
           f"--screenshot={out}", page.as_uri()]
    subprocess.run(cmd, capture_output=True, timeout=120, check=True)
    import cv2

    return cv2.imread(str(out)).astype(int)


def test_writing_the_preview_page_prints_no_server_address(body, tmp_path, capsys):
    """The page is a file: the address of the server meshcat starts to export it would be a dead link."""
    m = taichi_motion(body, 3)
    page = write_page(tmp_path / "p.html", body, m.q)
    assert page.stat().st_size > 10_000
    assert capsys.readouterr().out == ""


def test_preview_page_shows_the_body_and_plays_offline(body, tmp_path):
    exe = _chromium()
    m = taichi_motion(body, 90)
    page = write_page(tmp_path / "p.html", body, m.q)
    a = _screenshot(exe, page, tmp_path / "a.png", 500, tmp_path / "pa")
    b = _screenshot(exe, page, tmp_path / "b.png", 2500, tmp_path / "pb")
    bgr = a.reshape(-1, 3)
    red = np.sum((bgr[:, 2] > 150) & (bgr[:, 2] > bgr[:, 0] + 60) & (bgr[:, 2] > bgr[:, 1] + 60))
    blue_part = np.sum((bgr[:, 0] > 150) & (bgr[:, 1] < 140) & (bgr[:, 2] < 120))
    assert red > 200 and blue_part > 200  # the right (red) and left (blue) parts stand out
    assert np.abs(a - b).sum(axis=2).astype(bool).sum() > 500  # the motion plays
