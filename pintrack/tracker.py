"""The tracker: per frame, the robust coarse-to-fine Gauss-Newton solve of the global system s [A | B] theta = -It.

Each frame t is aligned to templates whose geometry is known: the body pixels of frame t-1 rasterised at the
pose tracked there (exact appearance, small motion) and, optionally, an appearance model of each part in
body coordinates taken from the first frame (no drift). A template pixel carries its part, its surface point
in that part's joint frame and its brightness; moved by the current estimate it lands somewhere in frame t,
whose brightness and gradient are sampled there (forward-additive Lucas-Kanade, i.e. iterated warping).
Every step solves the damped, robustly weighted normal equations of all rows of all parts at once.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field, replace
from functools import cache, cached_property
from typing import Any, NamedTuple

import cv2
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from threadpoolctl import ThreadpoolController

from pintrack.background import BackgroundMosaic, distance_outside
from pintrack.body import Body
from pintrack.camera import Camera
from pintrack.colour import ColourModel, chroma_bins
from pintrack.constraints import MotionModel, motion_model, normal_equations, pixel_flow
from pintrack.errors import InitError, NameNotFoundError, VideoError
from pintrack.flowfit import flow_step
from pintrack.image import Level, pyramid
from pintrack.kernels import Rows, outside_rows, photometric_residuals, relight_factors, robust_sums
from pintrack.lighting import light_from_shading, light_step, shading
from pintrack.options import DEFAULT_SWEEP_PARTS, TrackerOptions
from pintrack.pose import Pose, apply_step
from pintrack.raster import Raster, covered, interior_mask, rasterize
from pintrack.robust import CAUCHY_WIDTH, residual_scale
from pintrack.search import (
    ChainKinematics,
    ChainShapes,
    Coverage,
    PartModel,
    coverage_scores,
    elbow_held,
    search_angles,
    seen_share,
)


@dataclass(frozen=True)
class FrameResult:
    """The tracker's output for one frame.

    Attributes:
        index: frame number (0 is the initial pose as given).
        q: (nq,) float64 configuration in the URDF's joint angles.
        scale_px_per_m: projection scale [px/m].
        residual: RMS photometric residual of the final step at full resolution [grey levels].
        inlier_fraction: share of constraint pixels with robust weight above 0.5.
        n_pixels: number of constraint pixels at full resolution.
        confidence: how well the frame still matches the first-frame appearance model at the tracked pose: the
            normalised cross-correlation of model and frame per part (blind to shading's gain and offset),
            averaged over the visible parts by pixels, in [-1, 1] (1 without a model). The previous frame
            always matches itself; the first frame no longer does once a part has slipped off its texture.
        lost: the confidence is below ``TrackerOptions.lost_confidence``: the track is probably lost.
        part_confidence: (P,) float64 the same correlation per part (nan: fewer than 20 pixels seen). A
            lost hand or forearm shows here first, though not reliably enough to flag (on 240-frame runs,
            58 % of the part values under 0.2 belonged to parts over 15 px off).
    """

    index: int
    q: NDArray[np.float64]
    scale_px_per_m: float
    residual: float = 0.0
    inlier_fraction: float = 1.0
    n_pixels: int = 0
    confidence: float = 1.0
    lost: bool = False
    part_confidence: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))


_Stats = tuple[float, float, int]  # RMS residual [grey], inlier share, number of pixels
# a restart whose chain the coverage chose keeps it unless the rest of the body then costs this much more: the
# rest is the base's, re-solved, and differs from it by chance (0.84-1.003 times on the core issue's 131_01
# rendering), so a strict comparison would throw half the choices away on a coin toss
_COVERED_TOLERANCE = 1.01
# the background test's shares of a part's last-frame pixels (Tracker._background_share): below the first the
# part is on its own pixels (a chain all so is remembered, and a lost chain's part so keeps its last-frame
# pixels in the judgement of the search), above the second it has slipped (its chain is lost)
_SHARE_HELD, _SHARE_LOST = 0.2, 0.5
# the silhouette term (TrackerOptions.foreground_weight): its Cauchy scale and the farthest a pixel is seen to
# lie from the foreground, at full resolution [px] (halved per coarser level). A pixel farther than the cap has
# no gradient: the term steers a part back onto the performer it has begun to slide off, it does not find it
_OUTSIDE_SCALE_PX, _OUTSIDE_CAP_PX = 3.0, 12.0
_LIGHT_STEPS = 2  # Gauss-Newton steps of the light per frame (the gain and offset refitted before each)
# colour_judge's elbow tolerance, a share of the frame's width (19 px at 640): the solve from a pick from the
# elbow moves the elbow a little (12.6 px on sister's frame 25); the real clips track alike from 2.5 to 4 %
_JUDGE_ELBOW = 0.03
# the search's budget (TrackerOptions.search): model points a part, samples a seed and round, seeds kept. In
# the tracker, whose solve refines what the search finds, 60 / 60 / 4 did as well as 100 / all / 6 at a
# fifth of the cost (BENCHMARKS.md); on its own the larger budget finds a swung arm more often
_SEARCH_POINTS, _SEARCH_SAMPLES, _SEARCH_KEEP = 60, 60, 4


class _Linearisation(NamedTuple):
    """What the normal equations at an evaluated pose are made of (:meth:`Tracker._normal_equations`).

    Kept by the evaluation and used only if the solve steps from that pose: a step rejected, or the last
    of a level, never needs them, and they are a third of an evaluation's cost.
    """

    motion: MotionModel
    frames: _Frames  # the joint frames at the pose
    points: NDArray[np.float64]  # (N, 3) camera-frame template points [m]
    part: NDArray[np.intp]  # (N,) their parts
    gradient: NDArray[np.floating]  # (N, 2) image gradient at them [grey/px]
    weight: NDArray[np.float64]  # (N,) robust weight of each pixel
    residual: NDArray[np.float64]  # (N,) [grey; level px on the silhouette term's rows]
    evidence: NDArray[np.float64]  # (P,) robust weight summed per part
    level: int
    # the relit template's turn rates (pintrack.kernels.part_grams): (M, 3) joint-frame normals of the first M
    # rows, the joint frames, the light and (M,) factors -gain * value / S(n then) [grey]; or None
    relight: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None
    outside: Rows | None = None  # the silhouette term's rows (Tracker._outside_rows), summed after the pixels'


class _Evaluation(NamedTuple):
    """What :meth:`Tracker._evaluate` finds at one pose and level."""

    cost: float  # the robust photometric cost, with the silhouette term's (foreground_weight)
    stats: _Stats
    cam: Camera
    part_cost: NDArray[np.float64]  # (P,) the cost's share of each part
    key_sample: _KeySample | None  # the first-frame model's samples (None without that model)
    centres: NDArray[np.float64]  # (P, 3) camera-frame part centres at the pose [m]
    linearisation: _Linearisation


@dataclass
class _Template:
    """Template pixels at one level: part, joint-frame point, brightness, gradient, weight, surface normal.

    A level's templates (the previous frame and the first-frame model) are aligned as one, merged by
    :func:`_merged`: ``source`` tells them apart, and the photometric ``gain`` and ``bias`` (made by the
    merge; empty before) are per source and part, (S * P,) indexed by ``source * P + part``.
    """

    part: NDArray[np.intp]
    local: NDArray[np.float64]
    value: NDArray[np.float64]
    grad: NDArray[np.float64]
    weight: NDArray[np.float64]
    # (N, 3) unit surface normals in the joint frame, and in the camera frame when the template was taken
    # (empty or zero: never relit, see pintrack.lighting)
    normal: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    normal_cam: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    gain: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    bias: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    source: NDArray[np.intp] = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    group: NDArray[np.intp] = field(default_factory=lambda: np.zeros(0, dtype=np.intp))  # source * P + part

    @cached_property
    def n_sources(self) -> int:
        """Number of templates merged into this one (kept: asked at every evaluation)."""
        return int(self.source.max()) + 1 if len(self.source) else 1

    @cached_property
    def of_last_frame(self) -> NDArray[np.bool_]:
        """(N,) bool the pixels of source 0, the last frame's template (kept: asked at every evaluation)."""
        return np.asarray(self.source == 0)

    @cached_property
    def local_h(self) -> NDArray[np.float64]:
        """(N, 4) float64 the joint-frame points [m] with a fourth coordinate 1 (see :data:`_Frames`)."""
        return np.concatenate([self.local, np.ones((len(self.local), 1))], axis=1)


_KeySample = tuple[_Template, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
"""The first-frame model's pixels as last sampled: the merged template, the frame's brightness (N,) [grey], the
pixels' weights (N,) and the template brightness relit for the frame (N,) [grey] (all of the merged template)."""


def _or_zeros(normals: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """(n, 3) the normals given, or zeros (a template without them is never relit: its shading ratio is 1)."""
    return normals if len(normals) == n else np.zeros((n, 3))


def _merged(tpls: list[_Template], n_parts: int) -> _Template:
    """One template of several, its pixels grouped by part (each part's pixels in source order).

    Aligning the previous frame and the first-frame model as one template sums the same normal equations
    with one pass over the parts instead of one per template: the per-call overheads are most of the cost
    at these pixel counts.
    """
    source = np.concatenate([np.full(len(t.part), k, dtype=np.intp) for k, t in enumerate(tpls)])
    part = np.concatenate([t.part for t in tpls])
    order = np.argsort(part, kind="stable")
    n = len(tpls) * n_parts
    return _Template(
        part=part[order], local=np.concatenate([t.local for t in tpls])[order],
        value=np.concatenate([t.value for t in tpls])[order], grad=np.concatenate([t.grad for t in tpls])[order],
        weight=np.concatenate([t.weight for t in tpls])[order], gain=np.ones(n), bias=np.zeros(n),
        normal=np.concatenate([_or_zeros(t.normal, len(t.part)) for t in tpls])[order],
        normal_cam=np.concatenate([_or_zeros(t.normal_cam, len(t.part)) for t in tpls])[order],
        source=source[order], group=source[order] * n_parts + part[order],
    )


_Frames = NDArray[np.float64]
"""(P, 4, 3) each part's joint frame as a right factor of homogeneous points: ``[p, 1] @ F[k]`` is the
camera-frame point [m] of joint-frame point p of part k (rows 0-2 the transposed rotation, row 3 the origin)."""


@cache
def _threadpools() -> ThreadpoolController:
    """The thread pools of the native libraries loaded (numpy's BLAS among them), found once."""
    return ThreadpoolController()


def _blas_limit(threads: int) -> AbstractContextManager[object]:
    """A context that runs the BLAS on at most ``threads`` threads (0: as it is), and restores it after."""
    return _threadpools().limit(limits=threads, user_api="blas") if threads else nullcontext()


def _joint_frames(body: Body, data: pin.Data) -> _Frames:
    """The joint frames (:data:`_Frames`) of every part, as ``data`` holds them."""
    return _as_factors(body.part_frames(data))


def _as_factors(placements: NDArray[np.float64]) -> _Frames:
    """The joint frames (:data:`_Frames`) of the (P, 4, 4) placements of :meth:`Body.part_frames`."""
    return placements[:, :3, :].transpose(0, 2, 1)


def _by_part(part: NDArray[np.intp], rows: NDArray[np.float64], factors: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 3) each row (N, K) times its part's right factor (P, K, 3); ``part`` (N,) grouped (sorted).

    One product per part costs a fifth of a gather of every pixel's factor (numpy's element-wise loops over
    rows of 2 or 3 are slow).
    """
    out = np.empty((len(part), factors.shape[2]))
    bounds = np.searchsorted(part, np.arange(len(factors) + 1))
    for k in range(len(factors)):
        a, b = int(bounds[k]), int(bounds[k + 1])
        if b > a:
            np.matmul(rows[a:b], factors[k], out=out[a:b])
    return out


def _world_points(frames: _Frames, tpl: _Template) -> NDArray[np.float64]:
    """(N, 3) camera-frame points [m] of a template's joint-frame points."""
    part, local = tpl.part, tpl.local_h
    if len(part) > 64 and bool(np.all(part[1:] >= part[:-1])):
        # grouped by part (as templates are); the homogeneous point adds the origin in the same product
        return _by_part(part, local, frames)
    return np.asarray(np.einsum("nj,nji->ni", local, frames[part]))


def _world_normals(frames: _Frames, part: NDArray[np.intp], normal: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 3) camera-frame unit normals of joint-frame unit normals ``normal`` (N, 3), grouped by ``part`` (N,)."""
    return _by_part(part, normal, frames[:, :3])


def _part_moments(part: NDArray[np.intp], n: int, w: NDArray[np.float64], x: NDArray[np.float64],
                  y: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Per part (n,): weight sum, weighted means of x and y, variances of x and y, and their covariance."""
    sw = np.asarray(np.bincount(part, w, n), dtype=np.float64)
    sws = np.maximum(sw, 1e-9)
    mx = np.bincount(part, w * x, n) / sws
    my = np.bincount(part, w * y, n) / sws
    vx = np.bincount(part, w * x**2, n) / sws - mx**2
    vy = np.bincount(part, w * y**2, n) / sws - my**2
    cxy = np.bincount(part, w * x * y, n) / sws - mx * my
    return sw, mx, my, vx, vy, cxy


class Tracker:
    """Tracks a body through a stream of frames from a given initial pose.

    The body is shared and never mutated; the tracker keeps only the previous frame's pyramid, the last
    two poses (the restarts' velocity), the light and a background mosaic the size of a few frames, so
    memory does not grow with the number of frames.

    Attributes:
        shaded: whether the first frame shows shading, by the strength of the light fitted to it
            (``TrackerOptions.first_light`` and ``min_first_light``); True before the first frame and
            without that test.
    """

    def __init__(self, body: Body, pose: Pose, options: TrackerOptions | None = None) -> None:
        """Start a tracker.

        Args:
            body: the body to track.
            pose: the pose of the first frame (validated: finite, right length, positive scale).
            options: solver options (defaults: :class:`TrackerOptions`).

        Raises:
            InitError: the pose is malformed, or an option is out of its range (:meth:`TrackerOptions.validate`).
            NameNotFoundError: a restart, recall trigger or sweep part names nothing there is.
        """
        self.body = body
        self.options = options or TrackerOptions()
        self.options.validate()
        self._levels = self.options.levels
        q = np.asarray(pose.q, dtype=np.float64)
        if q.shape != (body.nq,):
            raise InitError(f"initial q has {q.size} values, the body needs {body.nq}")
        if not np.all(np.isfinite(q)) or not np.isfinite(pose.scale_px_per_m):
            raise InitError("initial q or scale has NaN or infinite values")
        if pose.scale_px_per_m <= 0:
            raise InitError(f"initial scale {pose.scale_px_per_m} must be positive [px/m]")
        if not np.any(q[3:7]):
            raise InitError("initial quaternion q[3:7] is zero")
        self.pose = Pose(q=body.clip(q), scale_px_per_m=float(pose.scale_px_per_m))
        self._data = body.model.createData()
        self._worker: ThreadPoolExecutor | None = None  # the scene thread (options.scene_thread), made on first use
        self._semi_axes = np.array([p.semi_axes for p in body.parts], dtype=np.float64)  # (P, 3) [m]
        self._prev: list[Level] | None = None
        self._prev2: list[Level] | None = None  # the pyramid before the last (the background test)
        self._bg_shift: NDArray[np.float64] | None = None  # (2,) the background's motion from it to the last [px]
        self._bg_share = np.zeros(len(body.parts))  # (P,) share of each part's last-frame pixels the background owns
        self._mosaic: BackgroundMosaic | None = None  # the background seen so far (search_coverage, foreground_weight)
        self._foreground: tuple[int, NDArray[np.float32]] | None = None  # a frame's index and its mosaic evidence
        self._outside: list[Level] | None = None  # this frame's distance to the foreground per level (_outside_levels)
        self._prev_pose: Pose | None = None  # the pose of the frame before the last
        self._last_confidence = 1.0
        self._keys: list[_Template] | None = None
        self._size: tuple[int, int] | None = None
        self._index = -1
        self._prev_grey: NDArray[np.uint8] | None = None
        self._dis: Any = None  # cv2.DISOpticalFlow, made on first use
        self._flow: NDArray[np.float32] | None = None  # this frame's DIS flow, once computed
        # the first-frame model's last samples: template, frame brightness, weights, relit brightness
        self._key_sample: _KeySample | None = None
        self._rng = np.random.default_rng(self.options.seed)
        self._memory: list[NDArray[np.float64] | None] = [None] * len(body.chains)  # see _recall
        self._kinematics: list[ChainKinematics] | None = None  # see _searched, made on first use
        self._shapes: list[ChainShapes] | None = None  # the chains' ellipsoids, for the search's coverage, likewise
        self._colour: ColourModel | None = None  # each part's first-frame chroma (colour_weight; None: grey video)
        self._bins: tuple[int, NDArray[np.intp] | None] | None = None  # this frame's chroma bins, once a frame
        self._frame: NDArray[np.generic] | None = None  # this frame as given, for its colour (with the model)
        self._part_models: dict[int, PartModel] = {}  # chain -> its first-frame model at full resolution
        self._search_frame = [-(10**9)] * len(body.chains)  # the frame each chain was last searched in
        self._lost_search_frame = [-(10**9)] * len(body.chains)  # ... and last searched in as lost
        marks = (self.options.sweep_parts,) if isinstance(self.options.sweep_parts, str) else self.options.sweep_parts
        # the parts sweep_parts names (the hands), and the chains carrying them
        self._sweep_parts = [k for k, p in enumerate(body.parts) if any(m.lower() in p.name.lower() for m in marks)]
        self._sweep_chains = [c for c, chain in enumerate(body.chains) if set(chain.parts) & set(self._sweep_parts)]
        if self.options.sweep_every and not self._sweep_chains and tuple(marks) != DEFAULT_SWEEP_PARTS:
            raise NameNotFoundError("sweep part", ", ".join(marks), [body.parts[k].name for c in body.chains
                                                                     for k in c.parts])
        self._light = np.zeros(3)  # (3,) the camera-frame light (pintrack.lighting) as the last frame ended
        # this frame's templates' shading when taken, by id of their normals (see _shading_then)
        self._shadings: dict[int, tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]] = {}
        # whether the first frame showed shading (options.first_light); taken as shaded without that test
        self.shaded = True
        ends = []
        for k, p in enumerate(body.parts):
            long = int(np.argmax(p.semi_axes))
            for f in (-0.8, 0.0, 0.8):
                ends.append((k, p.centre + f * p.semi_axes[long] * p.rotation[:, long]))
        self._anchors = _Template(
            part=np.array([k for k, _ in ends], dtype=np.intp), local=np.array([x for _, x in ends]),
            value=np.zeros(len(ends)), grad=np.zeros((len(ends), 2)), weight=np.ones(len(ends)),
        )

    # ----------------------------------------------------------------------------------------------
    def track(self, frames: Iterable[NDArray[np.generic]]) -> Iterator[FrameResult]:
        """Yield one result per frame; the first frame's result is the initial pose as given."""
        for frame in frames:
            yield self.step(frame)

    def step(self, frame: NDArray[np.generic]) -> FrameResult:
        """Track one more frame and return its result (numpy's BLAS on ``options.blas_threads`` threads meanwhile).

        Raises:
            VideoError: the frame's size differs from the first frame's.
        """
        with _blas_limit(self.options.blas_threads):
            return self._step(frame)

    def _step(self, frame: NDArray[np.generic]) -> FrameResult:
        arr = np.asarray(frame)
        size = (arr.shape[0], arr.shape[1])
        if self._size is None:
            self._size = size
        elif size != self._size:
            raise VideoError(f"frame {self._index + 1} is {size[1]}x{size[0]}, the video began at "
                             f"{self._size[1]}x{self._size[0]}")
        opts = self.options
        if self._levels == 0:
            self._levels = 1 + max(0, round(float(np.log2(size[1] / opts.coarsest_width))))
        levels = self._levels
        pyr = pyramid(arr, levels)
        self._index += 1
        wants_grey = opts.flow_init or "flow" in opts.restarts
        grey = np.clip(pyr[0].stack[:, :, 0], 0, 255).astype(np.uint8) if wants_grey else None
        if self._prev is None:
            self._check_in_view(pyr[0])
            self._prev_grey = grey
            self._prev = pyr
            if opts.keyframe_weight > 0:
                self._keys = [self._template(pyr[lv], lv, self.pose) for lv in range(levels)]
            if opts.colour_weight > 0 and arr.ndim == 3:
                self._colour = self._colour_model(arr)
            if opts.first_light and opts.lighting and opts.photometric:
                tpl = self._keys[0] if self._keys is not None else self._template(pyr[0], 0, self.pose)
                light = light_from_shading(tpl.value, tpl.normal_cam, tpl.part, tpl.weight, len(self.body.parts))
                # a weak light is texture read as shading: the frame is taken as unshaded (options.first_light)
                self.shaded = bool(np.linalg.norm(light) >= opts.min_first_light)
                if self.shaded:
                    self._light = light
            return FrameResult(self._index, self.pose.q.copy(), self.pose.scale_px_per_m)
        pose = self.pose
        self._shadings.clear()
        self._frame = arr if self._colour is not None else None
        prev_grey, self._prev_grey = self._prev_grey, grey
        self._flow = None
        if opts.flow_init and grey is not None and prev_grey is not None:
            pose = self._flow_prediction(prev_grey, grey, pose)
        self._key_sample = None
        tpls: list[_Template] = []  # coarsest first while built (the order the pixel subsets are drawn in)
        watch_background = self._watches_background
        ahead = None  # with visibility_ahead, the pose this frame is predicted at z-tests the templates too
        if opts.visibility_ahead and self._prev_pose is not None:
            ahead = self._extrapolated(self._prev_pose, self.pose)
        # the last frame's raster at full resolution: the background's motion is sought outside it
        ras0 = self._raster(0, self.pose)
        scene = self._scene(pyr, ras0.part_id < 0)
        for lv in reversed(range(levels)):
            # one raster serves both templates (same pose and level)
            ras = ras0 if lv == 0 else self._raster(lv, self.pose)
            level_tpls = [self._template(self._prev[lv], lv, self.pose, ras)]
            if lv == 0 and watch_background:
                self._bg_share = self._background_share(level_tpls[0])
            if self._keys is not None:
                level_tpls.append(self._visible(self._keys[lv], lv, self.pose, ras))
            if ahead is not None:
                level_tpls = self._seen_ahead(level_tpls, lv, ahead)
            tpls.append(_merged(level_tpls, len(self.body.parts)))
        tpls.reverse()
        bg_shift = scene()
        pose, stats = self._solve(pyr, tpls, pose)
        confidence, parts = self._confidence()
        if opts.restarts and self._prev_pose is not None and confidence < self._last_confidence - opts.restart_drop:
            starts = []
            if "velocity" in opts.restarts:
                starts.append(self._extrapolated(self._prev_pose, self.pose))
            if "flow" in opts.restarts and not opts.flow_init and grey is not None and prev_grey is not None:
                starts.append(self._flow_prediction(prev_grey, grey, self.pose))
            if "plain-flow" in opts.restarts and grey is not None and prev_grey is not None:
                starts.append(self._flow_prediction(prev_grey, grey, self.pose, reweight=1))
            if starts:
                pose, stats = self._restart(pyr, tpls, (pose, stats), starts)
                confidence, parts = self._confidence()
        recalled, lost_chains = self._recall(pose, parts) if opts.recall else (None, [])
        starts = [] if recalled is None else [recalled]
        # a sweep's search of a chain that was not lost does not put off the search of it once lost
        due = [c for c in lost_chains if self._index - self._lost_search_frame[c] >= opts.search_every]
        swept = self._swept(lost_chains)
        due += swept
        anchored = [c for c in swept if self._tells(c)] if opts.sweep_from_elbow else []
        if opts.search and due and self._keys is not None:
            for c in due:
                self._search_frame[c] = self._index
                if c in lost_chains:
                    self._lost_search_frame[c] = self._index
            starts.append(self._searched(pyr[0], pose, due))
            if anchored:
                starts.append(self._searched(pyr[0], pose, anchored, from_elbow=True))
        if starts:
            judged, covered = tpls, []
            if opts.search and lost_chains:
                judged = self._judged(tpls, lost_chains)
                if self._mosaic is not None and opts.restart_coverage < 2.0:
                    covered = lost_chains
            pose, stats = self._restart(pyr, judged, (pose, stats), starts, covered, swept)
            confidence, parts = self._confidence()
        if opts.lighting and opts.photometric:
            self._light = self._fit_light(pyr[0], tpls[0], pose)
        self._prev_pose = self.pose
        self.pose = pose
        if watch_background:
            self._bg_shift = bg_shift
            self._prev2 = self._prev
        self._prev = pyr
        self._last_confidence = confidence
        residual, inliers, n_pixels = stats
        lost = confidence < opts.lost_confidence
        return FrameResult(self._index, pose.q.copy(), pose.scale_px_per_m, residual, inliers, n_pixels, confidence,
                           lost, parts)

    @property
    def _watches_background(self) -> bool:
        """Whether the recall is on and triggered by the background test (last-frame pixels moving with it)."""
        return self.options.recall and self.options.recall_trigger == "background"

    def _scene(self, pyr: list[Level], background: NDArray[np.bool_]) -> Callable[[], NDArray[np.float64] | None]:
        """Start this frame's scene work; the returned call waits for it and gives the background's motion.

        The work: the background's motion from the last frame (outside ``background`` (H, W), the last
        frame's raster at its pose), the mosaic that frame's background is added to, and this frame's
        distance to the foreground (``self._outside``). With ``TrackerOptions.scene_thread`` it runs on the
        tracker's second thread while the caller takes the templates. Neither touches the other's state:
        the scene work reads the frames and writes the mosaic, ``self._foreground`` and ``self._outside``,
        which the templates never read, so the results are the same to the bit.

        Returns:
            A call returning (2,) float64 the background's motion [px], or None where it is not measured.
        """
        opts = self.options
        watch_background = self._watches_background
        keep_mosaic = (watch_background and opts.search and opts.search_coverage > 0) or opts.foreground_weight > 0
        measure = watch_background or keep_mosaic
        assert self._prev is not None
        prev = self._prev[0]

        def work() -> NDArray[np.float64] | None:
            bg_shift = self._background_shift(prev, pyr[0], background) if measure else None
            if keep_mosaic:
                if self._mosaic is None:
                    self._mosaic = BackgroundMosaic(pyr[0].shape)
                self._mosaic.add(prev.stack[:, :, 0], background, bg_shift)
            self._outside = self._outside_levels(pyr) if opts.foreground_weight > 0 else None
            return bg_shift

        if not (opts.scene_thread and measure):  # (measure holds whenever there is any of the work)
            result = work()
            return lambda: result
        if self._worker is None:
            self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="pintrack-scene")
        return self._worker.submit(work).result

    def _solve(self, pyr: list[Level], tpls: list[_Template], pose: Pose) -> tuple[Pose, _Stats]:
        """Coarse to fine from ``pose``, aligning each level's templates."""
        stats: _Stats = (0.0, 1.0, 0)
        opts = self.options
        for lv in reversed(range(len(pyr))):
            n_iter = opts.fine_iterations if lv == 0 and opts.fine_iterations > 0 else opts.iterations
            pose, stats = self._align(pyr[lv], lv, pose, tpls[lv], n_iter)
        return pose, stats

    def _judged(self, tpls: list[_Template], lost_chains: list[int]) -> list[_Template]:
        """``tpls`` without the last-frame pixels of the lost chains' parts that slipped, to judge a search by.

        A lost chain's last-frame pixels are those of the place it slipped to: they hold it there, and would
        outvote its first-frame model for the pose the search found. On the background trigger only its
        parts seen to move with the background lose theirs (share at least ``_SHARE_HELD``): the others'
        still hold the chain where it is right, as for a hand slipped off the end of a well-placed arm (the
        core issue's Tai Chi rendering, frame 40: without them the search's pick, 26 px off, won over the
        solution, 6 px off). On the model trigger every part of a lost chain loses them.
        """
        by_background = self._watches_background
        slipped = [k for c in lost_chains for k in self.body.chains[c].parts
                   if not by_background or self._bg_share[k] >= _SHARE_HELD]
        return [replace(t, weight=t.weight * ~((t.source == 0) & np.isin(t.part, slipped))) for t in tpls]

    def _restart(self, pyr: list[Level], tpls: list[_Template], solved: tuple[Pose, _Stats],
                 starts: list[Pose], covered: list[int] | None = None,
                 swept: list[int] | None = None) -> tuple[Pose, _Stats]:
        """The best of ``solved``, the solves from ``starts`` and a pose assembled from their best chains.

        Every solution is costed at full resolution with one set of residual scales (the first
        solution's), so the costs compare. The lowest-cost solution is the base; where another solution
        costs less on the parts of one of the body's chains (a limb, the spine), the base takes that
        chain's angles from it, and the assembled pose is solved again at full resolution. It replaces the
        base if it then costs less. Leaves ``self._data`` and the first-frame model's samples at the winner.

        Each chain of ``covered`` (lost chains, with the background mosaic kept) is judged first by the
        foreground it covers (:func:`pintrack.search.coverage_scores`): the solution whose chain covers
        more than every other's by ``TrackerOptions.restart_coverage`` gives its angles, whatever its
        photometric cost. That chain's parts are then left out of the assembled pose's acceptance, which
        also allows the rest of the body 1 % more cost than the base's (``_COVERED_TOLERANCE``). Where no
        solution leads by that much, the photometric cost judges the chain as it does the others.

        Each chain of ``swept`` with parts of telling colour, with ``TrackerOptions.colour_judge``, is judged
        next by their colour (:meth:`_chain_colour`): of the solutions whose elbow is within ``_JUDGE_ELBOW``
        of the frame's width of the chosen one's, the one of best colour score gives its angles if that leads
        the chosen one's by more than that option; its parts are then left out of the acceptance, as above.
        (Taking the best colour of all and then testing its elbow turned down a pick from the elbow, whenever
        the whole arm's search's pick, its elbow moved, scored better still.) If the assembled pose fails its
        acceptance, the base with only the chains the colour chose is tried next, the same way.

        Why the chains: the solutions of a restart usually differ in one limb, and the whole body's cost,
        summed over every pixel, judged between them no better than chance on some clips; the assembled pose
        keeps each limb where its own pixels agree best (``TrackerOptions.restart_chains``). Why the
        coverage: a lost limb's first-frame model is what lost it (``TrackerOptions.restart_coverage``).
        """
        sigmas: list[float] = []
        found = [solved] + [self._solve(pyr, tpls, start) for start in starts]
        covers = self._chain_coverage(pyr[0], [f[0] for f in found], covered or [])
        colours = self._chain_colour([f[0] for f in found], swept or []) if self.options.colour_judge > 0 else {}
        evals = [self._evaluate(pyr[0], 0, f[0], tpls[0], sigmas) for f in found]
        costs = [ev.cost for ev in evals]
        base = int(np.argmin(costs))
        q = found[base][0].q.copy()
        by_colour = found[base][0].q.copy()  # the base with only the chains the colour chose
        assembled = False
        judged = np.ones(len(self.body.parts), dtype=bool)  # the parts the assembled pose's acceptance costs
        coloured = np.ones(len(self.body.parts), dtype=bool)  # the same, of the colour's assembly
        for c, chain in enumerate(self.body.chains) if self.options.restart_chains else ():
            idx = list(chain.parts)
            by = [float(np.sum(ev.part_cost[idx])) for ev in evals]
            k = int(np.argmin(by))
            if c in covers:
                order = np.argsort(-covers[c])
                if covers[c][order[0]] - covers[c][order[1]] > self.options.restart_coverage:
                    k = int(order[0])
                    judged[idx] = False
            if c in colours:
                score, elbows = colours[c]
                # the best colour of the solutions that keep the chosen one's elbow
                near = np.linalg.norm(elbows - elbows[k], axis=1) <= _JUDGE_ELBOW * pyr[0].shape[1]
                best = int(np.argmax(np.where(near, score, -np.inf)))
                if best != k and score[best] - score[k] > self.options.colour_judge:
                    k = best
                    judged[idx] = coloured[idx] = False
                    by_colour[list(chain.q_index)] = found[k][0].q[list(chain.q_index)]
            if k != base and (by[k] < by[base] or not judged[idx[0]]):
                q[list(chain.q_index)] = found[k][0].q[list(chain.q_index)]
                assembled = True
        # the colour's choice is tried alone if the whole assembly fails: another chain taken from another
        # solution by its own cost may not hold up beside it (BENCHMARKS.md, "The colour's choice kept")
        tries = [(q, judged)] if assembled else []
        if assembled and not coloured.all() and not np.array_equal(by_colour, q):
            tries.append((by_colour, coloured))
        for q_try, parts in tries:
            pose, stats = self._solve(pyr[:1], tpls[:1], Pose(q_try, found[base][0].scale_px_per_m))
            ev = self._evaluate(pyr[0], 0, pose, tpls[0], sigmas)
            cost, before = float(np.sum(ev.part_cost[parts])), float(np.sum(evals[base].part_cost[parts]))
            if cost < before or (not parts.all() and cost < before * _COVERED_TOLERANCE):
                return pose, stats
        if not assembled and base == len(found) - 1:
            return found[base]  # the last evaluation was of the winner
        self._restore(found[base][0], evals[base])
        return found[base]

    def _chain_coverage(self, img: Level, poses: list[Pose], chains: list[int]) -> dict[int, NDArray[np.float64]]:
        """Each of ``chains``' coverage of the foreground in ``img`` (full resolution) at each of ``poses``.

        Returns:
            chain index -> (len(poses),) its :func:`pintrack.search.coverage_scores` at each pose, the
            foreground where the rest of the body stands at that pose left out (empty without the mosaic,
            or with fewer than two poses).
        """
        if self._mosaic is None or len(poses) < 2 or not chains:
            return {}
        kins, shapes = self._chain_geometry()
        foreground = self._frame_foreground(img)
        assert foreground is not None
        out: dict[int, NDArray[np.float64]] = {}
        for c in chains:
            chain, kin = self.body.chains[c], kins[c]
            scores = np.empty(len(poses))
            for i, pose in enumerate(poses):
                cam = self._camera(0, pose)
                pin.forwardKinematics(self.body.model, self._data, pose.q)
                parent = self._data.oMi[kin.parent].homogeneous
                coverage = Coverage(shapes[c], self._unclaimed(foreground, pose.q, chain.parts, cam), 1.0)
                scores[i] = coverage_scores(kin, coverage, parent, pose.q[list(chain.q_index)][None], cam)[0]
            out[c] = scores
        return out

    def _chain_colour(self, poses: list[Pose],
                      chains: list[int]) -> dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]]:
        """Each of ``chains``' colour score and elbow at each of ``poses``, for ``colour_judge``.

        Returns:
            chain index -> ((len(poses),) float64 the search's colour score of its telling parts
            (:meth:`_colour_coverage`), (len(poses), 2) float64 the image position of its elbow, the joint
            after the one carrying its first part [px]); only chains with telling parts, and none without
            the colour model or with fewer than two poses.
        """
        if self._colour is None or len(poses) < 2:
            return {}
        kins, shapes = self._chain_geometry()
        out: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
        for c in chains:
            kin, idx = kins[c], list(self.body.chains[c].q_index)
            elbow = int(kin.joints[min(int(shapes[c].joint.min()) + 1, len(kin.joints) - 1)])
            scores, elbows = np.zeros(len(poses)), np.zeros((len(poses), 2))
            for i, pose in enumerate(poses):
                cam = self._camera(0, pose)
                terms = self._colour_coverage(c, shapes[c], pose.q, cam)
                if not terms:
                    break
                pin.forwardKinematics(self.body.model, self._data, pose.q)
                parent = self._data.oMi[kin.parent].homogeneous
                elbows[i] = cam.project(self._data.oMi[elbow].translation[None])[0]
                for cov in terms:
                    scores[i] += cov.weight * coverage_scores(kin, cov, parent, pose.q[idx][None], cam)[0]
            else:
                out[c] = (scores, elbows)
        return out

    def _frame_foreground(self, img: Level) -> NDArray[np.float32] | None:
        """The mosaic's foreground evidence (H, W) in this frame ``img`` (full resolution), once a frame.

        The search, the restart after it and the silhouette term weigh it; None without the mosaic.
        """
        if self._mosaic is None:
            return None
        if self._foreground is None or self._foreground[0] != self._index:
            self._foreground = (self._index, self._mosaic.foreground(img.stack[:, :, 0]))
        return self._foreground[1]

    def _chain_geometry(self) -> tuple[list[ChainKinematics], list[ChainShapes]]:
        """Each chain's kinematics and ellipsoids, for the search and its coverage (made on first use)."""
        if self._kinematics is None or self._shapes is None:
            body = self.body
            self._kinematics = [ChainKinematics.of(body, c) for c in body.chains]
            self._shapes = [ChainShapes.of(body, c, k) for c, k in zip(body.chains, self._kinematics, strict=True)]
        return self._kinematics, self._shapes

    def _recall(self, pose: Pose, parts: NDArray[np.float64]) -> tuple[Pose | None, list[int]]:
        """Remember each chain's angles where it agrees with the first-frame model; recall them where it does not.

        A chain's agreement is its worst seen part's (``parts``: (P,) per-part correlation, nan where unseen).
        At or above ``recall_confidence[1]`` the chain's angles at ``pose`` are kept; below
        ``recall_confidence[0]`` the last kept angles replace the chain's in the returned start. A limb
        usually slips off its pixels over a few frames (the roll about its long axis first, which the step
        prior does not resist), so the angles from before it slipped are nearer the truth than any
        extrapolation from after.

        Returns:
            The start with the recalled angles (None when no chain is recalled), and the indices of the
            chains marked lost (recalled or not: one lost before any angles were kept has none to recall).
        """
        lost_below, kept_from = self.options.recall_confidence
        by_background = self.options.recall_trigger == "background"
        q = pose.q.copy()
        recalled = False
        lost_chains = []
        for c, chain in enumerate(self.body.chains):
            seen = parts[list(chain.parts)]
            seen = seen[np.isfinite(seen)]
            if not len(seen):
                continue
            idx = list(chain.q_index)
            worst = float(seen.min())
            kept = self._memory[c]
            if by_background:
                share = float(np.max(self._bg_share[list(chain.parts)]))
                good, lost = worst >= kept_from and share < _SHARE_HELD, share > _SHARE_LOST
            else:
                good, lost = worst >= kept_from, worst < lost_below
            if good:
                self._memory[c] = pose.q[idx]  # a list index copies
            elif lost:
                lost_chains.append(c)
                if kept is not None:
                    q[idx] = kept
                    recalled = True
        return (Pose(q, pose.scale_px_per_m) if recalled else None), lost_chains

    def _swept(self, lost_chains: list[int]) -> list[int]:
        """The chains of ``TrackerOptions.sweep_every``'s sweep due this frame.

        Each of the sweep's n chains comes round every ``sweep_every`` frames, the i-th ``i * sweep_every / n``
        frames after the first, so that a frame seldom searches two; none sooner than ``search_every`` after
        its last search, and none on a frame where ``lost_chains`` is not empty: that frame's search and
        restart are the lost chains'. Sweeping the others there too was worse over 300 frames (BENCHMARKS.md,
        "The sweep by default"). With ``sweep_needs_colour``, only the chains with a part of telling colour
        (:attr:`pintrack.colour.ColourModel.telling`) come round, at their places in the rota.
        """
        every, chains = self.options.sweep_every, self._sweep_chains
        if not (every and self.options.search) or lost_chains:
            return []
        eligible = {c for c in chains if self._tells(c)} if self.options.sweep_needs_colour else set(chains)
        return [c for i, c in enumerate(chains)
                if c in eligible and (self._index + i * every // len(chains)) % every == 0
                and self._index - self._search_frame[c] >= self.options.search_every]

    def _tells(self, c: int) -> bool:
        """Whether chain ``c`` has a part of telling colour (:attr:`pintrack.colour.ColourModel.telling`)."""
        return self._colour is not None and bool(self._colour.telling[list(self.body.chains[c].parts)].any())

    def _searched(self, img: Level, pose: Pose, chains: list[int], from_elbow: bool = False) -> Pose:
        """``pose`` with each of ``chains`` put where its first-frame appearance fits ``img`` (full resolution) best.

        Searched about the chain's angles at ``pose`` and its remembered ones (see :func:`search_angles`),
        one chain after another, each with the ones before it already moved. A chain that shows less than
        ``search_min_seen`` of its model at ``pose`` is left where it is (see that option). With the
        background mosaic kept, each sample also scores the foreground it covers that the rest of the body
        leaves unclaimed (``search_coverage``). ``from_elbow``: each chain is searched from its elbow instead
        (``TrackerOptions.sweep_from_elbow``), with its own draws.
        """
        body = self.body
        kins, shapes = self._chain_geometry()
        assert self._keys is not None
        cam = self._camera(0, pose)
        q = pose.q.copy()
        foreground = self._frame_foreground(img)
        for c in chains:
            chain, kin = body.chains[c], kins[c]
            model = self._part_models.get(c)
            if model is None:
                model = self._part_models[c] = self._part_model(self._keys[0], chain.parts, kin)
            if not len(model.part):
                continue
            idx = list(chain.q_index)
            pin.forwardKinematics(body.model, self._data, q)
            parent = self._data.oMi[kin.parent].homogeneous
            shown = seen_share(kin, model, parent, q[idx][None], cam, self.options.min_facing)[0]
            if shown < self.options.search_min_seen:
                continue
            centres = np.array([q[idx]] + ([self._memory[c]] if self._memory[c] is not None else []))
            coverage = None
            if foreground is not None:
                coverage = Coverage(shapes[c], self._unclaimed(foreground, q, chain.parts, cam),
                                    self.options.search_coverage)
            # seeded by frame and chain, not drawn from the tracker's generator: how many searches came
            # before (the sweep's) then changes neither this one's draws nor the solves' pixel subsets
            # (seed 0 draws as the searches did before the seed was an option)
            seed = self.options.seed
            rng = np.random.default_rng([self._index, c, seed] if seed else [self._index, c])
            held, first = None, 0
            if from_elbow:
                held, first = elbow_held(kin, np.unique(shapes[c].joint), parent, q[idx]), 1
                rng = np.random.default_rng([self._index, c, seed, 1])
            q[idx], _ = search_angles(kin, model, parent, centres, img, cam, self.options.min_facing,
                                      self._light, rng, samples=_SEARCH_SAMPLES, keep=_SEARCH_KEEP,
                                      coverage=coverage, colour=self._colour_coverage(c, shapes[c], q, cam),
                                      held=held, first_stage=first)
        return Pose(q, pose.scale_px_per_m)

    def _colour_model(self, frame: NDArray[np.generic]) -> ColourModel | None:
        """The first frame's :class:`pintrack.colour.ColourModel` at the initial pose (None for a grey video)."""
        ras = self._raster(0, self.pose)
        chain_of = np.full(len(self.body.parts), -1, dtype=np.intp)
        for c, chain in enumerate(self.body.chains):
            chain_of[list(chain.parts)] = c
        model = ColourModel.of(np.asarray(frame, dtype=np.uint8), ras.part_id, chain_of)
        if model is not None and self.options.colour_skin:
            model = model.with_skin(self._sweep_parts, [k for k, p in enumerate(self.body.parts) if p.name == "head"])
        return model

    def _colour_coverage(self, c: int, shapes: ChainShapes, q: NDArray[np.float64],
                         cam: Camera) -> tuple[Coverage, ...]:
        """The search's colour terms for chain ``c`` at ``q``: one :class:`Coverage` a part of telling colour.

        A part of telling colour is one whose first-frame colours the rest of the body's do not share
        (:attr:`pintrack.colour.ColourModel.telling`): a bare hand below a sleeve the sweater's colour.
        Its evidence is that of its colour against what the rest of the body at ``q`` puts at each pixel
        (:meth:`pintrack.colour.ColourModel.evidence`), weighted ``TrackerOptions.colour_weight``. An empty
        tuple without the colour model. (The map at the pyramid level nearest 320 px wide, a quarter of the
        work at 640x480, did worse on walk: 0.122 -> 0.142 shoulder widths, 99.1 -> 94.3 % within 0.3.)
        """
        if self._colour is None or self._frame is None:
            return ()
        parts = sorted(self.body.chains[c].parts)
        telling = [i for i, k in enumerate(parts) if self._colour.telling[k]]
        if not telling:
            return ()
        if self._bins is None or self._bins[0] != self._index:
            self._bins = (self._index, chroma_bins(np.asarray(self._frame, dtype=np.uint8)))
        bins = self._bins[1]
        if bins is None:
            return ()
        behind = self._rest_of_body(q, tuple(parts), cam)
        return tuple(Coverage(ChainShapes(shapes.joint[[i]], shapes.centre[[i]], shapes.rotation[[i]],
                                          shapes.semi_axes[[i]]),
                              self._colour.evidence(bins, parts[i], behind), self.options.colour_weight)
                     for i in telling)

    def _unclaimed(self, foreground: NDArray[np.float32], q: NDArray[np.float64], parts: tuple[int, ...],
                   cam: Camera) -> NDArray[np.float32]:
        """``foreground`` (H, W) with the pixels of every part but ``parts`` at ``q`` zeroed (they are claimed)."""
        others, centres, rots = self._rest_posed(q, parts)
        return np.where(covered(cam, centres, rots, self._semi_axes[others]), 0.0, foreground).astype(np.float32)

    def _rest_of_body(self, q: NDArray[np.float64], parts: tuple[int, ...], cam: Camera) -> NDArray[np.intp]:
        """(H, W) int the part each pixel shows at ``q`` when ``parts`` are left out (-1: none)."""
        others, centres, rots = self._rest_posed(q, parts)
        ras = rasterize(cam, centres, rots, self._semi_axes[others])
        return np.where(ras.part_id >= 0, others[np.maximum(ras.part_id, 0)], -1)

    def _rest_posed(self, q: NDArray[np.float64], parts: tuple[int, ...],
                    ) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
        """(R,) int every part but ``parts``, and their (R, 3) ellipsoid centres and (R, 3, 3) axes at ``q``."""
        others = np.array([k for k in range(len(self.body.parts)) if k not in parts], dtype=np.intp)
        centres, rots = self.body.part_poses(q, self._data)
        return others, centres[others], rots[others]

    def _part_model(self, key: _Template, parts: tuple[int, ...], kin: ChainKinematics) -> PartModel:
        """The first-frame model ``key``'s points on ``parts`` (at most ``_SEARCH_POINTS`` a part), for the search."""
        sel = np.isin(key.part, parts) & (key.weight > 0)
        for k in parts:
            ids = np.flatnonzero(sel & (key.part == k))
            sel[ids] = False
            sel[ids[:: max(1, -(-len(ids) // _SEARCH_POINTS))]] = True
        joint_of = {int(j): i for i, j in enumerate(kin.joints)}
        part = key.part[sel]
        return PartModel(
            joint=np.array([joint_of[self.body.parts[k].joint_id] for k in part], dtype=np.intp),
            part=np.searchsorted(np.array(sorted(parts)), part),
            local=key.local[sel], normal=_or_zeros(key.normal, len(key.part))[sel], value=key.value[sel],
            normal_then=_or_zeros(key.normal_cam, len(key.part))[sel], weight=key.weight[sel],
        )

    def _confidence(self) -> tuple[float, NDArray[np.float64]]:
        """Agreement of the first-frame model as last sampled (1 and nan parts without a model)."""
        if self._key_sample is None:
            return 1.0, np.full(len(self.body.parts), np.nan)
        tpl, val, w, value = self._key_sample
        key = tpl.source == 1
        return self._agreement(tpl.part[key], len(self.body.parts), value[key], val[key], w[key])

    def _extrapolated(self, before: Pose, last: Pose) -> Pose:
        """The last pose moved on by the motion from the one before it (constant velocity, clipped to limits)."""
        model = self.body.model
        q = pin.integrate(model, last.q, pin.difference(model, before.q, last.q))
        return Pose(self.body.clip(q), last.scale_px_per_m**2 / before.scale_px_per_m)

    def _flow_prediction(self, prev: NDArray[np.uint8], grey: NDArray[np.uint8], pose: Pose, reweight: int = 3) -> Pose:
        """The pose moved by the articulated motion that best explains dense optical flow (DIS) at its pixels.

        DIS searches patches coarse to fine over many levels, so it follows motions of tens of pixels per
        frame and fills flat regions by variational smoothing: wider reach than brightness constancy on a
        two- or three-level pyramid, less precise. Its flow at the body's pixels (robustly weighted, since
        it smooths across occlusions) gives the starting pose that the photometric solve then refines.
        """
        if self._dis is None:
            self._dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)  # type: ignore[attr-defined]
        if self._flow is None:  # one dense flow a frame, however many fits of it
            self._flow = self._dis.calc(prev, grey, None)
        opts = self.options
        step = flow_step(self.body, self._data, pose.q, self._camera(0, pose), self._raster(0, pose), self._flow,
                         self._rng, opts.max_points, reweight, opts.reparam, opts.twist_torso, opts.reparam_from_deg)
        if step is None:
            return pose
        return apply_step(self.body, self._data, pose, step, opts.reparam, opts.twist_torso, opts.reparam_from_deg)

    def _check_in_view(self, img: Level) -> None:
        """Refuse an initial pose that shows no part of the body in the first frame."""
        if not np.any(self._raster(0, self.pose).part_id >= 0):
            h, w = img.shape
            raise InitError(f"the initial pose puts the whole body outside the {w}x{h} image (root at "
                            f"{np.round(self.pose.q[:2], 3).tolist()} m, scale {self.pose.scale_px_per_m:g} px/m)")

    # ----------------------------------------------------------------------------------------------
    def _camera(self, level: int, pose: Pose) -> Camera:
        assert self._size is not None
        return Camera(self._size[1], self._size[0], pose.scale_px_per_m).at_level(level)

    def _raster(self, level: int, pose: Pose) -> Raster:
        """The body rasterised at ``pose`` on level ``level`` (leaves ``self._data`` at that pose)."""
        centres, rots = self.body.part_poses(pose.q, self._data)
        return rasterize(self._camera(level, pose), centres, rots, self._semi_axes)

    def _kept(self, ras: Raster, level: int, part: NDArray[np.intp], rows: NDArray[np.intp],
              cols: NDArray[np.intp]) -> NDArray[np.bool_]:
        """Which of the pixels (``rows``, ``cols``) (N,) of ``part`` (N,) a template takes in the raster ``ras``.

        Those facing the camera by ``min_facing`` and at least ``margin`` pixels (halved per level) inside
        their part's silhouette. A part too thin to keep ``min_part_pixels`` of them that far from its
        edges (a forearm seen at a distance) keeps those one pixel in instead of vanishing from the
        constraints.
        """
        opts = self.options
        facing = (-ras.normal_z > opts.min_facing)[rows, cols]
        margin = max(1, opts.margin >> level)
        ok = interior_mask(ras.part_id, margin)[rows, cols] & facing
        if margin > 1:
            thin = np.bincount(part[ok], minlength=len(self.body.parts)) < opts.min_part_pixels
            if np.any(thin[part]):
                ok |= interior_mask(ras.part_id, 1)[rows, cols] & facing & thin[part]
        return ok

    def _template(self, img: Level, level: int, pose: Pose, ras: Raster | None = None) -> _Template:
        body, opts = self.body, self.options
        if ras is None:
            ras = self._raster(level, pose)
        rows, cols = np.nonzero(ras.part_id >= 0)
        kept = self._kept(ras, level, ras.part_id[rows, cols].astype(np.intp), rows, cols)
        rows, cols = rows[kept], cols[kept]
        if len(rows) > opts.max_points:
            pick = np.sort(self._rng.choice(len(rows), opts.max_points, replace=False))
            rows, cols = rows[pick], cols[pick]
        by_part = np.argsort(ras.part_id[rows, cols], kind="stable")  # grouped by part: the sums slice
        rows, cols = rows[by_part], cols[by_part]
        part = ras.part_id[rows, cols].astype(np.intp)
        pts = ras.points[rows, cols]
        local = np.empty_like(pts)
        normal = np.empty_like(pts)
        bounds = np.searchsorted(part, np.arange(len(body.parts) + 1))  # part is sorted: each part a slice
        for k in range(len(body.parts)):
            a, b = int(bounds[k]), int(bounds[k + 1])
            if b > a:
                m = self._data.oMi[body.parts[k].joint_id]
                local[a:b] = (pts[a:b] - m.translation) @ m.rotation
                normal[a:b] = body.parts[k].normals(local[a:b])
        normal_cam = _world_normals(_joint_frames(body, self._data), part, normal)
        samp = img.at_pixels(rows, cols).astype(np.float64)
        w = np.clip(-ras.normal_z[rows, cols], 0, 1).astype(np.float64)
        return _Template(part, local, samp[:, 0], samp[:, 1:], w, normal, normal_cam)

    @staticmethod
    def _background_shift(prev: Level, img: Level, background: NDArray[np.bool_]) -> NDArray[np.float64] | None:
        """(2,) the background's image motion from ``prev`` to ``img`` [px], or None where too little of it is seen.

        The median motion of corners tracked by pyramidal Lucas-Kanade from the last frame's background, kept
        three pixels clear of the body, so the few corners that land on a moving limb do not count. (Phase
        correlation of the whole frames, tried first, returned 0.7 px for a 4 px shift: the still body and the
        frame's borders pulled its peak.)
        """
        a = np.clip(prev.stack[:, :, 0], 0, 255).astype(np.uint8)
        b = np.clip(img.stack[:, :, 0], 0, 255).astype(np.uint8)
        mask = cv2.erode(background.astype(np.uint8) * 255, np.ones((7, 7), np.uint8))
        corners = cv2.goodFeaturesToTrack(a, 60, 0.01, 10, mask=mask)
        if corners is None or len(corners) < 8:
            return None
        moved, found, _ = cv2.calcOpticalFlowPyrLK(a, b, corners, None, winSize=(9, 9), maxLevel=3)
        ok = found.ravel() == 1
        if np.sum(ok) < 8:
            return None
        return np.asarray(np.median((moved - corners).reshape(-1, 2)[ok], axis=0), dtype=np.float64)

    def _background_share(self, tpl: _Template) -> NDArray[np.float64]:
        """(P,) the share of each part's last-frame pixels (full resolution) that moved with the background.

        Each pixel of the last frame came either from where the body's motion from the frame before puts its
        surface point or, had the pose slipped onto the background there, from where the background's motion
        puts it. A pixel counts for the background where the two places are more than a pixel apart and the
        background's explains its brightness better by 3 grey levels. Zero without the frames or motions it
        needs, and for parts with fewer than 20 (weighted) pixels. Leaves ``self._data`` at ``self.pose``.
        """
        n = len(self.body.parts)
        if self._prev2 is None or self._prev_pose is None or self._bg_shift is None:  # first frames, bare scenes
            return np.zeros(n)
        body = self.body
        body.part_poses(self._prev_pose.q, self._data)
        uv_body = self._camera(0, self._prev_pose).project(_world_points(_joint_frames(body, self._data), tpl))
        body.part_poses(self.pose.q, self._data)
        uv_bg = self._camera(0, self.pose).project(_world_points(_joint_frames(body, self._data), tpl)) - self._bg_shift
        v_body, in_body = self._prev2[0].sample(uv_body)
        v_bg, in_bg = self._prev2[0].sample(uv_bg)
        apart = np.linalg.norm(uv_body - uv_bg, axis=1) > 1.0
        closer = np.abs(v_bg[:, 0] - tpl.value) + 3.0 < np.abs(v_body[:, 0] - tpl.value)
        background = apart & in_body & in_bg & closer
        total = np.bincount(tpl.part, tpl.weight, n)
        return np.where(total > 20, np.bincount(tpl.part, tpl.weight * background, n) / np.maximum(total, 1e-9), 0.0)

    def _visible(self, key: _Template, level: int, pose: Pose, ras: Raster) -> _Template:
        """The first-frame model's pixels that the raster at ``pose`` shows: the z-buffer test against it.

        A model pixel counts where the raster shows its own part at its depth. With
        ``keyframe_like_template`` it must also be one that :meth:`_kept` would take for a fresh template,
        facing the camera and inside its part's silhouette as the part is seen now, and it weighs the
        lesser of its facing then and now. Why: a model pixel taken face-on in the first frame may now lie
        at its part's edge, beside another part or the background, or at a grazing angle, where its
        brightness mixes with its neighbours'. Counted there, such pixels can cost the true pose more than
        a slightly wrong one, which the solve then moves to (BENCHMARKS.md, "The first-frame model seen as
        a fresh template"; not the default, being worse over 300 frames).
        """
        body = self.body
        cam = self._camera(level, pose)
        pts = _world_points(_joint_frames(body, self._data), key)
        uv = cam.project(pts)
        c = np.floor(uv[:, 0]).astype(np.intp)
        r = np.floor(uv[:, 1]).astype(np.intp)
        h, w = ras.part_id.shape
        inside = (c >= 0) & (r >= 0) & (c < w) & (r < h)
        ci, ri = c[inside], r[inside]
        shown = (ras.part_id[ri, ci] == key.part[inside]) & (np.abs(ras.points[ri, ci, 2] - pts[inside, 2]) < 0.03)
        if not self.options.keyframe_like_template:
            vis = np.zeros(len(pts), dtype=bool)
            vis[inside] = shown
            return replace(key, weight=key.weight * vis)
        seen, ri, ci = np.flatnonzero(inside)[shown], ri[shown], ci[shown]
        kept = self._kept(ras, level, key.part[seen], ri, ci)
        seen, ri, ci = seen[kept], ri[kept], ci[kept]
        weight = np.zeros(len(pts))
        weight[seen] = np.minimum(key.weight[seen], np.clip(-ras.normal_z[ri, ci], 0, 1))
        return replace(key, weight=weight)

    def _seen_ahead(self, tpls: list[_Template], level: int, ahead: Pose) -> list[_Template]:
        """``tpls`` without the pixels that the raster at ``ahead`` does not show (``visibility_ahead``).

        Both templates were z-tested against the last frame's pose. A limb that has moved on since covers
        pixels of the parts behind it (and is itself covered): counted, they pull the solution off the
        truth. The pose the frame is predicted at tests them again, and only the pixels both show count.
        Leaves ``self._data`` at the last frame's pose, as the templates were made.
        """
        ras = self._raster(level, ahead)
        out = [replace(t, weight=t.weight * (self._visible(t, level, ahead, ras).weight > 0)) for t in tpls]
        self.body.part_poses(self.pose.q, self._data)
        return out

    def _align(
        self, img: Level, level: int, pose: Pose, tpl: _Template, iterations: int
    ) -> tuple[Pose, _Stats]:
        """Levenberg-Marquardt on the robust photometric cost of all templates at one level."""
        opts = self.options
        sigmas: list[float] = []
        ev = self._evaluate(img, level, pose, tpl, sigmas)
        normal = None  # the normal equations at ev, made when a step from it is first wanted
        lam = opts.damping
        for _ in range(iterations):
            if ev.stats[2] == 0:
                break
            hess, grad = normal = normal or self._normal_equations(ev.linearisation, ev.cam)
            diag = np.diag(hess).copy()
            reg = lam * diag + 1e-6 * max(float(np.mean(diag)), 1e-9)
            step = np.asarray(-np.linalg.solve(hess + np.diag(reg), grad), dtype=np.float64)
            trial = apply_step(self.body, self._data, pose, step, opts.reparam, opts.twist_torso,
                               opts.reparam_from_deg)
            new = self._evaluate(img, level, trial, tpl, sigmas)
            if not opts.robust:  # the paper's plain solve: take the step as it comes
                pose, ev, normal = trial, new, None
                continue
            shift = (new.centres - ev.centres)[:, :2]
            # the largest norm is the root of the largest square (the same sums as np.linalg.norm's, fewer calls)
            moved = float(ev.cam.scale_px_per_m * np.sqrt(np.max(np.sum(shift * shift, axis=1))))
            if new.cost <= ev.cost:
                pose, ev, normal = trial, new, None
                lam = max(lam / 3, 1e-6)
            else:
                lam *= 10
                self._restore(pose, ev)
            if moved < opts.tolerance_px:
                break
        return pose, ev.stats

    def _restore(self, pose: Pose, ev: _Evaluation) -> None:
        """Put ``self._data`` and the first-frame model's samples back at ``pose``, evaluated earlier as ``ev``.

        Only the joint placements are needed after an evaluation (by the next step and the templates): the
        forward kinematics alone costs a small part of evaluating again.
        """
        pin.forwardKinematics(self.body.model, self._data, pose.q)
        if ev.key_sample is not None:
            self._key_sample = ev.key_sample

    def _evaluate(
        self, img: Level, level: int, pose: Pose, tpl: _Template, sigmas: list[float]
    ) -> _Evaluation:
        """Robust cost, statistics and linearisation of a level's (merged) templates at a pose.

        ``sigmas`` holds each source template's residual scale, fixed at the level's first evaluation so that costs
        compare across steps. Leaves ``self._data`` at the kinematics of ``pose``, and the first-frame
        model's samples in ``self._key_sample`` for the confidence (the last evaluation of a level is always
        at the pose it returns, so only the final one is scored). Where the frame has a silhouette term
        (``self._outside``), its cost and rows are added to the photometric ones (:meth:`_outside_rows`).
        """
        body, opts, data = self.body, self.options, self._data
        motion = motion_model(body, data, pose.q, opts.reparam, opts.twist_torso, opts.reparam_from_deg)
        cam = self._camera(level, pose)
        placements = body.part_frames(data)
        frames = _as_factors(placements)
        n_parts = len(body.parts)
        light = self._light if opts.photometric and opts.lighting else None
        pts, samp_grad, val, w, value, res = photometric_residuals(
            img.stack, frames, tpl.local, tpl.part, tpl.value, tpl.weight, tpl.group, tpl.gain, tpl.bias,
            cam.scale_px_per_m, cam.centre, light, tpl.normal, tpl.normal_cam,
            opts.gain_range if opts.photometric else None)
        n_sources = tpl.n_sources
        key_sample = None
        if n_sources > 1:  # source 1 is the first-frame appearance model, scored by its pixels' own weights
            key_sample = self._key_sample = (tpl, val, w, value)
            if opts.keyframe_weight != 1.0:
                w = w * np.where(tpl.source == 1, opts.keyframe_weight, 1.0)
        if not sigmas:
            for k in range(n_sources):
                sel = (w > 0) & (tpl.source == k)
                sigmas.append(residual_scale(res, sel))
        ww, cost, sq, wsum, inl, npx, evidence, part_cost = robust_sums(
            res, w, CAUCHY_WIDTH * np.asarray(sigmas) if opts.robust else None, tpl.source, tpl.part, n_parts)
        stats = (float(np.sqrt(sq / wsum)) if wsum else 0.0, inl / wsum if wsum else 0.0, npx)
        g = tpl.grad if opts.template_gradient else samp_grad
        relight = None
        if light is not None and opts.relight_jacobian and self.shaded and np.any(light):
            # the residual is seen - gain * relit + offset: its turn rate is the relit brightness's
            # (pintrack.lighting.relit_turn_rate) times -gain, summed into the normal equations per pixel
            coef = relight_factors(tpl.gain, tpl.group, tpl.value, self._shading_then(tpl.normal_cam, light))
            relight = (tpl.normal, frames, light, coef)
        lin = _Linearisation(motion, frames, pts, tpl.part, g, ww, res, evidence, level, relight)
        if self._outside is not None:
            outside_cost, part_outside, lin = self._outside_rows(lin, cam, tpl.of_last_frame, w)
            cost, part_cost = cost + outside_cost, part_cost + part_outside
        return _Evaluation(cost, stats, cam, part_cost, key_sample, body.centres_in(placements), lin)

    def _shading_then(self, normal_cam: NDArray[np.float64], light: NDArray[np.float64]) -> NDArray[np.float64]:
        """(N,) float64 :func:`shading` of a template's normals when taken, once a frame per template.

        The light and the templates' normals are fixed within a frame, and the relight factor wants this at
        every evaluation.
        """
        key = id(normal_cam)
        hit = self._shadings.get(key)
        if hit is None or hit[0] is not normal_cam or not np.array_equal(hit[1], light):
            hit = self._shadings[key] = (normal_cam, light.copy(), shading(normal_cam, light))
        return hit[2]

    def _outside_levels(self, pyr: list[Level]) -> list[Level] | None:
        """Per level of ``pyr``, the distance to the foreground [level px] and its gradient (None without the mosaic).

        The distance (:func:`pintrack.background.distance_outside`) is taken at full resolution and reduced
        as the frame's pyramid is, so its gradient is as smooth as the brightness's at every level.
        """
        evidence = self._frame_foreground(pyr[0])
        if evidence is None:
            return None
        levels = pyramid(distance_outside(evidence, _OUTSIDE_CAP_PX), len(pyr))
        for lv, level in enumerate(levels):
            level.stack[:, :, 0] *= 0.5**lv  # the gradient is per level pixel, the distance is not
        return levels

    def _outside_rows(self, lin: _Linearisation, cam: Camera, rows: NDArray[np.bool_], weight: NDArray[np.float64],
                      ) -> tuple[float, NDArray[np.float64], _Linearisation]:
        """The silhouette term at an evaluated pose: its cost, (P,) its share per part, and ``lin`` with its rows.

        Each template pixel of ``rows`` (N,) with a weight pays for its distance d [level px] to the nearest
        foreground (:meth:`_outside_levels`), ``foreground_weight * c^2 / 2 log(1 + (d / c)^2)``. As a row of
        the normal equations it is a brightness-constancy row on the distance image, whose "brightness" the
        template wants at 0: the same features, with the distance's gradient for the image's.
        """
        assert self._outside is not None
        outside, cost, part_cost = outside_rows(
            self._outside[lin.level].stack, lin.points, lin.part, rows, weight, cam.scale_px_per_m, cam.centre,
            self.options.foreground_weight, _OUTSIDE_SCALE_PX * 0.5**lin.level, len(self.body.parts))
        return cost, part_cost, lin._replace(outside=outside)

    def _normal_equations(
        self, lin: _Linearisation, cam: Camera
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(n, n) normal matrix and (n,) gradient of the cost at an evaluated pose, with the step prior.

        A parameter whose parts the image barely shows is held where it is (a hand seen edge-on): its row
        and column are cleared and its diagonal set to 1.
        """
        opts, motion = self.options, lin.motion
        hess, grad = normal_equations(motion, lin.points, lin.part, lin.gradient, cam.scale_px_per_m,
                                      lin.weight, lin.residual, lin.relight, lin.outside)
        if opts.prior_pixels > 0:
            hess += self._prior(motion, cam, lin.frames)
        seen = (motion.active * lin.evidence[:, None]).sum(axis=0)
        frozen = seen < opts.min_evidence * 0.25**lin.level
        frozen[:6] = False
        if frozen.any():  # (seldom: the masked writes cost more than the test at every step)
            hess[frozen, :] = 0.0
            hess[:, frozen] = 0.0
            hess[frozen, frozen] = 1.0
            grad[frozen] = 0.0
        return hess, grad

    def _prior(self, motion: MotionModel, cam: Camera, frames: _Frames) -> NDArray[np.float64]:
        """Normal matrix of the step prior: pixel motion of each part's centre and ends, squared."""
        pts = _world_points(frames, self._anchors)
        flow = pixel_flow(motion, pts, self._anchors.part, cam.scale_px_per_m, cam.centre)
        jf = flow.reshape(-1, flow.shape[2])
        return (100.0 * self.options.prior_pixels) * (jf.T @ jf)

    @staticmethod
    def _agreement(part: NDArray[np.intp], n: int, value: NDArray[np.float64], val: NDArray[np.float64],
                   w: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        """The normalised cross-correlation of template and frame: pixel-weighted mean, and (P,) per part.

        Insensitive to a part's gain and offset (shading), near zero for a part that has slipped off its
        texture; parts with fewer than 20 visible pixels do not count (nan per part).
        """
        sw, _, _, vx, vy, cxy = _part_moments(part, n, w, value, val)
        ok = sw > 20
        if not np.any(ok):
            return 1.0, np.full(n, np.nan)
        ncc = cxy / np.sqrt(np.maximum(vx * vy, 1e-9))
        return float(np.sum((sw * ncc)[ok]) / np.sum(sw[ok])), np.where(ok, ncc, np.nan)

    def _fit_light(self, img: Level, tpl: _Template, pose: Pose) -> NDArray[np.float64]:
        """The light shared by every part (see :mod:`pintrack.lighting`), fitted at a frame's solution.

        Gauss-Newton steps from the last frame's light (which a prior holds it to), each after the per-part
        gain and offset are refitted for the light so far, on the full-resolution templates at ``pose``.
        Fitted once a frame, at its end, the light the solve relights with is the last frame's: the light
        changes slowly, a fit at every evaluation of the solve made the tracker half as fast, and within a
        frame the costs of the steps then compare under one light. Leaves ``self._data`` at ``pose``.

        Returns:
            (3,) float64 the camera-frame light.
        """
        body, opts = self.body, self.options
        body.part_poses(pose.q, self._data)
        frames = _joint_frames(body, self._data)
        cam = self._camera(0, pose)
        normal_now = _world_normals(frames, tpl.part, tpl.normal)
        light = self._light
        for _ in range(_LIGHT_STEPS):
            _, _, val, w, _, _ = photometric_residuals(
                img.stack, frames, tpl.local, tpl.part, tpl.value, tpl.weight, tpl.group, tpl.gain, tpl.bias,
                cam.scale_px_per_m, cam.centre, light, tpl.normal, tpl.normal_cam, opts.gain_range)
            light = light_step(tpl.value, tpl.normal_cam, normal_now, light, self._light, tpl.gain[tpl.group],
                               tpl.bias[tpl.group], val, w, opts.light_ridge)
        return light
