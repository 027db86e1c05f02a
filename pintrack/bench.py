"""The benchmark: synthetic sequences with ground truth, tracked by each method, scored and timed."""

from __future__ import annotations

import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from pintrack.baselines import FlowFitTracker, StaticTracker
from pintrack.body import Body
from pintrack.errors import NameNotFoundError
from pintrack.kernels import warm_up
from pintrack.keypoint_fit import KeypointFit
from pintrack.keypoints import KeypointMap, KeypointTrack
from pintrack.metrics import frame_errors
from pintrack.options import PRESETS, TrackerOptions
from pintrack.pose import Pose
from pintrack.settings import parse_settings
from pintrack.synth.motion import Motion, taichi_motion
from pintrack.synth.render import RenderOptions
from pintrack.synth.sequence import frames
from pintrack.tracker import Tracker

if TYPE_CHECKING:
    from matplotlib.figure import Figure

METHODS = ("pintrack", "pintrack-fast", "pintrack-flow", "paper-single-solve", "twist-torso", "two-stage-dis",
           "static")
_PRESET_OF = {"pintrack": "pintrack", "pintrack-fast": "fast", "pintrack-flow": "flow",
              "paper-single-solve": "paper"}  # benchmark method -> `pintrack track --method`


@dataclass(frozen=True)
class Condition:
    """How a benchmark sequence is shown: one factor on a clean rendering, or all of them.

    Attributes:
        name: the row label.
        shading, noise, moving, jpeg_quality: the renderer's shading, noise (sigma 2 grey levels), moving
            camera and background, and per-frame JPEG quality (0: none).
        speed: time factor of the motion.
        crossing: the procedural motion with both forearms crossing the torso (procedural sequences only).
        plain_clothes: the renderer's plain sweater and trousers with bare hands
            (:attr:`pintrack.synth.render.RenderOptions.plain_clothes`).
        texture_contrast: the renderer's part texture amplitude [grey levels].
    """

    name: str
    shading: bool = False
    noise: bool = False
    moving: bool = False
    jpeg_quality: int = 0
    speed: float = 1.0
    crossing: bool = False
    plain_clothes: bool = False
    texture_contrast: float = 70.0

    def render(self, width: int, height: int) -> RenderOptions:
        """The renderer's options for this condition at a frame size."""
        return RenderOptions(width=width, height=height, shading=self.shading, noise_sigma=2.0 * self.noise,
                             background_speed_px=0.7 * self.moving * width / 320, jpeg_quality=self.jpeg_quality,
                             texture_contrast=self.texture_contrast, plain_clothes=self.plain_clothes)


CONDITIONS = (
    Condition("all", shading=True, noise=True, moving=True, jpeg_quality=75),
    Condition("clean"),
    Condition("shading+noise", shading=True, noise=True),
    Condition("moving camera+bg", moving=True),
    Condition("lossy (JPEG 15)", jpeg_quality=15),
    Condition("fast (2x)", speed=2.0),
    Condition("self-occlusion", crossing=True),
)
# conditions a bench run names, outside ``every`` (issue 3's table): the real clips' kind of clothes, with
# ground truth
EXTRA_CONDITIONS = (
    Condition("plain clothes", shading=True, noise=True, moving=True, jpeg_quality=75, plain_clothes=True,
              texture_contrast=15.0),
)


def make_tracker(method: str, body: Body, pose: Pose, settings: Mapping[str, Any] | None = None,
                 ) -> Tracker | FlowFitTracker | StaticTracker:
    """A tracker for one benchmark method.

    pintrack as shipped; with four iterations at full resolution, not eight (``--method fast``); started from
    the DIS flow prediction (``--method flow``); the paper's single linear solve per frame; pintrack with
    Bregler and Malik's twist for the torso (rotation about the camera origin); DIS optical flow then a
    fit; the pose held. ``settings`` (:func:`pintrack.settings.parse_settings`) replace
    :class:`TrackerOptions` fields of the methods that run pintrack's tracker (all but the last two). A
    variant of one of those, ``"pintrack [visibility_ahead=true seed=7]"`` (see :func:`variant_of`), sets its
    own fields on top of them.
    """
    changed = dict(settings or {})
    method, variant = split_variant(method)
    if variant:
        changed.update(parse_settings(variant.split()))
    if method in _PRESET_OF:
        return Tracker(body, pose, replace(PRESETS[_PRESET_OF[method]](), **changed))
    if method == "twist-torso":
        return Tracker(body, pose, replace(TrackerOptions(twist_torso=True), **changed))
    if method == "two-stage-dis":
        return FlowFitTracker(body, pose)
    if method == "static":
        return StaticTracker(body, pose)
    raise NameNotFoundError("method", method, METHODS)


TRACKER_METHODS = (*_PRESET_OF, "twist-torso")  # the methods that run pintrack's tracker, which variants change


def variant_of(method: str, spec: str) -> str:
    """The label of ``method`` run with the :class:`TrackerOptions` fields of ``spec`` (``NAME=VALUE ...``).

    Raises:
        NameNotFoundError: ``method`` does not run pintrack's tracker, or ``spec`` names no option.
        OptionError: a field of ``spec`` is not ``NAME=VALUE`` or cannot be read as its type.
    """
    if method not in TRACKER_METHODS:
        raise NameNotFoundError("method with tracker options", method, TRACKER_METHODS)
    parse_settings(spec.split())
    return f"{method} [{' '.join(spec.split())}]"


def split_variant(method: str) -> tuple[str, str]:
    """(method, spec) of a label of :func:`variant_of` (spec empty for a plain method)."""
    base, _, spec = method.partition(" [")
    return base, spec.removesuffix("]")


@dataclass(frozen=True)
class BenchRow:
    """One method on one sequence.

    Attributes:
        sequence, method: labels; frames: number of frames.
        condition: the condition's name; size: the frame size, e.g. "320x240".
        median_px, worst_px: median and worst over frames of the mean 2D error [px].
        median_mm: median root-relative 3D error [mm]; median_deg: median joint-angle error [deg].
        drift_px_per_frame: slope of a line fitted to the 2D error over frames [px/frame].
        fps: frames per second end to end, decoding included (median over repeats).
        lost_share: share of frames whose 2D error is over 10 px (scaled by width / 320).
        flagged_share: share of frames the method itself flagged lost.
        error_px: (T,) float64 the per-frame 2D error, for plots [px].
        joint_median_deg: (J,) float64 the median over frames of each joint angle's absolute error, in the
            body's joint order [deg] (for :func:`joint_table`).
        peak_mb: peak traced memory of one run [MB] (nan when not measured).
        seed: the rendering's seed (textures, background, noise).
        jitter: 0 for the initial pose as rendered, k > 0 for its k-th jittered copy (see :func:`jittered`).
    """

    sequence: str
    method: str
    frames: int
    median_px: float
    worst_px: float
    median_mm: float
    median_deg: float
    drift_px_per_frame: float
    fps: float
    condition: str = "all"
    size: str = "320x240"
    lost_share: float = 0.0
    flagged_share: float = 0.0
    error_px: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False)
    joint_median_deg: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), repr=False)
    peak_mb: float = float("nan")
    seed: int = 0
    jitter: int = 0


JITTER_RAD = 1e-9  # [rad] the spread of a jittered start (see jittered)
PLOT_FLOOR_PX = 0.1  # [px] the bottom of the error plots' log axis (see error_figure)


def lost_px(width: int) -> float:
    """The 2D error [px] over which a frame counts as lost: 10 px at 320 pixels wide, in proportion to ``width``."""
    return 10.0 * width / 320


def jittered(pose: Pose, k: int) -> Pose:
    """The initial pose with Gaussian noise of :data:`JITTER_RAD` on each joint angle (k > 0; k = 0: as given).

    A billionth of a radian moves no pixel: a figure that changes when the tracker starts from a jittered
    copy owes that much to chance (the last bits of a sum, which differ between CPUs too), and the spread
    over copies tells how much a single run's figure can be trusted.
    """
    if k == 0:
        return pose
    q = pose.q.copy()
    q[7:] += JITTER_RAD * np.random.default_rng(k).standard_normal(len(q) - 7)
    return Pose(q, pose.scale_px_per_m)


def sequences(
    body: Body, n_frames: int, mocap_dir: Path | None, condition: Condition | None = None, width: int = 320,
) -> list[Motion]:
    """The benchmark motions: procedural Tai Chi, and each CMU clip in ``mocap_dir`` when it exists.

    Each has ``n_frames`` frames, or as many as a clip holds at the condition's speed when fewer. The
    performer is 170 px tall at 320 px wide and in proportion at other widths. The camera pans over the
    procedural motion under a moving condition only; over a clip it always follows the performer (as an
    operator would), so that the walk stays in the picture. The crossing condition has no clip rows.
    """
    cond = condition or CONDITIONS[0]
    scale = 100.0 * width / 320
    out = [taichi_motion(body, n_frames, scale_px_per_m=scale, speed=cond.speed, camera_pan=cond.moving,
                         crossing=cond.crossing)]
    if mocap_dir is not None and mocap_dir.is_dir() and retargetable(body) and not cond.crossing:
        from pintrack.synth.bvh import read_bvh
        from pintrack.synth.retarget import clip_length, retarget

        for path in sorted(mocap_dir.glob("*.bvh")):
            bvh = read_bvh(path)
            n = min(n_frames, clip_length(bvh, 30.0, cond.speed))
            out.append(retarget(body, bvh, n_frames=n, speed=cond.speed, scale_px_per_m=scale, name=path.stem))
    return out


def retargetable(body: Body) -> bool:
    """Whether the BVH retargeting (written for the default body's joint and link names) applies."""
    names = {g.name for g in body.groups}
    return {"left_shoulder", "right_hip", "left_elbow", "right_knee"} <= names


def run_one(body: Body, motion: Motion, render: RenderOptions, method: str, repeats: int = 3,
            condition: str = "all") -> BenchRow:
    """Track one rendered motion with one method, end to end (see :func:`run_methods`)."""
    return run_methods(body, motion, render, (method,), repeats, condition)[0]


def run_methods(body: Body, motion: Motion, render: RenderOptions, methods: tuple[str, ...] | list[str],
                repeats: int = 3, condition: str = "all", peak_memory: bool = False,
                settings: Mapping[str, Any] | None = None, jitters: int = 0) -> list[BenchRow]:
    """Track one rendered motion with each method, end to end: decoding the video file and tracking.

    The frames are rendered once into a lossless video file (rendering is not timed); each repeat of each
    method reads it back with :class:`VideoReader` and tracks it, as ``pintrack track`` does. With
    ``peak_memory``, one more untimed run per method is traced (tracemalloc, which sees numpy's buffers)
    for its peak allocation. ``settings`` go to :func:`make_tracker`. With ``jitters`` = N, each method
    also tracks the video once from each of N jittered initial poses (:func:`jittered`; untimed: their
    rows carry the first run's frame rate).
    """
    import tempfile

    from pintrack.io import VideoReader
    from pintrack.viz.overlay import VideoWriter

    rows = []
    start = Pose(motion.q[0], float(motion.scale[0]))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "video.mkv"
        with VideoWriter(path, motion.fps, (render.width, render.height)) as writer:
            for frame in frames(body, motion, render):
                writer.write(frame)
        warm_up()  # compiled once, not in the first repeat's time
        for method in methods:
            times: list[float] = []
            result: list = []
            for _ in range(repeats):
                tracker = make_tracker(method, body, start, settings)
                t0 = time.perf_counter()
                result = list(tracker.track(VideoReader(path)))
                times.append(time.perf_counter() - t0)
            row = _score(body, motion, render, method, condition, result, times)
            if peak_memory:
                row = replace(row, peak_mb=_traced_peak_mb(method, body, motion, path, settings))
            rows.append(row)
            for k in range(1, jitters + 1):
                result = list(make_tracker(method, body, jittered(start, k), settings).track(VideoReader(path)))
                rows.append(replace(_score(body, motion, render, method, condition, result, times),
                                    sequence=f"{motion.name}, jitter {k}", jitter=k))
    return rows


@dataclass(frozen=True)
class Rendering:
    """One rendered sequence of a benchmark run, for :func:`run_renderings`.

    Attributes:
        motion: the motion rendered (its name labels the rows).
        render: how it is rendered.
        condition: the condition's name, for the rows.
    """

    motion: Motion
    render: RenderOptions
    condition: str


_WORKER_BODY: Body | None = None  # the body of a run_renderings worker process


def _init_worker(urdf: str | None) -> None:
    """Load the body once per worker; leave Ctrl-C to the parent, which stops the workers itself."""
    import signal

    global _WORKER_BODY
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _WORKER_BODY = Body.from_urdf(urdf)


def _run_in_worker(job: tuple[Rendering, tuple[str, ...], int, bool, Mapping[str, Any] | None, int]) -> list[BenchRow]:
    """One rendering's rows, in a worker process (the body loaded by :func:`_init_worker`)."""
    rendering, methods, repeats, peak_memory, settings, jitters = job
    assert _WORKER_BODY is not None
    return run_methods(_WORKER_BODY, rendering.motion, rendering.render, methods, repeats, rendering.condition,
                       peak_memory, settings, jitters)


def run_renderings(body: Body, urdf: str | None, renderings: list[Rendering], methods: tuple[str, ...],
                   repeats: int = 3, peak_memory: bool = False, settings: Mapping[str, Any] | None = None,
                   jitters: int = 0, jobs: int = 1) -> Iterator[list[BenchRow]]:
    """Each rendering's rows (:func:`run_methods`), in the order given, ``jobs`` renderings at a time.

    With ``jobs`` > 1 the renderings are tracked in that many processes of their own (each loads the body
    from ``urdf``, None for the default, as ``body`` was). The errors are those of one at a time, to the bit:
    each process runs the same code on the same frames. The frame rates are not: the processes share the
    machine's cores, so a run with jobs is for accuracy (a seed set), not for speed. A Ctrl-C stops every
    process, and the rows already yielded stand.
    """
    if jobs <= 1 or len(renderings) <= 1:
        for r in renderings:
            yield run_methods(body, r.motion, r.render, methods, repeats, r.condition, peak_memory, settings, jitters)
        return
    import multiprocessing

    # spawned, not forked: the parent's OpenCV and BLAS thread pools do not survive a fork
    pool = multiprocessing.get_context("spawn").Pool(min(jobs, len(renderings)), initializer=_init_worker,
                                                     initargs=(urdf,))
    try:
        jobs_in = [(r, methods, repeats, peak_memory, settings, jitters) for r in renderings]
        yield from pool.imap(_run_in_worker, jobs_in, chunksize=1)
        pool.close()
    finally:
        pool.terminate()
        pool.join()


def _traced_peak_mb(method: str, body: Body, motion: Motion, path: Path,
                    settings: Mapping[str, Any] | None = None) -> float:
    """Peak traced allocation [MB] of one tracking run (the results kept as the CLI keeps them)."""
    import tracemalloc

    from pintrack.io import VideoReader

    tracker = make_tracker(method, body, Pose(motion.q[0], float(motion.scale[0])), settings)
    tracemalloc.start()
    try:
        kept = list(tracker.track(VideoReader(path)))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    del kept
    return peak / 2**20


def _score(body: Body, motion: Motion, render: RenderOptions, method: str, condition: str, result: list,
           times: list[float]) -> BenchRow:
    q = np.array([r.q for r in result])
    s = np.array([r.scale_px_per_m for r in result])
    err = frame_errors(body, motion.q, motion.scale, q, s, (render.width, render.height))
    slope = float(np.polyfit(np.arange(len(err.px)), err.px, 1)[0])
    return BenchRow(
        sequence=motion.name, method=method, frames=len(motion), median_px=float(np.median(err.px)),
        worst_px=float(err.px.max()), median_mm=float(np.median(err.mm)), median_deg=float(np.median(err.deg)),
        drift_px_per_frame=slope, fps=len(motion) / float(np.median(times)), condition=condition,
        size=f"{render.width}x{render.height}", lost_share=float(np.mean(err.px > lost_px(render.width))),
        flagged_share=float(np.mean([getattr(r, "lost", False) for r in result])), error_px=err.px,
        joint_median_deg=np.median(err.joint_deg, axis=0), seed=render.seed,
    )


def table(rows: list[BenchRow]) -> str:
    """The rows as a Markdown table."""
    head = ("| sequence | condition | size | method | frames | median 2D [px] | worst 2D [px] | median 3D [mm] "
            "| median angle [deg] | lost [%] | flagged [%] | drift [px/frame] | fps | peak memory [MB] |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    body = "".join(
        f"| {r.sequence} | {r.condition} | {r.size} | {r.method} | {r.frames} | {r.median_px:.2f} | {r.worst_px:.2f} "
        f"| {r.median_mm:.1f} | {r.median_deg:.1f} | {100 * r.lost_share:.0f} | {100 * r.flagged_share:.0f} "
        f"| {r.drift_px_per_frame:+.3f} | {r.fps:.1f} | {'-' if np.isnan(r.peak_mb) else f'{r.peak_mb:.0f}'} |\n"
        for r in rows
    )
    return head + body


def seed_table(rows: list[BenchRow]) -> str:
    """Rows of several renderings summarised per sequence, condition, size and method, as a Markdown table.

    A single rendering's figures owe much to its textures and noise (a limb lost or not), so a change is
    judged on many. Per group: the geometric mean of the renderings' medians, the arithmetic means of their
    mean and worst frames [px], and how many meet the core issue's bars (median <= 3 px, worst frame <= 10
    px, scaled by width / 320, and median 3D <= 80 mm); an "every sequence" row per condition, size and
    method pools them all. Runs from jittered starts (:func:`jittered`) count as renderings of their own.
    """
    groups: dict[tuple[str, str, str, str], list[BenchRow]] = {}
    for r in rows:
        name = r.sequence.removesuffix(f", jitter {r.jitter}").removesuffix(f", seed {r.seed}")
        for seq in (name, "every sequence"):
            groups.setdefault((seq, r.condition, r.size, r.method), []).append(r)
    head = ("| sequence | condition | size | method | renderings | median 2D, geometric mean [px] | mean 2D [px] "
            "| worst 2D, mean [px] | meeting the bars |\n|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for (seq, cond, size, method), rs in sorted(groups.items(), key=lambda kv: (kv[0][0] == "every sequence", kv[0])):
        unit = _width(size) / 320
        meet = sum(r.median_px <= 3 * unit and r.worst_px <= 10 * unit and r.median_mm <= 80 for r in rs)
        lines.append(f"| {seq} | {cond} | {size} | {method} | {len(rs)} "
                     f"| {_geometric_mean(np.array([r.median_px for r in rs])):.2f} "
                     f"| {float(np.mean([r.error_px.mean() for r in rs])):.2f} "
                     f"| {float(np.mean([r.worst_px for r in rs])):.2f} | {meet} |\n")
    return head + "".join(lines)


def joint_table(rows: list[BenchRow], joint_names: tuple[str, ...] | list[str]) -> str:
    """Each joint angle's error per method, as a Markdown table: which of the body's angles a user can trust.

    A cell is the median over the group's renderings of each rendering's median over frames of the angle's
    absolute error [deg]; a column is a method (with its condition and size when the rows hold more than one
    of either), and the last row is the same figure of the mean over joints (the main table's column).
    """
    groups: dict[tuple[str, str, str], list[BenchRow]] = {}
    for r in rows:
        if len(r.joint_median_deg) == len(joint_names):
            groups.setdefault((r.method, r.condition, r.size), []).append(r)
    if not groups:
        return ""
    one_setting = len({(c, s) for _, c, s in groups}) == 1
    keys = list(groups)
    labels = [m if one_setting else f"{m}, {c}, {s}" for m, c, s in keys]
    per_joint = [np.median([r.joint_median_deg for r in groups[k]], axis=0) for k in keys]
    overall = [float(np.median([r.median_deg for r in groups[k]])) for k in keys]
    n = [len(groups[k]) for k in keys]
    named = [lab if c == 1 else f"{lab}, {c} renderings" for lab, c in zip(labels, n, strict=True)]
    head = ("| joint angle [deg] | " + " | ".join(named) + " |\n"
            + "|---" * (len(keys) + 1) + "|\n")
    lines = [f"| {name} | " + " | ".join(f"{v[j]:.1f}" for v in per_joint) + " |\n"
             for j, name in enumerate(joint_names)]
    lines.append("| mean over joints | " + " | ".join(f"{v:.1f}" for v in overall) + " |\n")
    return head + "".join(lines)


def _width(size: str) -> int:
    """The width [px] of a row's frame size ("320x240")."""
    return int(size.split("x")[0])


def _geometric_mean(values: NDArray[np.float64]) -> float:
    """The geometric mean of ``values`` (N,), each floored at 1e-9 (a rendering tracked to rounding has 0)."""
    return float(np.exp(np.mean(np.log(np.maximum(values, 1e-9)))))


def variant_table(rows: list[BenchRow]) -> str:
    """Each variant's renderings against its method's on the same ones, as a Markdown table ('' without variants).

    A variant (:func:`variant_of`) and its method track the same renderings, so each rendering is a paired
    comparison: the table counts those where the variant's median and worst frame are lower and higher than
    the method's, per condition and size, with the geometric means of the medians and the means of the
    worst frames of both. Which way a handful of renderings go is chance as often as not (BENCHMARKS.md), so
    each count has the two-sided sign test's p-value beside it: the chance of a split at least that uneven
    if either were as likely to be lower (ties left out).
    """
    plain = {(r.sequence, r.condition, r.size, r.method): r for r in rows}
    groups: dict[tuple[str, str, str, str], list[tuple[BenchRow, BenchRow]]] = {}
    for r in rows:
        base, spec = split_variant(r.method)
        if spec and (r.sequence, r.condition, r.size, base) in plain:
            pair = (plain[(r.sequence, r.condition, r.size, base)], r)
            groups.setdefault((r.condition, r.size, base, spec), []).append(pair)
    if not groups:
        return ""
    head = ("| condition | size | method | variant | renderings | median 2D, geometric mean [px] | worst 2D, mean [px] "
            "| median lower / higher (p) | worst lower / higher (p) |\n|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for (cond, size, base, spec), pairs in sorted(groups.items()):
        a = np.array([[p.median_px, p.worst_px] for p, _ in pairs])
        b = np.array([[v.median_px, v.worst_px] for _, v in pairs])
        lines.append(f"| {cond} | {size} | {base} | {spec} | {len(pairs)} "
                     f"| {_geometric_mean(a[:, 0]):.2f} -> {_geometric_mean(b[:, 0]):.2f} "
                     f"| {a[:, 1].mean():.2f} -> {b[:, 1].mean():.2f} "
                     f"| {_split(b[:, 0], a[:, 0])} | {_split(b[:, 1], a[:, 1])} |\n")
    return head + "".join(lines)


def sign_test_p(lower: int, higher: int) -> float:
    """Two-sided sign test: the chance of a split of ``lower`` against ``higher`` at least this uneven at even odds."""
    from scipy.stats import binomtest

    n = lower + higher
    return 1.0 if n == 0 else float(binomtest(lower, n, 0.5).pvalue)


def _split(variant: NDArray[np.float64], base: NDArray[np.float64]) -> str:
    """'lower / higher (p)' of ``variant`` against ``base``, rendering by rendering."""
    lower, higher = int(np.sum(variant < base)), int(np.sum(variant > base))
    return f"{lower} / {higher} (p {sign_test_p(lower, higher):.2g})"


def plot_errors(rows: list[BenchRow], out_dir: Path) -> list[Path]:
    """One PNG per sequence: 2D error against frame, one line per method, one panel per condition and size."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for seq in dict.fromkeys(r.sequence for r in rows):
        fig = error_figure([r for r in rows if r.sequence == seq])
        path = out_dir / f"{seq}.png"
        fig.savefig(path, dpi=80)
        plt.close(fig)
        written.append(path)
    return written


def error_figure(rows: list[BenchRow]) -> Figure:
    """The matplotlib figure :func:`plot_errors` writes for one sequence's ``rows``.

    The error axis is logarithmic from :data:`PLOT_FLOOR_PX` up: frame 0 is the given pose, its error zero
    to rounding (1e-14 px), and a log axis reaching down to it squeezed every method's line into the top
    quarter of its panel. Each panel marks the lost threshold (:func:`lost_px`) dashed.
    """
    import matplotlib.pyplot as plt

    panels = list(dict.fromkeys((r.condition, r.size) for r in rows))
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.2 * len(panels)), squeeze=False, sharex=True)
    for ax, (cond, size) in zip(axes[:, 0], panels, strict=True):
        mine = [r for r in rows if (r.condition, r.size) == (cond, size)]
        for r in mine:
            ax.plot(r.error_px, label=r.method, lw=1)
        limit = lost_px(_width(size))
        ax.axhline(limit, color="grey", ls="--", lw=0.8, label=f"lost (> {limit:g} px)")
        ax.set_title(f"{rows[0].sequence}: {cond}, {size}", fontsize=9)
        ax.set_ylabel("2D error [px]")
        ax.set_yscale("log")
        top = max([float(np.max(r.error_px)) for r in mine if len(r.error_px)] + [limit])
        ax.set_ylim(PLOT_FLOOR_PX, 1.5 * top)
    axes[0, 0].legend(fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel("frame")
    fig.tight_layout()
    return fig


def memory_profile(n_frames: int, workdir: Path, sample_s: float = 0.5) -> dict[str, float]:
    """Peak and sampled resident memory of ``pintrack track`` on an ``n_frames`` video (a subprocess).

    The video is the procedural motion played forwards and backwards (so it stays continuous) and written
    as MPEG-4; the tracker's resident set is read from /proc while it runs.

    Returns:
        frames, peak_mb, and rss_mb at 10 %, 50 % and 100 % of the run's duration.
    """
    import json
    import subprocess
    import sys

    from pintrack.io import write_init
    from pintrack.viz.overlay import VideoWriter

    body = Body.from_urdf()
    motion = taichi_motion(body, 150)
    clip = list(frames(body, motion, RenderOptions()))
    cycle = clip + clip[-2:0:-1]
    video, init, out = workdir / "long.mp4", workdir / "init.json", workdir / "long.npz"
    with VideoWriter(video, 30.0, (320, 240)) as writer:
        for k in range(n_frames):
            writer.write(cycle[k % len(cycle)])
    write_init(init, Pose(motion.q[0], float(motion.scale[0])))
    proc = subprocess.Popen([sys.executable, "-m", "pintrack", "track", str(video), "--init", str(init),
                             "--out", str(out), "--quiet"])
    samples: list[tuple[float, float]] = []
    t0 = time.perf_counter()
    while proc.poll() is None:
        try:
            status = Path(f"/proc/{proc.pid}/status").read_text()
            rss = next(int(ln.split()[1]) for ln in status.splitlines() if ln.startswith("VmRSS")) / 1024
            samples.append((time.perf_counter() - t0, rss))
        except (FileNotFoundError, StopIteration, ProcessLookupError):
            pass
        time.sleep(sample_s)
    if proc.returncode != 0 or not samples:
        raise RuntimeError(f"tracking the long video failed (exit {proc.returncode})")
    total = samples[-1][0]

    def at(frac: float) -> float:
        return next(r for t, r in samples if t >= frac * total)

    result = {"frames": float(n_frames), "seconds": total, "peak_mb": max(r for _, r in samples),
              "rss_10pct_mb": at(0.1), "rss_50pct_mb": at(0.5), "rss_100pct_mb": samples[-1][1]}
    (workdir / "memory.json").write_text(json.dumps(result, indent=1))
    return result


REAL_POINTS = ("left_elbow", "right_elbow", "left_wrist", "right_wrist")


@dataclass(frozen=True)
class RealRow:
    """One method on one real clip, scored against a detector's landmarks (MediaPipe), not ground truth.

    Attributes:
        clip, method: labels; frames: number of frames.
        init_rms_px: RMS of the frame-0 keypoint fit [px].
        mean_sw: mean over later frames of the elbow and wrist error [shoulder widths].
        within_03: share of those points within 0.3 shoulder widths.
        static_mean_sw: mean error of holding the initial pose, for reference [shoulder widths].
        per_point_sw: (4,) mean error of each of ``REAL_POINTS`` [shoulder widths].
        fps: frames per second end to end (decoding and tracking; the fit is not timed).
    """

    clip: str
    method: str
    frames: int
    init_rms_px: float
    mean_sw: float
    within_03: float
    static_mean_sw: float
    per_point_sw: tuple[float, ...]
    fps: float


@dataclass(frozen=True)
class RealClip:
    """A real clip ready to be tracked: its detected landmarks and the initial pose fitted to frame 0's.

    Attributes:
        video: the clip's file.
        kmap: how the body's points map to the landmarks.
        track: the clip's landmarks on every frame.
        size: (width, height) of the frames [px].
        fit: the frame-0 fit (its pose is where every run starts).
    """

    video: Path
    kmap: KeypointMap
    track: KeypointTrack
    size: tuple[int, int]
    fit: KeypointFit


def real_clip(body: Body, video: Path, keypoints: Path, kmap_path: Path | None = None) -> RealClip:
    """Read a clip's landmarks and fit the initial pose to frame 0's, once for every method and start.

    Raises:
        KeypointError: the keypoint file has no such clip, or the body has no keypoint map.
        VideoError: the clip cannot be read.
    """
    from pintrack.io import VideoReader
    from pintrack.keypoint_fit import fit_keypoints
    from pintrack.keypoints import read_keypoint_map, read_keypoints

    kmap = read_keypoint_map(body, kmap_path)
    track = read_keypoints(keypoints, video.name)
    reader = VideoReader(video)  # opened for its size (and to fail here on an unreadable clip), read by each run
    size = (reader.width, reader.height)
    return RealClip(video, kmap, track, size, fit_keypoints(body, kmap, track.frame(0), *size))


def run_real(body: Body, clip: RealClip, method: str, settings: Mapping[str, Any] | None = None,
             jitter: int = 0) -> RealRow:
    """Track ``clip`` with ``method`` from its fitted initial pose, and score the elbows and wrists.

    With ``jitter`` = k > 0 the tracker starts from the k-th jittered copy of that pose (:func:`jittered`),
    and the row's clip is labelled so.

    Raises:
        VideoError: the clip cannot be read.
    """
    from pintrack.io import VideoReader
    from pintrack.metrics import shoulder_width_errors

    kmap, track, size, fit = clip.kmap, clip.track, clip.size, clip.fit
    tracker = make_tracker(method, body, jittered(fit.pose, jitter), settings)
    reader = VideoReader(clip.video)
    warm_up()
    t0 = time.perf_counter()
    results = list(tracker.track(reader))
    elapsed = time.perf_counter() - t0
    n = min(len(results), len(track))
    idx = [track.names.index(p) for p in REAL_POINTS]
    data = body.model.createData()
    proj = np.array([kmap.project(body, r.q, r.scale_px_per_m, size, REAL_POINTS, data) for r in results[:n]])
    held = np.broadcast_to(kmap.project(body, fit.pose.q, fit.pose.scale_px_per_m, size, REAL_POINTS, data),
                           proj.shape)
    ls, rs = track.names.index("left_shoulder"), track.names.index("right_shoulder")
    det = track.pixels[:n, idx]
    err = shoulder_width_errors(proj, det, track.pixels[:n, ls], track.pixels[:n, rs])[1:]
    static = shoulder_width_errors(held, det, track.pixels[:n, ls], track.pixels[:n, rs])[1:]
    return RealRow(
        clip=clip.video.name + (f", jitter {jitter}" if jitter else ""), method=method, frames=len(results),
        init_rms_px=fit.rms_px, mean_sw=float(err.mean()),
        within_03=float(np.mean(err <= 0.3)), static_mean_sw=float(static.mean()),
        per_point_sw=tuple(float(v) for v in err.mean(axis=0)), fps=len(results) / elapsed,
    )


def real_table(rows: list[RealRow]) -> str:
    """The real-video rows as a Markdown table."""
    head = ("| clip | method | frames | init RMS [px] | mean error [SW] | within 0.3 SW | held pose [SW] "
            "| l/r elbow, l/r wrist [SW] | fps |\n|---|---|---|---|---|---|---|---|---|\n")
    body = "".join(
        f"| {r.clip} | {r.method} | {r.frames} | {r.init_rms_px:.2f} | {r.mean_sw:.3f} | {100 * r.within_03:.1f} % | "
        f"{r.static_mean_sw:.3f} | {', '.join(f'{v:.2f}' for v in r.per_point_sw)} | {r.fps:.1f} |\n"
        for r in rows
    )
    return head + body
