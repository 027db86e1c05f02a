"""04: motion for Blender: a tracked performance exported as BVH, and the file read back.

Tracks the procedural Tai Chi-like performer, writes the result file ``tracked.npz`` (as ``pintrack track``
does) and then ``tracked.bvh`` from it in the current folder, as ``pintrack export tracked.npz --format bvh``
does: one BVH joint per anatomical joint group, Y up and facing +Z,
ZXY Euler channels in degrees, which Blender's importer (File > Import > Motion Capture) reads. The file is
then parsed again: its hierarchy is printed, and the wrists it places (relative to its root, as an animator
sees them) are compared with the ground truth's [mm].
"""

from pathlib import Path

import numpy as np
import pinocchio as pin

from pintrack import Body, Pose, Tracker, read_result, result_arrays, write_result
from pintrack.export import CAMERA_TO_YUP, to_bvh
from pintrack.synth.bvh import read_bvh
from pintrack.synth.motion import taichi_motion
from pintrack.synth.render import RenderOptions
from pintrack.synth.sequence import frames


def main(n_frames: int = 20, out: str = "tracked.bvh") -> None:
    """Track ``n_frames`` of the procedural motion and write it to ``out`` as BVH."""
    body = Body.from_urdf()
    motion = taichi_motion(body, n_frames)
    results = Tracker(body, Pose(motion.q[0], float(motion.scale[0]))).track(frames(body, motion, RenderOptions()))
    write_result("tracked.npz", body, result_arrays(list(results), motion.fps))
    Path(out).write_text(to_bvh(body, read_result("tracked.npz"), fps=motion.fps))

    clip = read_bvh(out)
    n_channels = sum(len(c) for c in clip.channels)
    print(f"wrote {out}: {len(clip.names)} joints (End Sites included), {n_channels} channels, "
          f"{len(clip.motion)} frames at {1.0 / clip.frame_time:.0f} fps")
    for name, parent in zip(clip.names, clip.parents, strict=True):
        print(f"  {name:24s} <- {clip.names[parent] if parent >= 0 else '(root)'}")
    groups = {g.name: g for g in body.groups}
    data = body.model.createData()
    for name in ("left_wrist", "right_wrist"):
        error_mm = []
        for t in range(len(clip.motion)):
            _, pos = clip.global_transforms(t)  # (J, 3) joint positions in the file [m, Y up]
            in_file = pos[clip.index(name)] - pos[clip.index("root")]
            pin.forwardKinematics(body.model, data, motion.q[t])
            true_cam = data.oMi[groups[name].joint_ids[0]].translation - motion.q[t, :3]
            error_mm.append(1000.0 * np.linalg.norm(in_file - CAMERA_TO_YUP @ true_cam))
        print(f"{name} in the file against the truth, root-relative: median {np.median(error_mm):.1f} mm, "
              f"worst {np.max(error_mm):.1f} mm")


if __name__ == "__main__":
    main()
