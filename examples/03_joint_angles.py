"""03: joint angles for biomechanics: each anatomical angle tracked against ground truth, and a CSV of them.

Renders the procedural Tai Chi-like performer, tracks it, and prints for every revolute of the default body
the range the truth covers and the tracker's median and worst absolute error [deg]. The angles are the
URDF's own (flexion, abduction, rotation, ...), whatever the tracker's internal re-parametrisation. Writes
``joint_angles.csv`` (one row per frame, angles in degrees, as ``pintrack export --format csv`` does) in the
current folder. The rolls about a limb's own long axis (hip and shoulder rotation, elbow pronation) move the
image least, so expect their errors to be the largest.
"""

from pathlib import Path

import numpy as np

from pintrack import Body, Pose, Tracker, result_arrays
from pintrack.export import to_csv
from pintrack.synth.motion import taichi_motion
from pintrack.synth.render import RenderOptions
from pintrack.synth.sequence import frames


def main(n_frames: int = 30, out: str = "joint_angles.csv") -> None:
    """Track ``n_frames`` of the procedural motion, print the per-joint angle errors and write ``out``."""
    body = Body.from_urdf()
    motion = taichi_motion(body, n_frames)
    tracker = Tracker(body, Pose(motion.q[0], float(motion.scale[0])))
    tracked = result_arrays(list(tracker.track(frames(body, motion, RenderOptions()))))
    q = tracked["q"]  # (T, nq): root position [m], quaternion xyzw, angles [rad]
    angles_deg = np.degrees(q[:, 7:])
    truth_deg = np.degrees(motion.q[:, 7:])
    error_deg = np.abs(angles_deg - truth_deg)
    print(f"{'joint':26s} {'truth range':>13s} {'median err':>10s} {'worst err':>9s}  [deg]")
    for j, name in enumerate(body.joint_names):
        lo, hi = truth_deg[:, j].min(), truth_deg[:, j].max()
        print(f"{name:26s} {lo:6.1f}..{hi:5.1f} {np.median(error_deg[:, j]):10.2f} {error_deg[:, j].max():9.2f}")
    Path(out).write_text(to_csv(body, tracked, fps=30.0))
    print(f"wrote {out}: {len(q)} frames, {len(body.joint_names)} angles")


if __name__ == "__main__":
    main()
