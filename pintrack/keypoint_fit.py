"""The initial pose from 2D keypoints: scaled-orthographic inverse kinematics on Pinocchio.

The unknowns are the scale s, the root's image position, its rotation and every joint angle. Each keypoint
with a map entry and enough visibility gives two residuals, s * (R_k p_k + t_k)_xy + c - u_k [px], weighted
by its visibility. What one view cannot settle is settled by priors, as residuals in the same pixel units:

- a joint-angle prior pulls every angle towards the body's neutral pose (arms hanging, legs straight), so a
  chain without keypoints (legs below the picture) stays neutral and an elbow that could bend towards or away
  from the camera bends the way a relaxed arm does (the other way usually needs a joint at its limit);
- a torso prior pulls the root towards facing the camera upright, which settles turning (yaw) against
  shoulder width when the hips are out of view.

The fit starts from a few arm postures and keeps the one with the least cost, since depth ambiguities give
local minima a single start can fall into.

With ``proportions``, the fit also scales the body to the person: a factor per axis of every joint
group's offset from its parent (shoulder width and height, hip width, upper-arm, forearm, thigh lengths)
and of every offset of a keypoint's fixed link (the head on the neck), tied between left and right, held
near 1 by a prior and within [0.7, 1.4]. :func:`write_proportions` writes the adapted URDF.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.optimize import least_squares

from pintrack.body import Body
from pintrack.camera import FACING_CAMERA
from pintrack.errors import KeypointError
from pintrack.keypoints import KeypointMap, Keypoints
from pintrack.pose import Pose, matrix_to_quat_xyzw
from pintrack.reparam import rotation_vector_matrix


@dataclass(frozen=True)
class FitOptions:
    """Weights of the keypoint fit.

    Attributes:
        min_visibility: keypoints below this confidence are not used.
        joint_prior_px_per_rad: weight of the pull of each joint angle towards neutral [px/rad].
        torso_prior_px_per_rad: weight of the pull of the root towards facing the camera upright [px/rad].
        depth_m: the root's depth q[2], which the image never shows [m].
        proportions: also fit the body's segment lengths to the person.
        proportion_prior_px: weight of the pull of each log length factor towards 0 [px per unit].
    """

    min_visibility: float = 0.5
    joint_prior_px_per_rad: float = 8.0
    torso_prior_px_per_rad: float = 20.0
    depth_m: float = 0.0
    proportions: bool = False
    proportion_prior_px: float = 40.0


@dataclass(frozen=True)
class KeypointFit:
    """The fitted pose and how well it reproduces the keypoints.

    Attributes:
        pose: the fitted pose.
        names: (M,) the keypoints used.
        residual_px: (M, 2) float64 projected minus detected position of each [px].
        rms_px: root mean square over the used keypoints of the 2D error [px].
        offsets: with proportions, every scaled offset: (kind "joint" or "frame", Pinocchio index, axis,
            factor); empty otherwise.
    """

    pose: Pose
    names: tuple[str, ...]
    residual_px: NDArray[np.float64]
    rms_px: float
    offsets: tuple[tuple[str, int, int, float], ...] = ()


_SIDE = re.compile(r"left|right", re.IGNORECASE)


def _offsets(body: Body, kmap: KeypointMap) -> tuple[list[tuple[str, int, int]], list[int]]:
    """The scalable offsets (kind, index, axis) and, for each, its parameter (mirror pairs share one)."""
    model = body.model
    found: list[tuple[str, int, int, str]] = []
    for g in body.groups:
        j = g.joint_ids[0]
        t = model.jointPlacements[j].translation
        found += [("joint", j, a, _SIDE.sub("side", g.name)) for a in range(3) if abs(t[a]) > 1e-6]
    for link in dict.fromkeys(kmap.links):
        frame = model.frames[model.getFrameId(link)]
        if model.frames[frame.parentFrame].type == pin.FrameType.FIXED_JOINT:  # a rigid link (the head)
            t = frame.placement.translation
            found += [("frame", model.getFrameId(link), a, _SIDE.sub("side", link)) for a in range(3)
                      if abs(t[a]) > 1e-6]
    keys: dict[tuple[str, int], int] = {}
    params = [keys.setdefault((k, a), len(keys)) for _, _, a, k in found]
    return [(kind, i, a) for kind, i, a, _ in found], params


class _Problem:
    """The residual function of one fit (root rotation as a rotation vector about the facing-camera pose)."""

    def __init__(self, body: Body, kmap: KeypointMap, keypoints: Keypoints, width: int, height: int,
                 options: FitOptions) -> None:
        self.body, self.options = body, options
        self.model = pin.Model(body.model)  # a copy: proportions change it, the shared body never
        self.data = self.model.createData()
        self.offsets, self.offset_param = _offsets(body, kmap) if options.proportions else ([], [])
        self.n_factors = max(self.offset_param, default=-1) + 1
        self.base = [self._translation(kind, i)[a] for kind, i, a in self.offsets]
        self.centre = np.array([width / 2.0, height / 2.0])
        frames, points, targets, weights, names = [], [], [], [], []
        for name, link, point in zip(kmap.names, kmap.links, kmap.points, strict=True):
            if name not in keypoints.names:
                continue
            px, vis = keypoints.get(name)
            inside = 0 <= px[0] <= width and 0 <= px[1] <= height
            if vis < options.min_visibility or not inside:
                continue
            frames.append(self.model.getFrameId(link))
            points.append(point)
            targets.append(px)
            weights.append(vis)
            names.append(name)
        self.frames, self.names = frames, tuple(names)
        self.points = np.array(points).reshape(-1, 3)
        self.targets = np.array(targets).reshape(-1, 2)
        self.sqrt_w = np.sqrt(np.array(weights))
        self.neutral = body.neutral()[7:]

    def _translation(self, kind: str, i: int) -> NDArray[np.float64]:
        place = self.model.jointPlacements[i] if kind == "joint" else self.model.frames[i].placement
        return np.asarray(place.translation, dtype=np.float64).copy()

    def set_factors(self, logf: NDArray[np.float64]) -> None:
        for (kind, i, a), k, base in zip(self.offsets, self.offset_param, self.base, strict=True):
            if kind == "joint":
                place = self.model.jointPlacements[i]
                t = np.array(place.translation)
                t[a] = base * np.exp(logf[k])
                self.model.jointPlacements[i] = pin.SE3(place.rotation, t)
            else:
                frame = self.model.frames[i]
                t = np.array(frame.placement.translation)
                t[a] = base * np.exp(logf[k])
                frame.placement = pin.SE3(frame.placement.rotation, t)
                self.model.frames[i] = frame

    def q_of(self, x: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
        s = float(np.exp(x[0]))
        q = np.empty(self.body.nq)
        q[0:2] = (x[1:3] - self.centre) / s
        q[2] = self.options.depth_m
        q[3:7] = matrix_to_quat_xyzw(FACING_CAMERA @ rotation_vector_matrix(x[3:6]))
        q[7:] = x[6 : 6 + self.body.nq - 7]
        return q, s

    def project(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        q, s = self.q_of(x)
        if self.n_factors:
            self.set_factors(x[len(x) - self.n_factors :])
        pin.framesForwardKinematics(self.model, self.data, q)
        world = np.array([self.data.oMf[f].act(p) for f, p in zip(self.frames, self.points, strict=True)])
        return s * world.reshape(-1, 3)[:, :2] + self.centre

    def residuals(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        image = ((self.project(x) - self.targets) * self.sqrt_w[:, None]).ravel()
        n = self.body.nq - 7
        joints = self.options.joint_prior_px_per_rad * (x[6 : 6 + n] - self.neutral)
        torso = self.options.torso_prior_px_per_rad * x[3:6]
        factors = self.options.proportion_prior_px * x[6 + n :]
        return np.concatenate([image, joints, torso, factors])


def _starts(body: Body, problem: _Problem) -> list[NDArray[np.float64]]:
    """Initial guesses: the neutral pose and arm postures (bent forward, raised) placed on the keypoints."""
    lo, hi = body.lower, body.upper
    span = problem.targets.max(0) - problem.targets.min(0) if len(problem.targets) > 1 else np.ones(2)
    centres, _ = body.part_poses(body.neutral())
    height_m = np.ptp(centres[:, 2]) + 1e-6
    base = np.concatenate([[np.log(max(span.max(), 1.0) / height_m)], problem.targets.mean(0), np.zeros(3),
                           problem.neutral])
    out = [base]
    for pattern, value in (("elbow_flexion", 1.6), ("shoulder_flexion", 1.2), ("shoulder_abduction", 1.4)):
        x = base.copy()
        for i, name in enumerate(body.joint_names):
            if pattern in name:
                x[6 + i] = np.clip(value, lo[i], hi[i])
        out.append(x)
    return out


def fit_keypoints(
    body: Body, kmap: KeypointMap, keypoints: Keypoints, width: int, height: int,
    options: FitOptions | None = None,
) -> KeypointFit:
    """Fit a body pose to one frame's 2D keypoints.

    Args:
        body: the body.
        kmap: where each keypoint sits on the body.
        keypoints: the detected keypoints of the frame.
        width: image width [px].
        height: image height [px].
        options: the fit's weights.

    Raises:
        KeypointError: fewer than three usable keypoints on the body.
    """
    options = options or FitOptions()
    problem = _Problem(body, kmap, keypoints, width, height, options)
    if len(problem.names) < 3:
        raise KeypointError(f"only {len(problem.names)} keypoints are visible and on the body "
                            f"({', '.join(problem.names) or 'none'}); a pose needs at least 3")
    n = body.nq - 7
    nf = problem.n_factors
    lower = np.concatenate([[-np.inf] * 6, body.lower, np.full(nf, np.log(0.7))])
    upper = np.concatenate([[np.inf] * 6, body.upper, np.full(nf, np.log(1.4))])
    best = None
    for x0 in _starts(body, problem):
        x0 = np.concatenate([x0, np.zeros(nf)])
        x0 = np.clip(x0, lower + 1e-9, upper - 1e-9)
        sol = least_squares(problem.residuals, x0, bounds=(lower, upper), x_scale="jac", max_nfev=400)
        if best is None or sol.cost < best.cost:
            best = sol
    assert best is not None and len(best.x) == n + 6 + nf
    q, s = problem.q_of(best.x)
    residual = problem.project(best.x) - problem.targets
    rms = float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))
    factors = np.exp(best.x[6 + n :])
    offsets = tuple((kind, i, a, float(factors[k]))
                    for (kind, i, a), k in zip(problem.offsets, problem.offset_param, strict=True))
    return KeypointFit(Pose(q=body.clip(q), scale_px_per_m=s), problem.names, residual, rms, offsets)


def write_proportions(body: Body, fit: KeypointFit, dst: str | Path, kmap_src: Path | None = None) -> Path:
    """Write the body's URDF with the fit's proportions (and its keypoint map beside it).

    Each scaled offset scales its URDF joint's origin; the geometry of the link it starts from stretches by
    the mean factor per axis of the offsets leaving that link (geometry with a rotated origin is kept).

    Args:
        body: the body the fit was made on.
        fit: a fit made with ``FitOptions(proportions=True)``.
        dst: the URDF to write.
        kmap_src: the keypoint map to copy beside it (default: the body's).

    Raises:
        KeypointError: the fit has no proportions.
    """
    from pintrack.keypoints import keypoint_map_path
    from pintrack.proportions import scale_links

    if not fit.offsets:
        raise KeypointError("the fit has no proportions: fit with FitOptions(proportions=True)")
    model = body.model
    joints: dict[str, list[float]] = {}
    links: dict[str, list[list[float]]] = {}
    for kind, i, a, f in fit.offsets:
        if kind == "joint":
            name, parent = model.names[i], model.frames[model.getFrameId(model.names[i])].parentFrame
            parent_link = _link_of_frame(model, parent)
        else:
            fixed = model.frames[model.frames[i].parentFrame]  # the URDF fixed joint's frame
            name, parent_link = str(fixed.name), _link_of_frame(model, fixed.parentFrame)
        joints.setdefault(name, [1.0, 1.0, 1.0])[a] = f
        links.setdefault(parent_link, [[], [], []])[a].append(f)
    link_factors = {k: [float(np.mean(v)) if v else 1.0 for v in axes] for k, axes in links.items()}
    out = scale_links(body.path, dst, joints, link_factors)
    src = kmap_src or keypoint_map_path(body)
    if src.is_file():
        out.with_suffix(".keypoints.json").write_text(src.read_text())
    return out


def _link_of_frame(model: pin.Model, frame_id: int) -> str:
    """The BODY frame (link) a frame belongs to: walks up through joint frames."""
    while model.frames[frame_id].type != pin.FrameType.BODY:
        frame_id = model.frames[frame_id].parentFrame
    return str(model.frames[frame_id].name)
