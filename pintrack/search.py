"""Search of one chain's (limb's) angles by the appearance of its parts: the reach beyond the pyramid.

The photometric solve follows a limb a few pixels a frame from where it was. A limb that has slipped off its
pixels (a fast swing, a part seen end-on) is not brought back by the solve, which is drawn to whatever its
slipped pixels now lie on. This module samples the chain's angles widely instead, and scores each sample
by how well the first-frame appearance model of the chain's parts correlates with the frame where the
sample puts them; the best samples are sampled around again, more narrowly. The winner is only a start:
the tracker solves from it and keeps it if its photometric cost is lower (``Tracker._restart``).

Each sample's joint frames are composed directly rather than by a Pinocchio forward-kinematics call per
sample: the chain's joints are revolutes in series, so a sample's placement of joint ``j`` is
``parent @ M_1 @ Rot(a_1, q_1) @ ... @ M_j @ Rot(a_j, q_j)``, with ``M`` Pinocchio's joint placements and ``a``
the joints' axes (:meth:`ChainKinematics.frames`; the scores compose them in compiled code,
:mod:`pintrack.kernels`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pintrack.body import Body, Chain, _joint_axes
from pintrack.camera import Camera
from pintrack.image import Level
from pintrack.kernels import appearance_ncc, coverage_sums, distinct_best
from pintrack.lighting import shading


@dataclass(frozen=True)
class ChainKinematics:
    """What the samples' joint frames are composed from, for one chain.

    Attributes:
        joints: (J,) int Pinocchio joint ids of the chain, parent first.
        parent: Pinocchio id of the joint the chain hangs from.
        placements: (J, 4, 4) float64 each joint's placement in its parent joint's frame [m].
        axes: (J, 3) float64 each joint's unit axis in its own frame.
        lower: (J,) float64 lower limits [rad].
        upper: (J,) float64 upper limits [rad].
    """

    joints: NDArray[np.intp]
    parent: int
    placements: NDArray[np.float64]
    axes: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]

    @classmethod
    def of(cls, body: Body, chain: Chain) -> ChainKinematics:
        """The kinematics of ``chain`` of ``body``."""
        model = body.model
        by_q = {int(model.idx_qs[j]): j for j in range(2, model.njoints)}
        joints = np.array([by_q[i] for i in chain.q_index], dtype=np.intp)
        axes = _joint_axes(model)
        idx = np.array(chain.q_index) - 7
        return cls(
            joints=joints,
            parent=int(model.parents[int(joints[0])]),
            placements=np.array([model.jointPlacements[int(j)].homogeneous for j in joints]),
            axes=np.array([axes[int(j)] for j in joints]),
            lower=body.lower[idx].copy(),
            upper=body.upper[idx].copy(),
        )

    def frames(self, parent: NDArray[np.float64], angles: NDArray[np.float64]) -> NDArray[np.float64]:
        """Camera-frame placements of the chain's joints for many samples of its angles.

        Args:
            parent: (4, 4) float64 camera-frame placement of the parent joint [m].
            angles: (H, J) float64 the samples' angles [rad].

        Returns:
            (H, J, 4, 4) float64 each sample's joint placements [m].
        """
        h, n = angles.shape
        out = np.empty((h, n, 4, 4))
        current = np.broadcast_to(parent, (h, 4, 4))
        for j in range(n):
            rot = np.zeros((h, 4, 4))
            rot[:, :3, :3] = _rodrigues(self.axes[j], angles[:, j])
            rot[:, 3, 3] = 1.0
            current = current @ self.placements[j] @ rot
            out[:, j] = current
        return out


def _rodrigues(axis: NDArray[np.float64], angle: NDArray[np.float64]) -> NDArray[np.float64]:
    """(H, 3, 3) rotations by ``angle`` (H,) [rad] about the unit ``axis`` (3,)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


@dataclass(frozen=True)
class PartModel:
    """The first-frame appearance of a chain's parts at one pyramid level.

    Attributes:
        joint: (N,) int index into the chain's joints of the joint carrying each point.
        part: (N,) int the part of each point, numbered 0..K-1 within the chain.
        local: (N, 3) float64 points in their joint's frame [m].
        normal: (N, 3) float64 unit surface normals in their joint's frame.
        value: (N,) float64 the first frame's brightness [grey].
        normal_then: (N, 3) float64 the points' unit normals in the first frame (camera frame).
        weight: (N,) float64 each point's weight.
    """

    joint: NDArray[np.intp]
    part: NDArray[np.intp]
    local: NDArray[np.float64]
    normal: NDArray[np.float64]
    value: NDArray[np.float64]
    normal_then: NDArray[np.float64]
    weight: NDArray[np.float64]


def _placed(kin: ChainKinematics, model: PartModel, parent: NDArray[np.float64],
            angles: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The model's points and normals in the camera frame for each of ``angles`` (H, J).

    Returns:
        points: (H, 3, N) float64 [m]; normals: (H, 3, N) float64 unit vectors.
    """
    frames = kin.frames(parent, angles)
    h, n = len(angles), len(model.local)
    pts = np.empty((h, 3, n))
    normal = np.empty((h, 3, n))
    for j in np.unique(model.joint):
        sel = np.flatnonzero(model.joint == j)
        # (H, 3, 3) @ (3, n): numpy's matmul, many times faster here than an einsum over both
        pts[:, :, sel] = frames[:, j, :3, :3] @ model.local[sel].T + frames[:, j, :3, 3:]
        normal[:, :, sel] = frames[:, j, :3, :3] @ model.normal[sel].T
    return pts, normal


def seen_share(kin: ChainKinematics, model: PartModel, parent: NDArray[np.float64], angles: NDArray[np.float64],
               cam: Camera, min_facing: float) -> NDArray[np.float64]:
    """How much of the chain's first-frame model each sample of its angles shows: what the search can judge by.

    The share of the model's weight at points that face the camera (``min_facing``, the cosine) and fall
    inside the frame. A limb turned so that the first frame's side of it faces away (a body seen from the
    side that was seen from the front) shows little of its model: at its true angles it then scores near
    0 however well it is placed, and the search can only find some other pose that turns the modelled
    side back into view.

    Args:
        kin: the chain's kinematics.
        model: its parts' first-frame appearance.
        parent: (4, 4) float64 camera-frame placement of the joint the chain hangs from [m].
        angles: (H, J) float64 samples of the chain's angles [rad].
        cam: the camera of the model's level.
        min_facing: points facing the camera less than this are not seen.

    Returns:
        (H,) float64 shares in [0, 1].
    """
    pts, normal = _placed(kin, model, parent, angles)
    xy = cam.project(np.moveaxis(pts, 1, 2)) - 0.5  # pixel centres at +0.5, inside as Level.sample has it
    inside = np.all((xy >= 0) & (xy <= np.array([cam.width - 1, cam.height - 1])), axis=-1)
    seen = model.weight * ((-normal[:, 2] > min_facing) & inside)
    return np.asarray(seen.sum(axis=1) / max(float(model.weight.sum()), 1e-9), dtype=np.float64)


def appearance_scores(kin: ChainKinematics, model: PartModel, parent: NDArray[np.float64],
                      angles: NDArray[np.float64], img: Level, cam: Camera, min_facing: float,
                      light: NDArray[np.float64]) -> NDArray[np.float64]:
    """How well each sample of the chain's angles puts its parts' first-frame appearance on the frame.

    Each part's score is the normalised cross-correlation of its model's brightness with the frame's at the
    points that face the camera (so a part's gain and offset do not count), the model relit for the way each
    point's normal has turned under ``light`` (:mod:`pintrack.lighting`), weighted by the share
    of the model's weight so seen: a sample that turns a part's modelled side away, or puts it outside the
    frame, scores less. The chain's score is the weight-averaged score of its parts.

    Args:
        kin: the chain's kinematics.
        model: its parts' first-frame appearance at the level of ``img``.
        parent: (4, 4) float64 camera-frame placement of the joint the chain hangs from [m].
        angles: (H, J) float64 samples of the chain's angles [rad].
        img: the frame at the model's level.
        cam: the camera of that level.
        min_facing: points facing the camera less than this (the cosine) are not seen.
        light: (3,) float64 the camera-frame light (:func:`pintrack.lighting.shading`; zero: none).

    Returns:
        (H,) float64 scores in [-1, 1].
    """
    return appearance_ncc(img.stack, parent, kin.placements, kin.axes, angles, model.joint, model.part, model.local,
                          model.normal, model.value, shading(model.normal_then, light), model.weight,
                          cam.scale_px_per_m, cam.centre, min_facing, light)


@dataclass(frozen=True)
class ChainShapes:
    """The ellipsoids of a chain's parts, in the frames of the joints that carry them.

    Attributes:
        joint: (K,) int index into the chain's joints of the joint carrying each part.
        centre: (K, 3) float64 ellipsoid centres in their joint's frame [m].
        rotation: (K, 3, 3) float64 ellipsoid axes (columns) in their joint's frame.
        semi_axes: (K, 3) float64 semi-axes [m].
    """

    joint: NDArray[np.intp]
    centre: NDArray[np.float64]
    rotation: NDArray[np.float64]
    semi_axes: NDArray[np.float64]

    @classmethod
    def of(cls, body: Body, chain: Chain, kin: ChainKinematics) -> ChainShapes:
        """The shapes of ``chain``'s parts of ``body``, numbered as ``kin``'s joints."""
        joint_of = {int(j): i for i, j in enumerate(kin.joints)}
        parts = [body.parts[k] for k in sorted(chain.parts)]
        return cls(np.array([joint_of[p.joint_id] for p in parts], dtype=np.intp), np.array([p.centre for p in parts]),
                   np.array([p.rotation for p in parts]), np.array([p.semi_axes for p in parts]))


@dataclass(frozen=True)
class Coverage:
    """What the search weighs against the frame's foreground besides the parts' appearance.

    Attributes:
        shapes: the chain's parts' ellipsoids.
        evidence: (H, W) float32 evidence in [-1, 1] that each pixel is foreground
            (:meth:`pintrack.background.BackgroundMosaic.foreground`), zeroed where the rest of the body
            stands (the chain may lie there or not, the foreground says nothing about which).
        weight: the weight of the coverage score beside the appearance score.
    """

    shapes: ChainShapes
    evidence: NDArray[np.float32]
    weight: float


# points spread evenly over the unit disc (a sunflower), each standing for an equal share of its area
_DISC_N = 24
_DISC = np.sqrt((np.arange(_DISC_N) + 0.5) / _DISC_N)[:, None] * np.stack(
    [np.cos(np.arange(_DISC_N) * 2.39996), np.sin(np.arange(_DISC_N) * 2.39996)], axis=1)


def coverage_scores(kin: ChainKinematics, coverage: Coverage, parent: NDArray[np.float64],
                    angles: NDArray[np.float64], cam: Camera, upto: int | None = None) -> NDArray[np.float64]:
    """How much foreground each sample of the chain's angles covers with its parts' silhouettes.

    Each part's silhouette (the ellipse its ellipsoid projects to) is sampled at points spread evenly over
    it; their mean evidence times the ellipse's area is its score [px]. The chain's score is the sum over
    its parts divided by their largest possible area, so it lies in [-1, 1]: a limb placed on foreground
    no other part claims scores up to 1, one on background down to -1, one on the torso 0. Overlaps of
    the chain's own parts count twice, which favours a folded limb. Counted once, the truth outscored the
    search's picks on 131_01's lost arms, but the held-out renderings tracked worse, alone and with more
    weight on coverage in the search (BENCHMARKS.md, "131_01's worst frames: surface no model holds").

    Args:
        kin: the chain's kinematics.
        coverage: the chain's shapes and the frame's evidence.
        parent: (4, 4) float64 camera-frame placement of the joint the chain hangs from [m].
        angles: (H, J) float64 samples of the chain's angles [rad].
        cam: the camera of the evidence's level.
        upto: only the parts carried by the chain's joints up to this index (None: all).

    Returns:
        (H,) float64 scores in [-1, 1].
    """
    sh = coverage.shapes
    sel = np.flatnonzero(sh.joint <= (upto if upto is not None else len(kin.joints)))
    s = cam.scale_px_per_m
    covered = coverage_sums(coverage.evidence, parent, kin.placements, kin.axes, angles, sh.joint[sel], sh.centre[sel],
                            sh.rotation[sel], sh.semi_axes[sel], s, cam.centre, _DISC)
    largest = np.pi * s**2 * np.sort(sh.semi_axes[sel] ** 2, axis=1)[:, 1:].prod(axis=1) ** 0.5  # face-on [px^2]
    return np.asarray(covered / max(float(largest.sum()), 1e-9), dtype=np.float64)


def elbow_held(kin: ChainKinematics, carriers: NDArray[np.intp], parent: NDArray[np.float64],
               angles: NDArray[np.float64]) -> NDArray[np.bool_]:
    """The joints that move a chain's elbow at ``angles``: those the search from the elbow holds.

    The elbow is the joint after the one carrying the chain's first part (the upper arm). Of the joints up to
    that one, those whose axis passes through the elbow only roll the upper arm about it (the shoulder's
    rotation, in the default body): they are left free.

    Args:
        kin: the chain's kinematics.
        carriers: (S,) int sorted indices of the chain's joints carrying its parts (one a search stage).
        parent: (4, 4) float64 camera-frame placement of the joint the chain hangs from [m].
        angles: (J,) float64 the chain's angles [rad].

    Returns:
        (J,) bool True for the joints to hold; none for a chain of one stage.
    """
    held = np.zeros(len(kin.joints), dtype=bool)
    if len(carriers) < 2:
        return held
    frames = kin.frames(parent, np.asarray(angles, dtype=np.float64)[None])[0]
    elbow = frames[int(carriers[0]) + 1, :3, 3]
    for j in range(int(carriers[0]) + 1):
        axis = frames[j, :3, :3] @ kin.axes[j]
        held[j] = np.linalg.norm(np.cross(axis, elbow - frames[j, :3, 3])) > 1e-6
    return held


def _subset(model: PartModel, keep: NDArray[np.bool_]) -> PartModel:
    """The points ``keep`` (N,) of ``model``, their parts renumbered 0..K-1."""
    part = model.part[keep]
    return PartModel(model.joint[keep], np.unique(part, return_inverse=True)[1].astype(np.intp), model.local[keep],
                     model.normal[keep], model.value[keep], model.normal_then[keep], model.weight[keep])


def _distinct(pool: NDArray[np.float64], scores: NDArray[np.float64], joints: NDArray[np.bool_], apart: float,
              keep: int) -> NDArray[np.intp]:
    """Indices of the ``keep`` best of ``pool`` (H, J) whose ``joints`` differ by more than ``apart`` [rad].

    The best samples of a round tend to crowd one optimum; a limb's appearance has others nearly as good (a
    forearm's pronation trading against the elbow's bend), so each seeds the next round only if it is
    not a near copy of a better one.
    """
    return distinct_best(pool, np.argsort(-scores), joints, apart, keep)


def search_angles(kin: ChainKinematics, model: PartModel, parent: NDArray[np.float64],
                  centres: NDArray[np.float64], img: Level, cam: Camera, min_facing: float,
                  light: NDArray[np.float64], rng: np.random.Generator, samples: int = 100,
                  rounds: tuple[float, ...] = (0.5, 0.2, 0.08), keep: int = 6,
                  coverage: Coverage | None = None,
                  colour: tuple[Coverage, ...] = (), held: NDArray[np.bool_] | None = None,
                  first_stage: int = 0) -> tuple[NDArray[np.float64], float]:
    """The chain's angles whose parts' appearance best fits the frame, searched part by part, coarse to fine.

    A chain's parts hang from it one after another (upper arm, forearm, hand), and a part's place depends
    only on the joints up to the one carrying it. So the search goes by stages, one per carrying joint from
    the chain's start: each stage samples the joints new to it widely and the ones before narrowly, and
    scores only the parts carried so far (a three-angle search per stage rather than one over all seven,
    which a few thousand samples cover far too thinly). Within a stage, the first round draws ``samples``
    about each of the best ``keep`` so far (at the first stage, about each of ``centres``: the last solution,
    remembered angles) with a spread of ``rounds[0]`` [rad], and as many again uniformly within the new
    joints' limits; each later round draws about the best so far with the next, narrower spread. Every
    sample is clipped to the limits, and the centres are scored too.

    Args:
        kin: the chain's kinematics.
        model: its parts' first-frame appearance at the level of ``img``.
        parent: (4, 4) float64 camera-frame placement of the joint the chain hangs from [m].
        centres: (C, J) float64 angles to search about [rad].
        img: the frame at the model's level.
        cam: the camera of that level.
        min_facing: points facing the camera less than this (the cosine) are not seen.
        light: (3,) float64 the camera-frame light (:func:`pintrack.lighting.shading`; zero: none).
        rng: the random generator (seeded by the caller: results are reproducible).
        samples: samples per seed and round.
        rounds: the spread of each round [rad].
        keep: how many of the best seed the next round.
        coverage: if given, each sample's score adds its :func:`coverage_scores` times ``coverage.weight``
            (of the parts carried so far).
        colour: each sample's score adds each of these :func:`coverage_scores` times its weight, at every
            stage (one a part, of its colour's evidence, :mod:`pintrack.colour`): a hand's colour says where
            the forearm carrying it goes before the hand's own stage.
        held: (J,) bool joints kept exactly at the first centre's angles (None: none).
        first_stage: the stages before this one are not scored: their joints not ``held`` are searched
            widely at this one (an arm's search from its elbow: the upper arm's swing held, its roll
            searched with the elbow's bend, at the forearm's stage).

    Returns:
        (J,) float64 the best angles [rad] and their score over all the chain's parts.
    """
    lo, hi = kin.lower, kin.upper
    n = len(lo)
    pool = np.asarray(centres, dtype=np.float64).reshape(-1, n)
    fixed = np.zeros(n, dtype=bool) if held is None else np.asarray(held, dtype=bool)
    if fixed.any():
        lo, hi = np.where(fixed, pool[0], lo), np.where(fixed, pool[0], hi)
        pool = np.clip(pool, lo, hi)
    first = 0
    stages = np.unique(model.joint)
    for stage, carrier in enumerate(stages):
        if stage < min(first_stage, len(stages) - 1):
            continue
        sub = _subset(model, model.joint <= carrier)
        new = np.zeros(n, dtype=bool)
        new[first:carrier + 1] = True
        new &= ~fixed
        def score(angles: NDArray[np.float64], sub: PartModel = sub, upto: int = int(carrier)) -> NDArray[np.float64]:
            out = appearance_scores(kin, sub, parent, angles, img, cam, min_facing, light)
            if coverage is not None and coverage.weight:
                out = out + coverage.weight * coverage_scores(kin, coverage, parent, angles, cam, upto)
            for cov in colour:
                out = out + cov.weight * coverage_scores(kin, cov, parent, angles, cam)
            return out

        scores = score(pool)
        for r, spread in enumerate(rounds):
            top = _distinct(pool, scores, new, 0.5 * spread, keep)
            best = pool[top]
            # the joints before this stage refined, the new ones searched
            sigma = np.where(new, spread, 0.25 * spread)
            drawn = [c + sigma * rng.standard_normal((samples, n)) for c in best]
            if r == 0:
                uniform = np.repeat(best, samples, axis=0)
                span = np.minimum(hi - lo, 2 * np.pi)
                uniform[:, new] = (lo + span * rng.random((len(uniform), n)))[:, new]
                drawn.append(uniform)
            batch = np.clip(np.concatenate(drawn), lo, hi)
            pool = np.concatenate([best, batch])
            scores = np.concatenate([scores[top], score(batch)])
        first = carrier + 1
    k = int(np.argmax(scores))
    return pool[k], float(scores[k])
