from dataclasses import replace

import cv2
import numpy as np
import pinocchio as pin
import pytest
from conftest import taichi_pair

from pintrack.body import Body
from pintrack.errors import InitError, NameNotFoundError, VideoError
from pintrack.image import pyramid
from pintrack.metrics import FrameErrors, frame_errors
from pintrack.options import RECALL_TRIGGERS, TrackerOptions
from pintrack.pose import Pose
from pintrack.raster import interior_mask
from pintrack.synth.motion import Motion, taichi_motion
from pintrack.synth.render import RenderOptions
from pintrack.synth.sequence import frames
from pintrack.tracker import (
    FrameResult,
    Tracker,
    _joint_frames,
    _merged,
    _Template,
    _world_points,
)


def _scored(body: Body, motion: Motion, res: list[FrameResult], render: RenderOptions) -> FrameErrors:
    q = np.array([r.q for r in res])
    s = np.array([r.scale_px_per_m for r in res])
    return frame_errors(body, motion.q, motion.scale, q, s, (render.width, render.height))


def _track(body: Body, motion: Motion, render: RenderOptions, options: TrackerOptions | None = None):
    tracker = Tracker(body, Pose(motion.q[0], float(motion.scale[0])), options)
    res = list(tracker.track(frames(body, motion, render)))
    return res, _scored(body, motion, res, render)


def test_one_frame_pair_recovers_a_known_small_motion(body):
    pair = taichi_pair(body)  # a few pixels of motion
    res, err = _track(body, pair, RenderOptions(noise_sigma=0, jpeg_quality=0))
    static = frame_errors(body, pair.q, pair.scale, pair.q[[0, 0]], pair.scale[[0, 0]], (320, 240))
    assert static.px[1] > 1.0
    assert err.px[1] < 0.35 * static.px[1] and err.px[1] < 0.6
    assert np.array_equal(res[0].q, pair.q[0])


def test_more_full_resolution_iterations_carry_the_solve_further(body):
    """With one iteration per level the solve stops short of a known motion; more at full resolution finish it."""
    pair = taichi_pair(body)
    render = RenderOptions(noise_sigma=0, jpeg_quality=0)
    _, short = _track(body, pair, render, TrackerOptions(iterations=1, fine_iterations=0))
    _, more = _track(body, pair, render, TrackerOptions(iterations=1, fine_iterations=6))
    assert more.px[1] < 0.5 * short.px[1]
    assert TrackerOptions().fine_iterations > TrackerOptions.fast().iterations


def test_short_sequence_under_full_conditions(body):
    m = taichi_motion(body, 30)
    _, err = _track(body, m, RenderOptions())
    assert np.median(err.px) < 1.5 and err.px.max() < 3.0 and np.median(err.mm) < 40


def test_a_track_that_loses_its_performer_is_flagged_lost(body):
    m = taichi_motion(body, 12)
    clip = list(frames(body, m, RenderOptions()))
    # from frame 6 on the performer is gone: another seed's textures, the same motion
    other = list(frames(body, m, RenderOptions(seed=5)))
    tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])))
    res = [tracker.step(f) for f in clip[:6] + other[6:]]
    assert res[0].confidence == 1.0 and not any(r.lost for r in res[:6])
    assert min(r.confidence for r in res[1:6]) > 0.8
    assert all(r.lost for r in res[6:])
    # per part too: the torso, the largest part, agrees before the switch and not after it
    torso = body.part_index(body.root_link)
    assert res[5].part_confidence.shape == (len(body.parts),)
    # (shading alone still correlates a little: the same geometry under the same light)
    assert res[5].part_confidence[torso] > 0.8 > 0.6 > res[8].part_confidence[torso]


def test_the_first_frame_models_weight_scales_its_rows_not_its_pixel_count(body):
    """A light model (the flow preset weighs it 0.15) still scores every part the full-weight one scores."""
    m = taichi_motion(body, 4)
    full, _ = _track(body, m, RenderOptions(), TrackerOptions(keyframe_weight=1.0))
    light, err = _track(body, m, RenderOptions(), TrackerOptions(keyframe_weight=0.05))
    seen = np.isfinite(full[-1].part_confidence)
    assert seen.sum() >= len(body.parts) - 2
    assert np.array_equal(np.isfinite(light[-1].part_confidence), seen)
    assert light[-1].confidence > 0.8 and err.px.max() < 1.5


def test_the_flow_started_tracker_tracks_a_short_sequence(body):
    m = taichi_motion(body, 20)
    _, err = _track(body, m, RenderOptions(), TrackerOptions.flow())
    assert np.median(err.px) < 2.0 and err.px.max() < 4.0


def test_tracking_through_the_shoulder_singularity(body):
    n = 30
    m = taichi_motion(body, n)
    q = m.q.copy()
    ia = 7 + body.joint_index("left_shoulder_abduction")
    q[:, ia] = np.linspace(1.25, 1.85, n)  # through 90 degrees, the gimbal of flexion-abduction-rotation
    q[:, 7 + body.joint_index("left_shoulder_flexion")] = 0.5
    motion = Motion(q=q, scale=m.scale, fps=30, name="singular")
    _, err = _track(body, motion, RenderOptions(noise_sigma=0, jpeg_quality=0))
    assert err.px.max() < 3.0


# The light fitted to the first frame's shading, with its turn rate in the normal equations (the default on
# shaded frames), catches the fast kick below with the plain solve and brings back an arm set 60 degrees
# off; the restarts and the sweep are tested with the light learnt from the frames, named here so that
# their scenarios are not made moot.
_LIGHT_FROM_FRAMES = {"first_light": False, "relight_jacobian": False}


def _kick(body: Body, n: int, deg_per_frame: float) -> Motion:
    """Tai Chi with the left knee bending at a constant, fast rate from frame 2 on (clipped at its limit)."""
    m = taichi_motion(body, n)
    q = m.q.copy()
    knee = 7 + body.joint_index("left_knee_flexion")
    q[:, knee] += np.radians(deg_per_frame) * np.maximum(np.arange(n) - 2, 0)
    return Motion(q=np.array([body.clip(x) for x in q]), scale=m.scale, fps=30, name="kick")


@pytest.mark.parametrize("restarts", [("velocity",), ("velocity", "flow")])
def test_a_fast_limb_is_caught_by_the_restart_from_its_velocity(body, restarts):
    kick = _kick(body, 14, 18.0)  # the calf centre moves up to 7 px a frame, the ankle twice that
    _, err = _track(body, kick, RenderOptions(), TrackerOptions(restarts=restarts, **_LIGHT_FROM_FRAMES))
    _, stuck = _track(body, kick, RenderOptions(), TrackerOptions(restarts=(), **_LIGHT_FROM_FRAMES))
    assert err.px.max() < 1.0
    assert stuck.px[-1] > 1.5 * err.px[-1]


def test_the_light_from_the_first_frame_catches_a_fast_kick_that_the_learnt_light_loses(body):
    kick = _kick(body, 14, 18.0)
    options = TrackerOptions(restarts=(), first_light=True, relight_jacobian=True)
    _, lit = _track(body, kick, RenderOptions(), options)
    _, learnt = _track(body, kick, RenderOptions(), TrackerOptions(restarts=(), **_LIGHT_FROM_FRAMES))
    assert lit.px.max() < 1.0
    assert learnt.px[-1] > 1.5 * lit.px[-1]


@pytest.mark.parametrize("seed", [0, 1])
def test_an_unshaded_first_frame_is_tracked_as_without_the_first_frame_light(body, seed):
    """The light fitted to an unshaded frame is weak (texture read as shading): the tracker takes the frame as
    unshaded and tracks as with ``first_light`` and ``relight_jacobian`` off, to the bit. A shaded frame's
    light is strong, and is taken."""
    m = taichi_motion(body, 6)
    flat = RenderOptions(shading=False, seed=seed)
    tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])))
    gated = [r.q for r in tracker.track(frames(body, m, flat))]
    assert not tracker.shaded
    off = Tracker(body, Pose(m.q[0], float(m.scale[0])), TrackerOptions(**_LIGHT_FROM_FRAMES))
    assert np.array_equal(np.array(gated), np.array([r.q for r in off.track(frames(body, m, flat))]))
    lit = Tracker(body, Pose(m.q[0], float(m.scale[0])))
    lit.step(next(iter(frames(body, m, RenderOptions(seed=seed)))))
    assert lit.shaded and np.linalg.norm(lit._light) > 1.5 * lit.options.min_first_light


def test_the_plain_flow_restart_fits_the_frames_one_dense_flow_without_weights(body, monkeypatch):
    """Restarted on every frame, the flow preset with the ``plain-flow`` start computes one DIS flow a frame
    and fits it twice: robustly for the frame's start, by plain least squares for the restart. It tracks a
    short sequence as the flow preset does."""
    import pintrack.tracker as tracker_module

    reweights: list[int] = []
    fit = tracker_module.flow_step
    monkeypatch.setattr(tracker_module, "flow_step", lambda *a: reweights.append(a[8]) or fit(*a))
    flows: list[int] = []
    create = cv2.DISOpticalFlow_create

    class Counted:
        def __init__(self, dis):
            self.dis = dis

        def calc(self, *args):
            flows.append(1)
            return self.dis.calc(*args)

    monkeypatch.setattr(cv2, "DISOpticalFlow_create", lambda preset: Counted(create(preset)))
    m = taichi_motion(body, 10)
    options = replace(TrackerOptions.flow(), restarts=("velocity", "plain-flow"), restart_drop=-2.0)
    _, err = _track(body, m, RenderOptions(), options)
    # no restart on the first tracked frame: there is no velocity yet, and the restarts run together
    assert len(flows) == 9 and reweights == [3] + [3, 1] * 8
    assert np.median(err.px) < 2.0 and err.px.max() < 4.0


def test_a_restart_takes_each_limb_from_the_solution_that_fits_it(body, monkeypatch):
    """The plain solve keeps the still right arm but loses the kicking knee; the restart's start is
    scripted to have the knee right and the right arm 25 degrees off. Each solution is wrong in one limb,
    so the whole-body cost can only choose which; the chains assemble both right limbs."""
    kick = _kick(body, 14, 18.0)
    arm = next(c for c in body.chains if c.name.startswith("right_shoulder"))

    def knee_right_arm_off(self: Tracker, before: Pose, last: Pose) -> Pose:
        q = kick.q[self._index].copy()
        q[list(arm.q_index)] += np.radians(25.0)
        return Pose(body.clip(q), float(kick.scale[self._index]))

    monkeypatch.setattr(Tracker, "_extrapolated", knee_right_arm_off)
    _, err = _track(body, kick, RenderOptions(), TrackerOptions(**_LIGHT_FROM_FRAMES))
    _, whole = _track(body, kick, RenderOptions(), TrackerOptions(restart_chains=False, **_LIGHT_FROM_FRAMES))
    assert err.px.max() < 1.0
    assert whole.px[-1] > 2.0 * err.px[-1]


@pytest.mark.parametrize("trigger", RECALL_TRIGGERS)
def test_a_limb_thrown_off_its_pixels_is_recalled_to_its_remembered_angles(body, trigger):
    """At frame 8 the tracker's left arm is thrown 45 degrees off (as a limb that slipped): its parts no
    longer agree with the first-frame model and its pixels move with the background, the angles it kept
    while neither was so are solved from again, and the arm is back at once. Without the recall neither
    the plain solve nor the velocity restart (which extrapolates from the wrong arm) finds it again."""
    m = taichi_motion(body, 14)
    render = RenderOptions()
    clip = list(frames(body, m, render))
    arm = next(c for c in body.chains if c.name.startswith("left_shoulder"))

    def track(recall: bool) -> np.ndarray:
        tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])), TrackerOptions(recall=recall, recall_trigger=trigger))
        res = []
        for k, frame in enumerate(clip):
            if k == 8:
                q = tracker.pose.q.copy()
                q[list(arm.q_index)] += np.radians(45.0)
                tracker.pose = Pose(body.clip(q), tracker.pose.scale_px_per_m)
            res.append(tracker.step(frame))
        return _scored(body, m, res, render).px

    recalled, lost = track(True), track(False)
    assert recalled.max() < 1.0
    assert lost[8:].min() > 5.0 * recalled[8:].max()


def _blas_threads() -> list[int]:
    from threadpoolctl import threadpool_info

    return [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]


@pytest.mark.parametrize(("limit", "during"), [(1, 1), (0, 3)])
def test_a_step_runs_the_blas_on_the_threads_asked_for_and_restores_them(body, monkeypatch, limit, during):
    from threadpoolctl import threadpool_limits

    m = taichi_motion(body, 2)
    video = list(frames(body, m, RenderOptions()))
    tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])), TrackerOptions(blas_threads=limit))
    inner = tracker._step
    seen: list[list[int]] = []

    def spy(frame):
        seen.append(_blas_threads())
        return inner(frame)

    monkeypatch.setattr(tracker, "_step", spy)
    with threadpool_limits(limits=3, user_api="blas"):  # the caller's setting (0: left as it is)
        for frame in video:
            tracker.step(frame)
        after = _blas_threads()
    assert seen and all(t == [during] * len(t) for t in seen) and seen[0]
    assert after == [3] * len(after)


def test_bad_initial_pose_and_frame_size_are_refused(body):
    q = body.neutral()
    with pytest.raises(InitError, match="positive"):
        Tracker(body, Pose(q, -1.0))
    with pytest.raises(InitError, match="values"):
        Tracker(body, Pose(q[:10], 100.0))
    bad = q.copy()
    bad[8] = np.nan
    with pytest.raises(InitError, match="NaN"):
        Tracker(body, Pose(bad, 100.0))
    with pytest.raises(InitError, match=r"gain_range \(1.2, 2.0\) must hold 1"):
        Tracker(body, Pose(q, 100.0), TrackerOptions(gain_range=(1.2, 2.0)))
    tr = Tracker(body, Pose(q, 100.0))
    tr.step(np.zeros((240, 320, 3), np.uint8))
    with pytest.raises(VideoError, match="began at 320x240"):
        tr.step(np.zeros((200, 320, 3), np.uint8))


def test_parts_below_the_picture_are_held_and_the_rest_is_tracked(body):
    m = taichi_motion(body, 16, scale_px_per_m=220.0)  # close up: the legs leave the 320x240 picture
    m = Motion(q=m.q.copy(), scale=m.scale, fps=m.fps, name="close")
    m.q[:, 1] += 0.5  # the camera looks at the chest: the hips at the bottom edge, knees and calves below it
    res, err = _track(body, m, RenderOptions())
    legs = [body.joint_index(n) for n in body.joint_names if "knee" in n]
    q = np.array([r.q for r in res])
    assert np.all(np.isfinite(q))
    assert np.max(np.abs(q[:, 7:][:, legs] - q[0, 7:][legs])) < 0.2  # no pixels: held, not flung
    held = frame_errors(body, m.q, m.scale, np.repeat(m.q[:1], len(m), 0), np.repeat(m.scale[:1], len(m)), (320, 240))
    assert held.px[-1] > 3.0 and err.px[-1] < 0.5 * held.px[-1]


def test_template_points_are_placed_alike_grouped_by_part_or_not(body):
    """The per-part product (pixels grouped by part) and the per-pixel gather give the same camera points."""
    rng = np.random.default_rng(3)
    data = body.model.createData()
    m = taichi_motion(body, 5)
    body.part_poses(m.q[4], data)
    frames_ = _joint_frames(body, data)
    n = 500
    part = np.sort(rng.integers(0, len(body.parts), n))
    local = rng.normal(0, 0.1, (n, 3))

    def tpl(p, x):
        return _Template(part=p, local=x, value=np.zeros(len(p)), grad=np.zeros((len(p), 2)), weight=np.ones(len(p)))

    grouped = _world_points(frames_, tpl(part, local))
    shuffle = rng.permutation(n)
    scattered = _world_points(frames_, tpl(part[shuffle], local[shuffle]))
    assert np.allclose(grouped[shuffle], scattered, atol=1e-12)
    k = int(part[0])
    joint = data.oMi[body.parts[k].joint_id]
    assert np.allclose(grouped[0], joint.rotation @ local[0] + joint.translation, atol=1e-12)


def _turning(body: Body, n: int, deg_per_frame: float) -> Motion:
    """Tai Chi's first pose held while the whole body turns about its vertical axis at a constant rate."""
    m = taichi_motion(body, 1)
    q = np.repeat(m.q[:1], n, axis=0)
    for k in range(n):
        turn = pin.Quaternion(pin.AngleAxis(np.radians(deg_per_frame * k), np.array([0.0, 0.0, 1.0])))
        root = pin.Quaternion(q[k, 6], q[k, 3], q[k, 4], q[k, 5]) * turn
        q[k, 3:7] = root.coeffs()
    return Motion(q=q, scale=np.repeat(m.scale[:1], n), fps=30, name="turning")


def test_template_normals_are_the_rasters_at_their_pixels(body):
    m = taichi_motion(body, 3)
    first = next(iter(frames(body, m, RenderOptions())))
    pose = Pose(m.q[2], float(m.scale[2]))
    tracker = Tracker(body, pose)
    tracker.step(first)
    ras = tracker._raster(0, pose)
    tpl = tracker._template(pyramid(np.asarray(first), 1)[0], 0, pose, ras)
    uv = tracker._camera(0, pose).project(_world_points(_joint_frames(body, tracker._data), tpl))
    cols, rows = np.floor(uv[:, 0]).astype(int), np.floor(uv[:, 1]).astype(int)
    assert len(tpl.part) > 1000 and np.array_equal(ras.part_id[rows, cols], tpl.part)
    assert np.allclose(tpl.normal_cam[:, 2], ras.normal_z[rows, cols], atol=1e-5)
    assert np.allclose(np.linalg.norm(tpl.normal_cam, axis=1), 1.0)


def test_the_fitted_light_relights_the_first_frame_model_after_a_turn(body):
    """At the true pose 40 degrees into a turn, the first-frame model relit by the light the tracker fits
    matches the frame far better than its gain and offset per part alone can make it."""
    m = _turning(body, 21, 2.0)
    video = list(frames(body, m, RenderOptions(noise_sigma=0, jpeg_quality=0)))
    pose = Pose(m.q[20], float(m.scale[20]))
    rms = {}
    for lighting in (False, True):
        tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])), TrackerOptions(lighting=lighting))
        tracker.step(video[0])
        assert tracker._keys is not None
        level = pyramid(np.asarray(video[20]), 1)[0]
        key = _merged([tracker._visible(tracker._keys[0], 0, pose, tracker._raster(0, pose))], len(body.parts))
        for _ in range(24 if lighting else 0):  # fitted once a frame, held by a prior: settle as over frames
            tracker._light = tracker._fit_light(level, key, pose)
        rms[lighting] = tracker._evaluate(level, 0, pose, key, []).stats[0]
    assert rms[True] < 0.65 * rms[False]


def _shown(tracker: Tracker, tpl: _Template, pose: Pose, ras) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Which of ``tpl``'s pixels the raster ``ras`` at ``pose`` shows (own part, depth within 3 cm), written out
    independently of ``Tracker._visible``; and their (clamped) rows and columns. Leaves the kinematics at ``pose``."""
    tracker.body.part_poses(pose.q, tracker._data)
    pts = _world_points(_joint_frames(tracker.body, tracker._data), tpl)
    uv = tracker._camera(0, pose).project(pts)
    cols, rows = np.floor(uv[:, 0]).astype(int), np.floor(uv[:, 1]).astype(int)
    inside = (cols >= 0) & (rows >= 0) & (cols < ras.part_id.shape[1]) & (rows < ras.part_id.shape[0])
    cols, rows = np.where(inside, cols, 0), np.where(inside, rows, 0)
    shown = inside & (ras.part_id[rows, cols] == tpl.part) & (np.abs(ras.points[rows, cols, 2] - pts[:, 2]) < 0.03)
    return shown, rows, cols


def test_the_first_frame_model_counts_only_the_pixels_a_fresh_template_would_take(body):
    """40 degrees into a turn, at the true pose, the model's counted pixels face the camera and lie inside
    their parts' silhouettes, weighing no more than they face now; the pixels left out (at the parts' edges,
    turned to a grazing angle, though not hidden) fit the frame far worse than those kept (rendered without
    shading, so that what is left of the residual is the texture's resampling)."""
    m = _turning(body, 21, 2.0)
    video = list(frames(body, m, RenderOptions(noise_sigma=0, jpeg_quality=0, shading=False)))
    tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])), TrackerOptions(keyframe_like_template=True))
    tracker.step(video[0])
    assert tracker._keys is not None
    model = tracker._keys[0]
    pose = Pose(m.q[20], float(m.scale[20]))
    ras = tracker._raster(0, pose)
    seen = tracker._visible(model, 0, pose, ras)
    unhidden, rows, cols = _shown(tracker, model, pose, ras)
    counted = seen.weight > 0
    facing_now = -ras.normal_z[rows, cols]
    assert np.all(unhidden[counted])
    assert np.all(facing_now[counted] > tracker.options.min_facing)
    assert np.all(interior_mask(ras.part_id, 1)[rows, cols][counted])
    assert np.all(seen.weight <= np.minimum(model.weight, np.clip(facing_now, 0, None)) + 1e-12)
    left_out = unhidden & ~counted
    assert 0.05 * counted.sum() < left_out.sum() < counted.sum()
    level = pyramid(np.asarray(video[20]), 1)[0]
    tracker._light = np.zeros(3)
    rms = [tracker._evaluate(level, 0, pose, _merged([replace(model, weight=model.weight * sel)], len(body.parts)),
                             []).stats[0] for sel in (counted, left_out)]
    assert rms[0] < 0.5 * rms[1]  # measured: 3.0 against 10.4 grey levels


def test_a_whole_body_turn_is_tracked_closer_with_the_light_fitted(body):
    """Turning from the light, each part brightens on one side as it darkens on the other; without the light
    the solve takes that up as a roll of the limbs (measured: 1.23 / 1.50 px median without, 1.04 / 1.03
    with, on these two renderings)."""
    m = _turning(body, 30, 2.0)
    medians = {False: 0.0, True: 0.0}
    for seed in (0, 1):
        for lighting in medians:
            _, err = _track(body, m, RenderOptions(seed=seed), TrackerOptions(lighting=lighting))
            medians[lighting] += float(np.median(err.px))
    assert medians[True] < 0.85 * medians[False]


def test_last_frame_pixels_that_moved_with_the_background_are_counted_by_part(body):
    """A limb tracked onto the background: its last-frame pixels moved as the background did, the still
    body's as the body did, so the share counts the one and not the other."""
    m = taichi_motion(body, 1)
    still = Motion(q=np.repeat(m.q[:1], 3, axis=0), scale=np.repeat(m.scale[:1], 3), fps=30, name="still")
    video = list(frames(body, still, RenderOptions(background_speed_px=3.0, noise_sigma=0, jpeg_quality=0)))
    right_arm = next(c for c in body.chains if body.parts[c.parts[0]].name == "right_upper_arm")
    off = m.q[0].copy()
    off[right_arm.q_index[1]] += np.radians(70.0)  # abducted out over the background
    pose = Pose(body.clip(off), float(m.scale[0]))
    tracker = Tracker(body, pose, TrackerOptions(recall=True, recall_trigger="background"))
    for frame in video[:2]:
        tracker.step(frame)
    assert tracker._bg_shift is not None and np.allclose(tracker._bg_shift, (-3.0, -2.88), atol=0.2)
    tracker.pose = tracker._prev_pose = pose  # held at the slipped pose over both frames
    assert tracker._prev is not None
    share = tracker._background_share(tracker._template(tracker._prev[0], 0, pose))
    by_name = dict(zip([p.name for p in body.parts], share, strict=True))
    assert by_name["right_forearm"] > 0.6 and by_name["right_hand"] > 0.6
    for name in ("torso", "head", "left_thigh", "right_thigh", "left_calf", "right_calf"):
        assert by_name[name] < 0.05


def test_a_limb_that_jumped_beyond_the_solves_reach_is_searched_for_and_found(body):
    """From frame 6 the left arm is 50 degrees further out and its elbow bent 35 more (a swing faster than
    any frame rate follows: the hand jumps some 25 px). The solve cannot reach it and the recalled angles
    are the old ones; once the arm's pixels are seen to move with the background (frame 7) it is searched
    for by its appearance and found, where without the search it stays lost. The search samples at
    random (``seed``) and, as ``tests/test_search.py`` has it, finds this arm on about half its draws or
    more: so at least two of four seeds find it at frame 7."""
    m = taichi_motion(body, 14)
    arm = next(c for c in body.chains if c.name.startswith("left_shoulder"))
    idx = list(arm.q_index)
    q = m.q.copy()
    q[6:, idx[1]] += np.radians(50.0)
    q[6:, idx[3]] += np.radians(35.0)
    jump = Motion(q=np.array([body.clip(x) for x in q]), scale=m.scale, fps=30, name="jump")
    found = [_track(body, jump, RenderOptions(), TrackerOptions(seed=seed))[1] for seed in range(4)]
    _, lost = _track(body, jump, RenderOptions(), TrackerOptions(search=False))
    assert TrackerOptions().search
    assert all(f.px[:6].max() < 1.0 for f in found)
    hits = [f for f in found if f.px[8:].max() < 1.5]
    assert len(hits) >= 2
    assert lost.px[8:].min() > 2.5 * max(f.px[8:].max() for f in hits)


@pytest.mark.parametrize("every", [0, 2])
def test_a_limb_lost_where_the_background_test_cannot_see_it_is_found_by_the_sweep(body, every):
    """After frame 5 the tracker's left arm is swung 60 degrees back at the shoulder, and that is what it
    remembers of the arm too. Over a still background the arm's pixels cannot be seen to move with it, so
    the arm is never marked lost, and with the velocity restarts off nothing else brings it back: it stays
    off. The sweep searches it anyway (``sweep_every``) and finds it."""
    m = taichi_motion(body, 16)
    render = RenderOptions(background_speed_px=0.0)
    arm = next(c for c in body.chains if c.name.startswith("left_shoulder"))
    idx = list(arm.q_index)
    tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])),
                      TrackerOptions(restarts=(), sweep_every=every, **_LIGHT_FROM_FRAMES))
    res = []
    for k, frame in enumerate(frames(body, m, render)):
        result = tracker.step(frame)
        if k == 5:
            q = tracker.pose.q.copy()
            q[idx[0]] -= np.radians(60.0)
            tracker.pose = tracker._prev_pose = Pose(body.clip(q), tracker.pose.scale_px_per_m)
            tracker._memory[body.chains.index(arm)] = tracker.pose.q[idx].copy()
            result = replace(result, q=tracker.pose.q.copy())
        res.append(result)
    err = _scored(body, m, res, render)
    assert err.px[:5].max() < 0.5
    if every:
        assert err.px[9:].max() < 1.0
    else:
        assert err.px[9:].min() > 3.0
        assert tracker._search_frame[body.chains.index(arm)] < 0  # never marked lost, so never searched


def test_a_sweep_of_parts_the_body_lacks_is_refused_with_the_limbs_parts(body):
    with pytest.raises(NameNotFoundError, match=r"sweep part 'wing' not in \[left_thigh, left_calf, left_upper_arm"):
        Tracker(body, Pose(body.neutral(), 100.0), TrackerOptions(sweep_every=5, sweep_parts=("wing",)))
    Tracker(body, Pose(body.neutral(), 100.0), TrackerOptions(sweep_every=0, sweep_parts=("wing",)))  # no sweep


def test_a_body_that_names_no_hands_is_not_swept_by_default(body, tmp_path):
    """The default sweep looks for the arms by their hands' names; a body of the user's that calls them
    otherwise tracks unswept rather than failing, and the sweep can be pointed at its names."""
    import shutil

    from pintrack.body import default_body_path

    shutil.copytree(default_body_path().parent / "meshes", tmp_path / "meshes")
    urdf = tmp_path / "paws.urdf"
    urdf.write_text(default_body_path().read_text().replace("_hand", "_paw"))
    paws = Body.from_urdf(urdf)
    assert Tracker(paws, Pose(paws.neutral(), 100.0))._sweep_chains == []
    arms = [i for i, c in enumerate(paws.chains) if c.name.split("_")[1] == "shoulder"]
    assert Tracker(paws, Pose(paws.neutral(), 100.0), TrackerOptions(sweep_parts=("paw",)))._sweep_chains == arms
    assert Tracker(body, Pose(body.neutral(), 100.0))._sweep_chains == arms


def test_the_sweep_searches_each_of_its_chains_in_turn(body, monkeypatch):
    """The sweep's chains are the arms (``sweep_parts``): each is searched every ``sweep_every`` frames,
    the two half a period apart, though neither is marked lost."""
    searched: list[tuple[int, list[int]]] = []
    original = Tracker._searched

    def spy(self: Tracker, img, pose: Pose, chains: list[int]) -> Pose:
        searched.append((self._index, list(chains)))
        return original(self, img, pose, chains)

    monkeypatch.setattr(Tracker, "_searched", spy)
    m = taichi_motion(body, 12)
    tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])), TrackerOptions(sweep_every=6, search_every=1))
    arms = [i for i, c in enumerate(body.chains) if c.name.split("_")[1] == "shoulder"]
    assert tracker._sweep_chains == arms
    for frame in frames(body, m, RenderOptions()):
        tracker.step(frame)
    # nothing is lost on this clip, so every search is the sweep's: the right arm at 3 and 9, the left at 6
    assert searched == [(3, [arms[1]]), (6, [arms[0]]), (9, [arms[1]])]


def test_the_trackers_background_mosaic_tells_the_performer_from_the_moving_background(body):
    """With ``search_coverage`` on, the tracker gathers the background behind a performer it tracks well;
    predicted into the next frame (background drifting, camera panning), the mosaic's evidence is of
    background on almost all the pixels the body leaves free, and of foreground on most of the body's."""
    from pintrack.camera import Camera
    from pintrack.raster import rasterize

    m = taichi_motion(body, 12)
    render = RenderOptions(background_speed_px=2.0)
    video = list(frames(body, m, render))
    tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])), TrackerOptions(search_coverage=1.0))
    for frame in video:
        tracker.step(frame)  # the last step wrote the frame before it, and moved on to the last frame
    assert tracker._mosaic is not None
    last = pyramid(video[-1], 1)[0].stack[:, :, 0]
    evidence = tracker._mosaic.foreground(last)
    semi = np.array([p.semi_axes for p in body.parts])
    ras = rasterize(Camera(render.width, render.height, float(m.scale[-1])), *body.part_poses(m.q[-1]), semi)
    seen_body = cv2.dilate((ras.part_id >= 0).astype(np.uint8), np.ones((9, 9), np.uint8)) > 0
    free = ~seen_body & (evidence != 0)
    assert np.mean(free) > 0.5 and np.mean(evidence[free] == -1.0) > 0.95
    on_body = cv2.erode((ras.part_id >= 0).astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    assert np.mean(evidence[on_body] > 0) > 0.5 and np.mean(evidence[on_body] == -1.0) < 0.3


def test_a_restart_takes_a_lost_limbs_angles_from_the_solution_that_covers_the_foreground(body):
    """Where a lost arm's pixels have no say (its template weights zeroed), the photometric cost cannot tell
    its true placement from one swung out over the background and keeps the cheaper solution's; the
    foreground the arm covers, judged against the tracker's background mosaic, puts it back, whichever of
    the two solutions comes first."""
    m = taichi_motion(body, 12)
    video = list(frames(body, m, RenderOptions(background_speed_px=2.0)))
    tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])), TrackerOptions())
    for frame in video:
        tracker.step(frame)
    assert tracker._prev is not None and tracker._prev2 is not None
    # the mosaic is aligned to the last frame: that frame, solved from the one before it, is the test's
    pyr = tracker._prev[:1]
    arm_index = next(i for i, c in enumerate(body.chains) if c.name.startswith("left_shoulder"))
    arm = body.chains[arm_index]
    tpl = _merged([tracker._template(tracker._prev2[0], 0, Pose(m.q[-2], float(m.scale[-2])))], len(body.parts))
    tpl = replace(tpl, weight=tpl.weight * ~np.isin(tpl.part, arm.parts))
    true = Pose(m.q[-1], float(m.scale[-1]))
    off = m.q[-1].copy()
    off[arm.q_index[1]] += np.radians(60.0)  # abducted out over the background
    wrong = Pose(body.clip(off), float(m.scale[-1]))
    idx = list(arm.q_index)

    def arm_error(pose: Pose) -> float:
        return float(np.degrees(np.abs(pose.q[idx] - m.q[-1][idx]).max()))

    for first, second in ((wrong, true), (true, wrong)):
        solved = tracker._solve(pyr, [tpl], first)
        photometric, _ = tracker._restart(pyr, [tpl], solved, [second])
        covered, _ = tracker._restart(pyr, [tpl], solved, [second], [arm_index])
        assert arm_error(covered) < 5.0
        if first is wrong:
            assert arm_error(photometric) > 30.0


def test_a_search_is_judged_without_the_last_frame_pixels_of_the_parts_that_slipped(body):
    """Of a lost arm whose hand alone was seen to move with the background, only the hand loses its last-frame
    pixels in the judgement of the search; the upper arm and forearm keep theirs, and the first-frame model
    all of its. On the model trigger, which does not tell the parts apart, the whole arm loses them."""
    m = taichi_motion(body, 2)
    names = [p.name for p in body.parts]
    arm_index = next(i for i, c in enumerate(body.chains) if c.name.startswith("right_shoulder"))
    for trigger in RECALL_TRIGGERS:
        tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])), TrackerOptions(recall_trigger=trigger))
        tracker.step(next(iter(frames(body, m, RenderOptions()))))
        assert tracker._prev is not None
        last = tracker._template(tracker._prev[0], 0, tracker.pose)
        tpl = _merged([last, last], len(body.parts))  # sources 0 (the last frame) and 1 (the first-frame model)
        tracker._bg_share = np.where(np.array(names) == "right_hand", 0.6, 0.05)
        judged = tracker._judged([tpl], [arm_index])[0]
        for name in ("right_upper_arm", "right_forearm", "right_hand", "left_hand", "torso"):
            k = names.index(name)
            last_px, model_px = (tpl.part == k) & (tpl.source == 0), (tpl.part == k) & (tpl.source == 1)
            assert np.any(last_px) and np.array_equal(judged.weight[model_px], tpl.weight[model_px])
            dropped = name == "right_hand" or (trigger == "model" and name.startswith("right_"))
            assert np.all(judged.weight[last_px] == 0) == dropped and np.any(judged.weight[last_px] > 0) != dropped


def test_the_silhouette_terms_rows_are_the_gradient_of_its_cost(body):
    """The rows the silhouette term adds to the normal equations give, as ``J^T W r``, the derivative of its cost
    along a small random step (central differences of the cost at poses moved by that step), to 10 %: the
    Sobel gradient of the distance against its bilinear interpolant. The template is of an arm turned 25
    degrees off the foreground, more than twenty of its pixels over a pixel from it."""
    from pintrack.background import distance_outside
    from pintrack.camera import Camera
    from pintrack.constraints import normal_equations
    from pintrack.pose import apply_step
    from pintrack.raster import rasterize

    m = taichi_motion(body, 2)
    video = list(frames(body, m, RenderOptions(noise_sigma=0, jpeg_quality=0)))
    pose = Pose(m.q[0], float(m.scale[0]))
    tracker = Tracker(body, pose, TrackerOptions(levels=1))
    tracker.step(video[0])  # the frame size, and the kinematics at the pose
    pyr = pyramid(video[0], 1)
    tpl = _merged([tracker._template(pyr[0], 0, pose)], len(body.parts))
    off = m.q[0].copy()
    arm = next(c for c in body.chains if c.name.startswith("left_shoulder"))
    off[arm.q_index[1]] += np.radians(25.0)  # the foreground is of the arm where it was: the template's is off it
    semi = np.array([p.semi_axes for p in body.parts])
    ras = rasterize(Camera(320, 240, float(m.scale[0])), *body.part_poses(m.q[0]), semi)
    evidence = np.where(ras.part_id >= 0, 1.0, -1.0).astype(np.float32)
    levels = pyramid(distance_outside(evidence, 12.0), 1)
    tracker._outside = levels
    moved = Pose(body.clip(off), pose.scale_px_per_m)

    def silhouette(at: Pose):
        saved, tracker._outside = tracker._outside, None
        ev = tracker._evaluate(pyr[0], 0, at, tpl, [])
        tracker._outside = saved
        return tracker._outside_rows(ev.linearisation, ev.cam, np.ones(len(tpl.part), bool), tpl.weight)

    cost, _, lin = silhouette(moved)
    rows = lin.outside
    assert np.count_nonzero(rows.residual > 1.0) > 20
    _, grad = normal_equations(lin.motion, lin.points[rows.pixel], lin.part[rows.pixel], rows.gradient,
                               float(moved.scale_px_per_m), rows.weight, rows.residual)
    step = np.random.default_rng(1).standard_normal(body.model.nv) * 3e-4
    opts = tracker.options
    costs = []
    for sign in (1.0, -1.0):
        tracker._evaluate(pyr[0], 0, moved, tpl, [])  # apply_step wants the kinematics at the pose it moves
        costs.append(silhouette(apply_step(body, tracker._data, moved, sign * step, opts.reparam, opts.twist_torso,
                                           opts.reparam_from_deg))[0])
    numeric = (costs[0] - costs[1]) / 2.0
    assert abs(numeric) > 2e-3 * cost, (numeric, cost)
    assert np.isclose(grad @ step, numeric, rtol=0.1), (grad @ step, numeric)



def test_the_scene_on_its_own_thread_tracks_as_on_the_callers_to_the_bit(body):
    """The background's motion, the mosaic and the distance to the foreground run beside the templates on a
    second thread by default; the tracked poses, the mosaic and the last distance are the same as run in turn."""
    m = taichi_motion(body, 8)
    render = RenderOptions(background_speed_px=2.0)
    trackers = [Tracker(body, Pose(m.q[0], float(m.scale[0])), TrackerOptions(scene_thread=on)) for on in (True, False)]
    tracked = [[r.q for r in t.track(frames(body, m, render))] for t in trackers]
    assert np.array_equal(np.array(tracked[0]), np.array(tracked[1]))
    threaded, serial = trackers
    assert threaded._worker is not None and serial._worker is None
    assert threaded._mosaic is not None and serial._mosaic is not None
    assert np.array_equal(threaded._mosaic._mosaic, serial._mosaic._mosaic) and threaded._mosaic._mosaic.any()
    assert threaded._outside is not None and serial._outside is not None
    assert np.array_equal(threaded._outside[0].stack, serial._outside[0].stack)

@pytest.mark.parametrize("weight", [0.0, 20.0])
def test_the_silhouette_term_keeps_the_background_mosaic_without_the_recall(body, weight):
    """With the recall (and so the search) off, the mosaic is kept for the silhouette term alone, and the
    distance it gives is of the background only: 0 on the body, up to the cap away from it."""
    m = taichi_motion(body, 4)
    tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])), TrackerOptions(recall=False, foreground_weight=weight))
    for frame in frames(body, m, RenderOptions(background_speed_px=2.0)):
        tracker.step(frame)
    if weight == 0.0:
        assert tracker._mosaic is None and tracker._outside is None
        return
    assert tracker._mosaic is not None and tracker._outside is not None
    assert len(tracker._outside) == 2
    distance = tracker._outside[0].stack[:, :, 0]
    centre = np.round(tracker._camera(0, tracker.pose).project(tracker.pose.q[:3])).astype(int)
    assert distance[centre[1], centre[0]] == 0.0  # the torso's centre
    assert distance.max() > 10.0


def _arm_across(body: Body, q: np.ndarray) -> np.ndarray:
    """``q`` with the right arm swung forward and across the torso (shoulder flexed, elbow bent)."""
    q = q.copy()
    swing = (("right_shoulder_flexion", 60.0), ("right_shoulder_abduction", -30.0), ("right_elbow_flexion", 90.0))
    for name, deg in swing:
        k = body.joint_index(name)
        q[7 + k] = np.clip(np.radians(deg), body.lower[k], body.upper[k])
    return q


def test_the_templates_count_only_the_pixels_the_predicted_pose_shows_too(body):
    """With ``visibility_ahead``, a template pixel counts only where the z-buffer shows its part at its depth at
    the predicted pose as well: an arm swung across the torso there hides torso pixels, which are dropped,
    and every pixel kept passes the test. The joint placements are left at the last pose."""
    m = taichi_motion(body, 2)
    tracker = Tracker(body, Pose(m.q[0], float(m.scale[0])), TrackerOptions(visibility_ahead=True))
    tracker.step(next(iter(frames(body, m, RenderOptions(noise_sigma=0, jpeg_quality=0)))))
    assert tracker._keys is not None
    model = tracker._keys[0]
    ahead = Pose(_arm_across(body, m.q[0]), float(m.scale[0]))
    seen_now = tracker._visible(model, 0, tracker.pose, tracker._raster(0, tracker.pose))
    before = body.part_frames(tracker._data).copy()
    (kept,) = tracker._seen_ahead([seen_now], 0, ahead)
    assert np.array_equal(body.part_frames(tracker._data), before)
    counted, had = kept.weight > 0, seen_now.weight > 0
    assert np.all(had[counted])
    shown, _, _ = _shown(tracker, model, ahead, tracker._raster(0, ahead))
    assert np.array_equal(counted, had & shown)
    torso = body.part_index("torso")
    dropped_torso = np.sum(had & ~counted & (model.part == torso))
    assert dropped_torso > 0.1 * np.sum(had & (model.part == torso))


def test_the_solve_stays_nearer_the_truth_when_the_templates_are_tested_at_the_predicted_pose(body):
    """On the fast arm swings of the core issue's 131_01 rendering (frames 50-89), with both templates taken
    at the true pose of the frame before and the solve started at the truth, the solution moves off the
    truth less with ``visibility_ahead`` (measured: 0.69-0.71 px on average against 0.50-0.52 at seeds 40-42,
    the most 2.1-4.8 px against 1.1-1.4): what a limb swinging ahead hides no longer pulls the parts behind it."""
    from conftest import shared_or_skip

    from pintrack.bench import CONDITIONS, sequences

    mocap = shared_or_skip("mocap/131_01.bvh").parent
    motion = next(m for m in sequences(body, 90, mocap, CONDITIONS[0]) if m.name == "131_01")
    video = list(frames(body, motion, replace(CONDITIONS[0].render(320, 240), seed=41)))[50:]
    truth = [Pose(q, float(s)) for q, s in zip(motion.q[50:], motion.scale[50:], strict=True)]

    def off(options: TrackerOptions) -> np.ndarray:
        tracker = Tracker(body, truth[0], options)
        tracker.step(video[0])
        solve = tracker._solve
        out = []
        for k in range(1, len(video)):
            tracker.pose, tracker._prev_pose = truth[k - 1], truth[k - 2] if k > 1 else None
            starts = iter([truth[k]])  # the frame's first solve starts at the truth, later ones where asked
            tracker._solve = lambda pyr, tpls, pose, starts=starts: solve(pyr, tpls, next(starts, pose))
            r = tracker.step(video[k])
            q = np.array([truth[k].q, r.q])
            s = np.array([truth[k].scale_px_per_m, r.scale_px_per_m])
            out.append(frame_errors(body, q[:1], s[:1], q[1:], s[1:], (320, 240)).px[0])
        return np.array(out)

    without, with_ahead = off(TrackerOptions()), off(TrackerOptions(visibility_ahead=True))
    assert with_ahead.mean() < 0.85 * without.mean()
    assert with_ahead.max() < without.max()
