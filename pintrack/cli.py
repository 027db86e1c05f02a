"""The ``pintrack`` command: subcommands that call the API; every error is one line and a non-zero exit."""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import signal
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pintrack.body import Body
from pintrack.errors import NameNotFoundError, OptionError, PintrackError
from pintrack.io import ResultLog, VideoReader, check_writable, read_init, read_result, result_arrays, write_result
from pintrack.kernels import warm_up
from pintrack.options import PRESETS, TrackerOptions
from pintrack.pose import Pose
from pintrack.tracker import Tracker

EXIT_ERROR = 2
EXIT_INTERRUPTED = 130
_MIN_SIDE_PX = 32  # the smallest frame side synth renders: the tracker's pyramid needs a few levels


def _progress(total: int | None, desc: str, enabled: bool = True):  # noqa: ANN202
    from tqdm import tqdm

    # into a log (not a terminal) a bar line every 5 s is plenty
    interval = 0.1 if sys.stderr.isatty() else 5.0
    return tqdm(total=total or None, desc=desc, unit="frame", file=sys.stderr, disable=not enabled, leave=False,
                mininterval=interval)


def _method(name: str, settings: list[str] | None = None) -> TrackerOptions:
    from pintrack.settings import parse_settings

    return dataclasses.replace(PRESETS[name](), **parse_settings(settings or []))


def _from_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` was raised by a Ctrl-C, the KeyboardInterrupt somewhere in its chain of causes.

    Numba, interrupted while it loads a compiled function from its cache, wraps the KeyboardInterrupt in
    SystemErrors, and the frames tracked so far must still be kept.
    """
    seen: set[int] = set()
    cause: BaseException | None = exc
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return False


def cmd_track(args: argparse.Namespace) -> int:
    """Track a video from an initial pose and write the result."""
    body = Body.from_urdf(args.body)
    pose = read_init(args.init, body)
    check_writable(args.out)
    video = VideoReader(args.video)
    tracker = Tracker(body, pose, _method(args.method, args.set))
    results = ResultLog()  # the numbers alone: a long video's results stay small
    live = None
    if args.preview:
        from pintrack.viz.live import LiveView

        live = LiveView(body)
        print(f"live preview at {live.url}", file=sys.stderr)
    interrupted = False
    failure: PintrackError | None = None
    bar = None  # started once frame 0 is accepted, so that a refused initial pose prints one line only
    try:
        for res in tracker.track(video):
            results.append(res)
            if live is not None:
                live.show(res.q)
            if bar is None:
                bar = _progress(video.frame_count, "tracking", not args.quiet)
            bar.update(1)
    except KeyboardInterrupt:
        interrupted = True
    except SystemError as exc:
        if not _from_interrupt(exc):
            raise
        interrupted = True
    except PintrackError as exc:  # a bad frame mid-stream: keep what came before it
        if not results:
            raise
        failure = exc
    finally:
        if bar is not None:
            bar.close()
    partial = interrupted or video.stopped_early or failure is not None
    write_result(args.out, body, results.arrays(video.fps, partial))
    if failure is not None:
        raise type(failure)(f"{failure}; kept the {len(results)} frames before it in {args.out} (marked partial)")
    if interrupted:
        print(f"pintrack: interrupted: wrote the {len(results)} frames tracked so far to {args.out} "
              "(marked partial)", file=sys.stderr)
        return EXIT_INTERRUPTED
    if video.stopped_early:
        print(f"pintrack: warning: the video stopped decoding after frame {len(results) - 1} of "
              f"{video.frame_count}; kept every pose up to there (marked partial)", file=sys.stderr)
        return 1
    print(f"tracked {len(results)} frames -> {args.out}", file=sys.stderr)
    return 0


def cmd_init(args: argparse.Namespace) -> int:
    """Fit the initial pose to frame 0's 2D keypoints and write INIT.json."""
    from pintrack.io import write_init
    from pintrack.keypoint_fit import FitOptions, fit_keypoints, write_proportions
    from pintrack.keypoints import keypoint_map_path, read_keypoint_map, read_keypoints

    body = Body.from_urdf(args.body)
    check_writable(args.out)
    if args.fit_proportions:
        check_writable(args.fit_proportions)
    video = VideoReader(args.video)
    kmap = read_keypoint_map(body, args.keypoint_map)
    track = read_keypoints(args.keypoints, args.clip or Path(args.video).name)
    options = FitOptions(proportions=bool(args.fit_proportions))
    fit = fit_keypoints(body, kmap, track.frame(args.frame), video.width, video.height, options)
    extra: dict[str, object] = {"keypoint_rms_px": fit.rms_px, "keypoints_used": list(fit.names)}
    if args.fit_proportions:
        src = Path(args.keypoint_map) if args.keypoint_map else keypoint_map_path(body)
        urdf = write_proportions(body, fit, args.fit_proportions, src)
        extra["body"] = str(urdf)
        print(f"wrote the body with the person's proportions to {urdf} (track with --body {urdf})", file=sys.stderr)
    write_init(args.out, fit.pose, **extra)
    worst = int(np.argmax(np.linalg.norm(fit.residual_px, axis=1)))
    print(f"fitted {len(fit.names)} keypoints: RMS {fit.rms_px:.2f} px (worst {fit.names[worst]} "
          f"{np.linalg.norm(fit.residual_px[worst]):.1f} px) -> {args.out}", file=sys.stderr)
    return 0


def _at_least(flag: str, value: int, low: int, unit: str = "") -> None:
    """Refuse a count or size given on the command line under its least useful value.

    Raises:
        OptionError: ``value`` is under ``low``.
    """
    if value < low:
        raise OptionError(f"{flag} {value} must be {low}{unit} or more")


def _motion(body: Body, spec: str, n_frames: int, speed: float):  # noqa: ANN202
    from pintrack.synth.motion import taichi_motion

    if spec == "taichi":
        return taichi_motion(body, n_frames, speed=speed)
    from pintrack.synth.bvh import read_bvh
    from pintrack.synth.retarget import retarget

    return retarget(body, read_bvh(spec), n_frames=n_frames, speed=speed, name=Path(spec).stem)


def cmd_synth(args: argparse.Namespace) -> int:
    """Render a ground-truth sequence."""
    from pintrack.synth.render import RenderOptions
    from pintrack.synth.sequence import write_sequence

    _at_least("--width", args.width, _MIN_SIDE_PX, " px")
    _at_least("--height", args.height, _MIN_SIDE_PX, " px")
    body = Body.from_urdf(args.body)
    motion = _motion(body, args.motion, args.frames, args.speed)
    paths = write_sequence(args.out, body, motion, RenderOptions(width=args.width, height=args.height))
    print(f"wrote {', '.join(str(p) for p in paths.values())}", file=sys.stderr)
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """Synthesise a Tai Chi-like sequence, track it, score it, write the overlay video and preview page."""
    from pintrack.metrics import frame_errors
    from pintrack.synth.motion import taichi_motion
    from pintrack.synth.render import RenderOptions
    from pintrack.synth.sequence import frames, write_sequence
    from pintrack.viz.overlay import VideoWriter, draw_pose
    from pintrack.viz.plot import plot_angles
    from pintrack.viz.preview import write_page

    out = Path(args.out)
    body = Body.from_urdf(args.body)
    motion = taichi_motion(body, args.frames)
    out.mkdir(parents=True, exist_ok=True)
    render = RenderOptions()
    print(f"rendering a {len(motion)}-frame Tai Chi-like performer (320x240, shading, moving background and "
          "camera, noise, JPEG) ...", file=sys.stderr)
    paths = write_sequence(out, body, motion, render)
    tracker = Tracker(body, read_init(paths["init"], body))
    compiled_s = warm_up()
    if compiled_s > 1.0:
        print(f"compiled the tracker's per-pixel loops in {compiled_s:.0f} s (once: they are cached)", file=sys.stderr)
    results = []
    bar = _progress(len(motion), "tracking")
    t0 = time.perf_counter()
    for res in tracker.track(VideoReader(paths["video"])):
        results.append(res)
        bar.update(1)
    elapsed = time.perf_counter() - t0
    bar.close()
    arrays = result_arrays(results, motion.fps)
    write_result(out / "result.npz", body, arrays)
    q, s = arrays["q"], arrays["scale"]
    err = frame_errors(body, motion.q, motion.scale, q, s, (render.width, render.height))
    print(f"tracked {len(results)} frames at {len(results) / elapsed:.1f} fps")
    print(f"2D error of joint and part centres: median {np.median(err.px):.2f} px, worst {err.px.max():.2f} px")
    print(f"root-relative 3D error: median {np.median(err.mm):.1f} mm; "
          f"joint angles: median {np.median(err.deg):.1f} deg")
    with VideoWriter(out / "overlay.mp4", motion.fps, (render.width, render.height)) as writer:
        for k, frame in enumerate(frames(body, motion, render)):
            writer.write(draw_pose(frame, body, q[k], float(s[k])))
    write_page(out / "preview.html", body, q, motion.fps)
    plot_angles(out / "angles.png", body, arrays, motion.fps)
    print(f"outputs in {out}/: video.mkv, init.json, truth.npz, result.npz, overlay.mp4, preview.html, angles.png")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Run the benchmark and print (or write) its Markdown table."""
    from pintrack.bench import (
        CONDITIONS,
        EXTRA_CONDITIONS,
        METHODS,
        TRACKER_METHODS,
        Rendering,
        joint_table,
        retargetable,
        run_renderings,
        seed_table,
        sequences,
        table,
        variant_of,
        variant_table,
    )
    from pintrack.settings import parse_settings

    if args.memory:  # 0: off
        _at_least("--memory", args.memory, 2)
        import tempfile

        from pintrack.bench import memory_profile

        with tempfile.TemporaryDirectory() as tmp:
            mem = memory_profile(args.memory, Path(tmp))
        print(f"| frames | seconds | peak RSS [MB] | RSS at 10 % [MB] | at 50 % [MB] | at 100 % [MB] |\n"
              f"|---|---|---|---|---|---|\n| {int(mem['frames'])} | {mem['seconds']:.0f} | {mem['peak_mb']:.0f} | "
              f"{mem['rss_10pct_mb']:.0f} | {mem['rss_50pct_mb']:.0f} | {mem['rss_100pct_mb']:.0f} |")
        return 0
    methods = args.methods.split(",")
    for m in methods:
        if m not in METHODS:
            raise NameNotFoundError("method", m, METHODS)
    settings = parse_settings(args.set or [])
    body = Body.from_urdf(args.body)
    variants = [variant_of(m, spec) for spec in args.variant for m in methods if m in TRACKER_METHODS]
    if args.variant and not variants:
        raise PintrackError("--variant needs one of the methods that run pintrack's tracker: "
                            + ", ".join(TRACKER_METHODS))
    for spec in ["", *args.variant]:  # a value out of range is refused before anything is rendered
        if settings or spec:
            changed = {**settings, **parse_settings(spec.split())}
            Tracker(body, Pose(body.neutral(), 100.0), dataclasses.replace(TrackerOptions(), **changed))
    methods += variants
    _at_least("--jitter", args.jitter, 0)
    _at_least("--jobs", args.jobs, 1)
    _at_least("--repeats", args.repeats, 1)
    _at_least("--frames", args.frames, 2)  # a drift is a line fitted over frames
    if args.video:
        if args.jobs != 1:
            print("pintrack: note: --jobs is for synthetic renderings; the real clips are tracked one at a time",
                  file=sys.stderr)
        return _bench_real(args, body, methods, settings)
    by_name = {c.name: c for c in (*CONDITIONS, *EXTRA_CONDITIONS)}
    names = [c.name for c in CONDITIONS] if args.conditions == "every" else args.conditions.split(",")
    for n in names:
        if n not in by_name:
            raise NameNotFoundError("condition", n, by_name)
    sizes = []
    for spec in args.sizes.split(","):
        try:
            w, h = (int(v) for v in spec.lower().split("x"))
        except ValueError:
            raise PintrackError(f"frame size {spec!r} must be WIDTHxHEIGHT, e.g. 320x240") from None
        _at_least("--sizes width", w, _MIN_SIDE_PX, " px")
        _at_least("--sizes height", h, _MIN_SIDE_PX, " px")
        sizes.append((w, h))
    seeds = _seeds(args.seeds)
    if args.jobs > 1:
        print(f"pintrack: note: with --jobs {args.jobs} the renderings share the cores: the fps column is not a "
              "speed figure", file=sys.stderr)
    mocap = Path(args.mocap) if args.mocap else None
    if mocap is not None and not mocap.is_dir():
        print(f"pintrack: note: mocap folder {str(mocap)!r} not found; procedural motion only", file=sys.stderr)
    elif mocap is not None and not retargetable(body):
        print("pintrack: note: BVH retargeting needs the default body's joints; procedural motion only",
              file=sys.stderr)
    renderings = []
    for w, h in sizes:
        for cname in names:
            cond = by_name[cname]
            for motion, seed in itertools.product(sequences(body, args.frames, mocap, cond, w), seeds):
                if args.body:  # say which body the row is about
                    motion = dataclasses.replace(motion, name=f"{motion.name} on {Path(args.body).stem}")
                if seeds != [0]:  # and which rendering
                    motion = dataclasses.replace(motion, name=f"{motion.name}, seed {seed}")
                renderings.append(Rendering(motion, dataclasses.replace(cond.render(w, h), seed=seed), cond.name))
    rows = []
    for done in run_renderings(body, args.body, renderings, tuple(methods), args.repeats, args.peak_memory, settings,
                               args.jitter, args.jobs):
        for row in done:
            print(f"{row.sequence:>10} {row.condition:>16} {row.size:>7} {row.method:>18}: median "
                  f"{row.median_px:.2f} px, worst {row.worst_px:.2f} px, {row.median_mm:.1f} mm, "
                  f"lost {100 * row.lost_share:.0f} %, {row.fps:.1f} fps", file=sys.stderr, flush=True)
            rows.append(row)
        if args.out:  # a long run keeps what it has measured so far
            Path(args.out).write_text(table(rows))
    if args.plots:
        from pintrack.bench import plot_errors

        plot_errors(rows, Path(args.plots))
    text = table(rows)
    if len(seeds) > 1 or args.jitter:
        text += "\n" + seed_table(rows)
    if variants:
        text += "\n" + variant_table(rows)
    if args.joints:
        text += "\n" + joint_table(rows, body.joint_names)
    if args.out:
        Path(args.out).write_text(text)
    print(text)
    return 0


def _seeds(spec: str) -> list[int]:
    """The render seeds of ``--seeds``: comma-separated integers and inclusive ranges, e.g. ``0,3,40-52``."""
    seeds: list[int] = []
    for part in spec.split(","):
        try:
            lo, _, hi = part.strip().partition("-")
            first, last = int(lo), int(hi) if hi else int(lo)
        except ValueError:
            first, last = 0, -1
        if first < 0 or last < first:
            raise PintrackError(f"seeds {spec!r} must be comma-separated integers or ranges, e.g. 0,1,2 or 40-52")
        seeds.extend(range(first, last + 1))
    return seeds


def _bench_real(args: argparse.Namespace, body: Body, methods: list[str], settings: dict[str, Any]) -> int:
    from pintrack.bench import real_clip, real_table, run_real
    from pintrack.errors import VideoError

    folder = Path(args.video)
    if not folder.is_dir():
        raise VideoError(f"video folder {str(folder)!r} not found")
    videos = sorted(folder.glob("*.mkv")) + sorted(folder.glob("*.mp4"))
    keypoints = Path(args.keypoints) if args.keypoints else folder / "mediapipe_landmarks.json"
    if not videos:
        raise VideoError(f"no .mkv or .mp4 videos in {str(folder)!r}")
    rows = []
    for video in videos:
        clip = real_clip(body, video, keypoints)
        for jitter, method in itertools.product(range(args.jitter + 1), methods):
            row = run_real(body, clip, method, settings=settings, jitter=jitter)
            print(f"{row.clip:>10} {row.method:>18}: mean {row.mean_sw:.3f} SW, {100 * row.within_03:.1f} % within "
                  f"0.3 SW (held pose {row.static_mean_sw:.3f}), init {row.init_rms_px:.2f} px, {row.fps:.1f} fps",
                  file=sys.stderr)
            rows.append(row)
    text = real_table(rows)
    if args.out:
        Path(args.out).write_text(text)
    print(text)
    return 0


def cmd_preview(args: argparse.Namespace) -> int:
    """Write a self-contained page that plays a result, or serve the live viewer."""
    from pintrack.viz.preview import serve, write_page

    body = Body.from_urdf(args.body)
    res = read_result(args.result)
    fps = _result_fps(res)
    if args.html:
        check_writable(args.html)
        write_page(args.html, body, res["q"], fps)
        print(f"wrote {args.html}", file=sys.stderr)
        return 0
    print(f"meshcat viewer at {serve(body, res['q'], fps)} (Ctrl-C to stop)")
    try:
        while True:
            time.sleep(1)
    except KeyboardInterrupt:
        return 0


def cmd_overlay(args: argparse.Namespace) -> int:
    """Draw a result's outlines and skeleton on the frames of its video."""
    from pintrack.viz.overlay import VideoWriter, draw_pose

    body = Body.from_urdf(args.body)
    res = read_result(args.result)
    check_writable(args.out)
    video = VideoReader(args.video)
    n_poses, drawn, more_frames = len(res["q"]), 0, False
    with VideoWriter(args.out, video.fps, (video.width, video.height)) as writer:
        for k, frame in enumerate(video):
            if k >= n_poses:
                more_frames = True
                break
            writer.write(draw_pose(frame, body, res["q"][k], float(res["scale"][k])))
            drawn += 1
    if more_frames or drawn < n_poses:  # a result of another video, or one cut short: say so, draw what pairs up
        print(f"pintrack: note: the result has {n_poses} poses and the video {'more' if more_frames else drawn} "
              f"frames: drew the first {drawn}", file=sys.stderr)
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


def _result_fps(res: dict[str, np.ndarray]) -> float:
    if "time_s" in res and len(res["time_s"]) > 1:
        return float(1.0 / np.median(np.diff(res["time_s"])))
    return 30.0


def cmd_export(args: argparse.Namespace) -> int:
    """Write a result as CSV, JSON or BVH."""
    from pintrack.export import export

    body = Body.from_urdf(args.body)
    res = read_result(args.result)
    text = export(body, res, args.format, _result_fps(res))
    out = args.out or str(Path(args.result).with_suffix(f".{args.format}"))
    check_writable(out)
    Path(out).write_text(text)
    print(f"wrote {out}", file=sys.stderr)
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    """Write a joint-angle plot (PNG) of a result."""
    from pintrack.viz.plot import plot_angles

    body = Body.from_urdf(args.body)
    res = read_result(args.result)
    check_writable(args.out)
    plot_angles(args.out, body, res, _result_fps(res))
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    p = argparse.ArgumentParser(prog="pintrack", description="Markerless monocular tracking of articulated motion.")
    sub = p.add_subparsers(dest="command", required=True)
    body_help = "body URDF (default: models/human28.urdf)"

    t = sub.add_parser("track", help="track a video from an initial pose")
    t.add_argument("video")
    t.add_argument("--init", required=True, help="initial pose JSON {q, scale}")
    t.add_argument("--out", required=True, help="result .npz")
    t.add_argument("--body", default=None, help=body_help)
    t.add_argument("--method", choices=list(PRESETS), default="pintrack",
                   help="pintrack (robust, coarse-to-fine, anchored); fast: the same with half the iterations "
                   "at full resolution (less accurate, not always faster); flow: pintrack started from dense "
                   "optical flow's prediction (for real video: fast limbs, plain clothes); paper: one linear solve "
                   "per frame")
    set_help = ("set a TrackerOptions field, e.g. --set recall=true --set gain_range=0.5,2 (repeatable; a "
                "later one wins; on top of the method's options)")
    t.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help=set_help)
    t.add_argument("--preview", action="store_true", help="show the pose live in the meshcat viewer")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.set_defaults(func=cmd_track)

    i = sub.add_parser("init", help="fit the initial pose to 2D keypoints (MediaPipe 33 or COCO 17)")
    i.add_argument("video")
    i.add_argument("--keypoints", required=True, help="keypoint JSON (MediaPipe or COCO layout)")
    i.add_argument("--out", required=True, help="initial pose JSON to write")
    i.add_argument("--body", default=None, help=body_help)
    i.add_argument("--clip", default=None, help="clip of a multi-clip keypoint file (default: the video's name)")
    i.add_argument("--frame", type=int, default=0, help="keypoint frame to fit (default: 0)")
    i.add_argument("--keypoint-map", default=None,
                   help="where each keypoint sits on the body (default: <urdf stem>.keypoints.json beside it)")
    i.add_argument("--fit-proportions", default=None, metavar="URDF",
                   help="also fit segment lengths to the person and write that body here (INIT.json is for it)")
    i.set_defaults(func=cmd_init)

    s = sub.add_parser("synth", help="render a synthetic performer with ground truth")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--motion", default="taichi", help="'taichi' (procedural) or a BVH file")
    s.add_argument("--frames", type=int, default=120)
    s.add_argument("--speed", type=float, default=1.0, help="time factor of the motion")
    s.add_argument("--width", type=int, default=320)
    s.add_argument("--height", type=int, default=240)
    s.add_argument("--body", default=None, help=body_help)
    s.set_defaults(func=cmd_synth)

    d = sub.add_parser("demo", help="synthesise, track and score a Tai Chi-like sequence")
    d.add_argument("--out", default="demo_out", help="output folder (default: demo_out)")
    d.add_argument("--frames", type=int, default=120)
    d.add_argument("--body", default=None, help=body_help)
    d.set_defaults(func=cmd_demo)

    b = sub.add_parser("bench", help="accuracy and speed on synthetic sequences, per method")
    b.add_argument("--frames", type=int, default=90)
    b.add_argument("--repeats", type=int, default=3, help="timing repeats (the median is reported)")
    b.add_argument("--mocap", default=None, help="folder of BVH clips to retarget (e.g. ../shared/data/mocap)")
    b.add_argument("--sizes", default="320x240", help="comma-separated frame sizes, e.g. 320x240,640x480")
    b.add_argument("--conditions", default="all",
                   help="comma-separated conditions, or 'every': all, clean, shading+noise, moving camera+bg, "
                   "lossy (JPEG 15), fast (2x), self-occlusion; and, outside 'every', plain clothes (one "
                   "sweater and trouser colour, bare hands, faint texture)")
    b.add_argument("--plots", default=None, metavar="DIR", help="also write a PNG of error against frame per "
                   "sequence here")
    b.add_argument("--peak-memory", action="store_true",
                   help="also trace each method's peak memory (one more untimed run each)")
    b.add_argument("--out", default=None, help="also write the Markdown table here")
    b.add_argument("--methods", default="pintrack,paper-single-solve,twist-torso,two-stage-dis,static",
                   help="comma-separated methods to compare")
    b.add_argument("--memory", type=int, default=0, metavar="N",
                   help="instead: resident memory of `pintrack track` on an N-frame video")
    b.add_argument("--video", default=None, metavar="DIR",
                   help="instead: real clips in DIR, initialised from and scored against their 2D landmarks")
    b.add_argument("--keypoints", default=None, help="with --video: the landmark JSON (default: "
                   "DIR/mediapipe_landmarks.json)")
    b.add_argument("--body", default=None, help=body_help)
    b.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help=set_help + "; applies to the methods that run pintrack's tracker, not two-stage-dis or static")
    b.add_argument("--variant", action="append", default=[], metavar="'NAME=VALUE ...'",
                   help="also run each method that runs pintrack's tracker with these TrackerOptions fields "
                   "(space-separated; repeatable, one variant each), and compare each variant with its method "
                   "rendering by rendering, e.g. --variant 'visibility_ahead=true' --variant 'seed=7'")
    b.add_argument("--jitter", type=int, default=0, metavar="N",
                   help="also track each rendering (or clip, with --video) from N copies of its initial pose "
                        "jittered by 1e-9 rad (a figure that moves with that is chance)")
    b.add_argument("--seeds", default="0", help="comma-separated render seeds or ranges, e.g. 0,1 or 40-52 "
                   "(textures, background, noise): each sequence is rendered and tracked once per seed, to see how "
                   "much a figure owes to one rendering")
    b.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="track N renderings at once, each in a process of its own: the same errors, sooner, but "
                   "the fps column is then not a speed figure (for seed sets)")
    b.add_argument("--joints", action="store_true",
                   help="also a table of each joint angle's error per method (the median over frames, then over "
                   "renderings): which angles to trust")
    b.set_defaults(func=cmd_bench)

    v = sub.add_parser("preview", help="play a result in meshcat (a self-contained page with --html)")
    v.add_argument("result")
    v.add_argument("--html", default=None, help="write this page instead of serving the live viewer")
    v.add_argument("--body", default=None, help=body_help)
    v.set_defaults(func=cmd_preview)

    o = sub.add_parser("overlay", help="draw a result's outlines and skeleton on its video")
    o.add_argument("video")
    o.add_argument("result")
    o.add_argument("--out", required=True, help="overlay video (.mp4)")
    o.add_argument("--body", default=None, help=body_help)
    o.set_defaults(func=cmd_overlay)

    e = sub.add_parser("export", help="write a result as CSV (angles in degrees), JSON or BVH")
    e.add_argument("result")
    e.add_argument("--format", required=True, help="csv, json or bvh")
    e.add_argument("--out", default=None, help="output file (default: the result's name with the format's suffix)")
    e.add_argument("--body", default=None, help=body_help)
    e.set_defaults(func=cmd_export)

    g = sub.add_parser("plot", help="write a joint-angle plot (PNG) of a result")
    g.add_argument("result")
    g.add_argument("--out", required=True, help="the .png to write")
    g.add_argument("--body", default=None, help=body_help)
    g.set_defaults(func=cmd_plot)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    # Ctrl-C must reach us as KeyboardInterrupt (and keep the frames tracked so far) even when started
    # from a shell or service that set SIGINT to be ignored
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.default_int_handler)
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except PintrackError as exc:
        print(f"pintrack: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("pintrack: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemError as exc:
        if not _from_interrupt(exc):
            raise
        print("pintrack: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
