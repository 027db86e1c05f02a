"""05: your own body: a URDF of other proportions tracked, and its trajectory used with plain Pinocchio.

Writes ``my_body.urdf`` in the current folder (the default body with segments 10 % shorter and parts 20 %
thicker; any URDF of revolute, continuous and fixed joints will do, see ../shared/CONVENTIONS.md), renders the
procedural performer on it, and tracks it. The result's q is Pinocchio's configuration of that URDF with a
free-flyer root, in the camera frame: loaded with ``pin.buildModelFromUrdf`` alone (no pintrack), its forward
kinematics gives the tracked hands, compared here with the rendered truth [mm, root-relative], ready for a
retargeting or an inverse-kinematics step of your own.
"""

import numpy as np
import pinocchio as pin

from pintrack import Body, Pose, Tracker, default_body_path, result_arrays
from pintrack.metrics import frame_errors
from pintrack.proportions import scale_urdf
from pintrack.synth.motion import taichi_motion
from pintrack.synth.render import RenderOptions
from pintrack.synth.sequence import frames


def main(n_frames: int = 20, urdf: str = "my_body.urdf") -> None:
    """Write a body of other proportions to ``urdf``, then track ``n_frames`` of the procedural motion on it."""
    scale_urdf(default_body_path(), urdf, length=0.9, girth=1.2)
    body = Body.from_urdf(urdf)
    print(f"{urdf}: {len(body.parts)} parts, {body.model.nq - 7} revolutes in "
          f"{len(body.groups)} joint groups ({', '.join(g.name for g in body.groups if g.spherical)} spherical)")
    motion = taichi_motion(body, n_frames)
    tracker = Tracker(body, Pose(motion.q[0], float(motion.scale[0])))
    tracked = result_arrays(list(tracker.track(frames(body, motion, RenderOptions()))))
    q = tracked["q"]
    err = frame_errors(body, motion.q, motion.scale, q, tracked["scale"], (320, 240))
    print(f"2D error: median {np.median(err.px):.2f} px, worst {err.px.max():.2f} px")

    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())  # the contract's model, without pintrack
    data = model.createData()
    for link in ("left_hand", "right_hand"):
        frame = model.getFrameId(link)
        error_mm = []
        for q_est, q_true in zip(q, motion.q, strict=True):
            placed = []
            for config in (q_est, q_true):
                pin.framesForwardKinematics(model, data, config)
                placed.append(data.oMf[frame].translation - config[:3])
            error_mm.append(1000.0 * np.linalg.norm(placed[0] - placed[1]))
        print(f"{link} by Pinocchio from the tracked q against the truth: median {np.median(error_mm):.1f} mm, "
              f"worst {np.max(error_mm):.1f} mm")


if __name__ == "__main__":
    main()
