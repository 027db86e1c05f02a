"""01: render a short synthetic performer, track it, and print the accuracy against ground truth."""

import numpy as np

from pintrack import Body, Pose, Tracker, result_arrays
from pintrack.metrics import frame_errors
from pintrack.synth.motion import taichi_motion
from pintrack.synth.render import RenderOptions
from pintrack.synth.sequence import frames


def main(n_frames: int = 20) -> None:
    """Track ``n_frames`` of the procedural Tai Chi-like motion."""
    body = Body.from_urdf()
    motion = taichi_motion(body, n_frames)
    tracker = Tracker(body, Pose(motion.q[0], float(motion.scale[0])))
    tracked = result_arrays(list(tracker.track(frames(body, motion, RenderOptions()))))
    err = frame_errors(body, motion.q, motion.scale, tracked["q"], tracked["scale"], (320, 240))
    print(f"median 2D error {np.median(err.px):.2f} px, worst {err.px.max():.2f} px")


if __name__ == "__main__":
    main()
