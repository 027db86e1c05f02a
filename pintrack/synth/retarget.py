"""Retargeting a CMU-style BVH clip onto a body: segment directions matched by bounded inverse kinematics.

The clip's torso frame comes from its hips (left-right), its neck (up) and their cross product (forward);
every limb segment's direction in that frame (shoulder to elbow, elbow to wrist, wrist to fingers, hip to
knee, knee to ankle) is a target for the same segment of the body, which keeps its own proportions. The joint
angles solve a bounded least squares on Pinocchio's kinematics, frame by frame, warm-started.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter1d
from scipy.optimize import least_squares

from pintrack.body import Body
from pintrack.camera import FACING_CAMERA
from pintrack.errors import BodyError
from pintrack.pose import matrix_to_quat_xyzw
from pintrack.reparam import axis_angle_matrix
from pintrack.synth.bvh import Bvh
from pintrack.synth.motion import Motion, check_motion_timing

CMU_UNIT_M = 0.0564  # CMU BVH length unit [m]

# (body joint group starting the segment, body point ending it as (link, offset in link frame [m]),
#  BVH joint at the start, BVH joint at the end)
_SEGMENTS = [
    (f"{s}_{a}", (f"{s}_{b}", off), f"{S}{c}", f"{S}{d}")
    for s, S in (("left", "Left"), ("right", "Right"))
    for a, b, off, c, d in (
        ("shoulder", "forearm", (0, 0, 0), "Shoulder", "Elbow"),
        ("elbow", "hand", (0, 0, 0), "Elbow", "Wrist"),
        ("hip", "calf", (0, 0, 0), "Hip", "Knee"),
        ("knee", "calf", (0, 0, -0.43), "Knee", "Ankle"),
    )
] + [
    ("left_wrist", ("left_hand", (0, 0, -0.16)), "LeftWrist", "LFingers"),
    ("right_wrist", ("right_hand", (0, 0, -0.16)), "RightWrist", "RFingers"),
]


def _torso_frame(pos: NDArray[np.float64], bvh: Bvh) -> NDArray[np.float64]:
    left = pos[bvh.index("LeftHip")] - pos[bvh.index("RightHip")]
    up = pos[bvh.index("Neck")] - 0.5 * (pos[bvh.index("LeftHip")] + pos[bvh.index("RightHip")])
    up /= np.linalg.norm(up)
    left -= up * (left @ up)
    left /= np.linalg.norm(left)
    return np.column_stack([np.cross(left, up), left, up])  # columns: body x (forward), y (left), z (up)


def _clip_step(bvh: Bvh, fps: float, speed: float) -> int:
    """BVH frames per output frame at ``fps``, the clip played ``speed`` times faster."""
    return max(int(round(speed / (fps * bvh.frame_time))), 1)


def clip_length(bvh: Bvh, fps: float = 30.0, speed: float = 1.0) -> int:
    """How many frames :func:`retarget` can make of a clip at ``fps`` and ``speed`` (the T-pose left out)."""
    return len(range(1, bvh.motion.shape[0], _clip_step(bvh, fps, speed)))


def retarget(body: Body, bvh: Bvh, n_frames: int = 90, fps: float = 30.0, speed: float = 1.0,
             scale_px_per_m: float = 100.0, name: str = "bvh") -> Motion:
    """A camera-frame motion of ``body`` following a BVH clip (its first frame, a T-pose, is skipped).

    The camera looks at the performer's first heading turned by 20 degrees and pans to follow it (most of
    the horizontal travel is taken out); travel in depth shows as a change of scale.

    Raises:
        BodyError: the body lacks the default body's joint groups and links that retargeting uses, or the
            clip has fewer than ``n_frames`` frames at ``speed``.
        OptionError: ``n_frames`` is under 1, or ``fps`` or ``speed`` is not positive.
    """
    check_motion_timing(n_frames, fps, speed)
    groups = {g.name: g for g in body.groups}
    model, data = body.model, body.model.createData()
    segs = []
    for gname, (link, off), b0, b1 in _SEGMENTS:
        if gname not in groups or not model.existFrame(link):
            raise BodyError(f"retargeting needs joint group {gname!r} and link {link!r} (the default body's)")
        segs.append((groups[gname].joint_ids[0], model.getFrameId(link), np.array(off, float),
                     bvh.index(b0), bvh.index(b1)))
    step = _clip_step(bvh, fps, speed)
    frames = list(range(1, bvh.motion.shape[0], step))[:n_frames]
    if len(frames) < n_frames:
        raise BodyError(f"the BVH clip has {len(frames)} frames at this speed, {n_frames} asked")
    q = np.tile(body.neutral(), (len(frames), 1))
    rot0 = None
    # start slightly bent: the straight neutral pose is a stationary point of the direction residuals
    # (and sits on the elbow and knee bounds), where the solver stops at once
    prev = np.clip(body.neutral()[7:] + 0.1, body.lower, body.upper)
    hips = np.empty((len(frames), 3))
    torso = np.empty((len(frames), 3, 3))
    # CMU's short hand segments jitter (the wrist-to-fingers direction swings tens of degrees between
    # frames); a 25 ms Gaussian on the clip's joint positions keeps the performer's motion physical
    span = np.arange(1, min(frames[-1] + 4 * step, bvh.motion.shape[0]))
    positions = gaussian_filter1d(np.array([bvh.global_transforms(int(f))[1] for f in span]),
                                  sigma=0.025 / bvh.frame_time, axis=0, mode="nearest")
    for t, f in enumerate(frames):
        pos = positions[f - 1]
        r_torso = _torso_frame(pos, bvh)
        targets = []
        for *_, start, end in segs:
            d = r_torso.T @ (pos[end] - pos[start])
            targets.append(d / max(np.linalg.norm(d), 1e-9))
        tgt = np.array(targets)
        base = body.neutral()

        def resid(a: NDArray[np.float64], tgt: NDArray[np.float64] = tgt, base: NDArray[np.float64] = base,
                  prev: NDArray[np.float64] = prev) -> NDArray[np.float64]:
            qq = base.copy()
            qq[7:] = a
            pin.framesForwardKinematics(model, data, qq)
            out = []
            for k, (jid, fid, off, _, _) in enumerate(segs):
                d = data.oMf[fid].act(off) - data.oMi[jid].translation
                out.append(d / max(np.linalg.norm(d), 1e-9) - tgt[k])
            return np.concatenate(out + [0.05 * a, 0.3 * (a - prev)])

        lo, hi = body.lower, np.maximum(body.upper, body.lower + 1e-9)
        inner = np.minimum(1e-3, (hi - lo) / 4)
        sol = least_squares(resid, np.clip(prev, lo + inner, hi - inner), bounds=(lo, hi), xtol=1e-8, max_nfev=200)
        prev = sol.x
        q[t, 7:] = sol.x
        hips[t] = 0.5 * (pos[bvh.index("LeftHip")] + pos[bvh.index("RightHip")]) * CMU_UNIT_M
        torso[t] = r_torso
        if rot0 is None:
            fwd = r_torso[:, 0]
            heading = np.arctan2(fwd[0], fwd[2])  # BVH is Y up: heading about Y from +Z
            # camera-from-BVH rotation: BVH (x, y up, z) -> body-like (forward z, left x, up y) -> camera
            bvh_to_body = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
            rot0 = FACING_CAMERA @ axis_angle_matrix(np.array([0.0, 0.0, 1.0]), 0.35) @ bvh_to_body @ \
                axis_angle_matrix(np.array([0.0, 1.0, 0.0]), -heading)
    assert rot0 is not None
    cam_hips = hips @ rot0.T
    travel = cam_hips - cam_hips[0]
    pan = 0.85 * travel[:, 0]
    q[:, 0] = travel[:, 0] - pan
    q[:, 1] = 0.05 + travel[:, 1]
    q[:, 2] = 3.0
    for t in range(len(frames)):
        q[t, 3:7] = matrix_to_quat_xyzw(rot0 @ torso[t])
    scale = scale_px_per_m * 5.0 / np.maximum(5.0 + travel[:, 2], 1.0)
    return Motion(q=q, scale=scale, fps=fps, name=name)
