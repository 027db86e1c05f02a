"""02: a real clip: fit the initial pose to its frame-0 landmarks, track it, write an overlay video.

Reads ../shared/data/video (the clips and their MediaPipe landmarks) beside this checkout, writes
``real_overlay.mp4`` (the body's outlines and skeleton on the frames, the landmarks as green rings) in the
current folder, and prints the elbow and wrist error against the landmarks in shoulder widths. It tracks
with the options of ``pintrack track --method flow``, the preset for real video.
"""

import sys
from itertools import islice
from pathlib import Path

import cv2
import numpy as np

from pintrack import Body, Tracker, TrackerOptions, VideoReader
from pintrack.keypoint_fit import fit_keypoints
from pintrack.keypoints import read_keypoint_map, read_keypoints
from pintrack.metrics import shoulder_width_errors
from pintrack.viz.overlay import VideoWriter, draw_pose

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "video"
NEEDS = DATA / "mediapipe_landmarks.json"
POINTS = ("left_elbow", "right_elbow", "left_wrist", "right_wrist")


def main(clip: str = "walk.mkv", n_frames: int | None = None) -> None:
    """Track ``n_frames`` (default: all) of ``clip`` and write real_overlay.mp4."""
    if not NEEDS.is_file():
        sys.exit(f"{NEEDS} is absent: this example needs ../shared/data/video beside the checkout")
    body = Body.from_urdf()
    kmap = read_keypoint_map(body)
    landmarks = read_keypoints(NEEDS, clip)
    video = VideoReader(DATA / clip)
    size = (video.width, video.height)
    fit = fit_keypoints(body, kmap, landmarks.frame(0), *size)
    print(f"initial pose from {len(fit.names)} landmarks: RMS {fit.rms_px:.2f} px")
    tracker = Tracker(body, fit.pose, TrackerOptions.flow())  # the preset for real video (README, `--method flow`)
    idx = [landmarks.names.index(p) for p in POINTS]
    tracked, detected, shoulders = [], [], []
    with VideoWriter("real_overlay.mp4", video.fps, size) as writer:
        for k, frame in enumerate(islice(video, n_frames)):
            res = tracker.step(frame)
            image = draw_pose(frame, body, res.q, res.scale_px_per_m)
            for u, v in landmarks.pixels[k, idx]:
                cv2.circle(image, (int(u), int(v)), 6, (0, 255, 0), 2)
            writer.write(image)
            tracked.append(kmap.project(body, res.q, res.scale_px_per_m, size, POINTS))
            detected.append(landmarks.pixels[k, idx])
            shoulders.append(landmarks.pixels[k, [landmarks.names.index("left_shoulder"),
                                                  landmarks.names.index("right_shoulder")]])
    sh = np.array(shoulders)
    err = shoulder_width_errors(np.array(tracked), np.array(detected), sh[:, 0], sh[:, 1])[1:]
    print(f"{len(tracked)} frames: elbow and wrist error {err.mean():.3f} shoulder widths, "
          f"{100 * np.mean(err <= 0.3):.0f} % within 0.3; overlay in real_overlay.mp4")


if __name__ == "__main__":
    main()
