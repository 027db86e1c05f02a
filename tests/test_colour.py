from dataclasses import replace

import cv2
import numpy as np
import pinocchio as pin

from pintrack.body import Body
from pintrack.camera import Camera
from pintrack.colour import ColourModel, chroma_bins
from pintrack.image import pyramid
from pintrack.options import TrackerOptions
from pintrack.pose import Pose
from pintrack.raster import rasterize
from pintrack.synth.motion import Motion, taichi_motion
from pintrack.synth.render import RenderOptions
from pintrack.synth.sequence import frames
from pintrack.tracker import Tracker
from tests.test_search import _thrown_arm

# BGR colours: a blue sweater, a skin-coloured hand and face, a green wall
_SWEATER, _SKIN, _WALL = (200, 60, 30), (120, 150, 220), (60, 170, 60)
_TORSO, _SLEEVE, _HAND, _HEAD = 0, 1, 2, 3
_CHAIN_OF = np.array([-1, 0, 0, 1])  # the sleeve and the hand are one arm


def _scene(hand_at: tuple[int, int], seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(H, W, 3) uint8 a painted frame with noise, and (H, W) int its parts (-1: the wall).

    A torso and a sleeve in the sweater's colour, a hand and a head in skin, on the wall; the hand's
    centre at ``hand_at`` (x, y) [px].
    """
    frame = np.empty((120, 160, 3), np.uint8)
    frame[:] = _WALL
    part = np.full((120, 160), -1, np.intp)
    shapes = [(_TORSO, (60, 40, 100, 110)), (_SLEEVE, (100, 40, 120, 110)), (_HEAD, (70, 10, 90, 38))]
    for k, (x0, y0, x1, y1) in shapes:
        part[y0:y1, x0:x1] = k
    hand = np.zeros((120, 160), np.uint8)
    cv2.circle(hand, hand_at, 7, 1, -1)
    part[hand > 0] = _HAND
    for k, colour in ((_TORSO, _SWEATER), (_SLEEVE, _SWEATER), (_HAND, _SKIN), (_HEAD, _SKIN)):
        frame[part == k] = colour
    noise = np.random.default_rng(seed).normal(0.0, 4.0, frame.shape)
    return np.clip(frame + noise, 0, 255).astype(np.uint8), part


def test_a_grey_video_has_no_colour():
    frame, part = _scene((110, 100))
    grey = cv2.cvtColor(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY), cv2.COLOR_GRAY2BGR)
    assert chroma_bins(grey) is None and chroma_bins(grey[:, :, 0]) is None
    assert ColourModel.of(grey, part, _CHAIN_OF) is None
    bins = chroma_bins(frame)
    assert bins is not None and bins.shape == part.shape and 0 <= bins.min() and bins.max() < 32 * 32


def test_a_bare_hand_tells_by_its_colour_and_a_sleeve_the_sweaters_colour_does_not():
    frame, part = _scene((110, 100))
    model = ColourModel.of(frame, part, _CHAIN_OF)
    assert model is not None
    # the head shares the hand's colour but is a small share of the rest of the body; the torso's colour is
    # the sleeve's, most of the rest
    assert model.distinct[_HAND] > 0.5 and model.distinct[_SLEEVE] < 0.1 and model.distinct[_TORSO] < 0.3
    assert list(model.telling) == [False, False, True, True]


def test_a_hands_evidence_is_of_its_colour_against_what_the_rest_of_the_body_puts_there():
    """The hand swung onto the torso: there its evidence is high against the sweater the torso puts there;
    on the rest of the torso and on the wall it is low; on the head, whose colour is the hand's, it is
    near 0 (the colour cannot tell them apart there, so it does not pretend to)."""
    model = ColourModel.of(*_scene((110, 100)), _CHAIN_OF)
    assert model is not None
    later, part = _scene((80, 70), seed=1)
    bins = chroma_bins(later)
    assert bins is not None
    behind = _scene((-50, -50))[1]  # the same scene without the hand: what the rest of the body shows
    ev = model.evidence(bins, _HAND, np.where(behind == _SLEEVE, -1, behind))  # the hand's chain left out
    assert ev.shape == part.shape and ev.dtype == np.float32
    assert ev[70, 80] > 0.8  # the hand, on the torso
    assert ev[100, 70] < -0.8 and ev[10, 10] < -0.8  # the torso away from it, the wall
    assert abs(float(ev[20, 80])) < 0.3  # the head


def _tinted(body: Body, motion: Motion, k: int, grey: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 rendered frame ``k`` with its hands tinted skin and the rest of the body the sweater."""
    centres, rots = body.part_poses(motion.q[k])
    cam = Camera(grey.shape[1], grey.shape[0], float(motion.scale[k]))
    part = rasterize(cam, centres, rots, np.array([p.semi_axes for p in body.parts])).part_id
    out = np.repeat((grey[:, :, 0] if grey.ndim == 3 else grey)[:, :, None].astype(np.float64), 3, axis=2)
    for k, p in enumerate(body.parts):
        out[part == k] *= (0.6, 0.8, 1.3) if p.name.endswith("hand") else (1.2, 0.8, 0.6)
    return np.clip(out, 0, 255).astype(np.uint8)


def test_a_hand_swung_beyond_the_solves_reach_on_plain_clothes_is_found_by_its_colour(body):
    """Untextured parts, the left arm swung far between two frames: the search's grey appearance score has
    nothing to go by and leaves the hand 10-18 px off on 7 of 8 seeded searches, while with the hand's
    colour (the hands tinted skin, the rest of the body a sweater's colour) it finds it within 2 px on 6."""
    motion, _, _ = _thrown_arm(body)
    grey = list(frames(body, motion, RenderOptions(texture_contrast=0.0, background_speed_px=0.0)))
    video = [_tinted(body, motion, k, g) for k, g in enumerate(grey)]
    c = next(i for i, ch in enumerate(body.chains) if ch.name.startswith("left_shoulder"))
    hand = next(k for k, p in enumerate(body.parts) if p.name == "left_hand")
    truth = body.part_poses(motion.q[1])[0][hand, :2]
    found = {}
    for weight in (0.0, 1.0):
        errors = []
        for seed in range(8):
            # the light as the flow preset, which the colour terms serve, starts it: at none (with the light
            # fitted to the first frame's shading, an option, the colour finds the hand on 4 seeds of 8)
            tracker = Tracker(body, Pose(motion.q[0], float(motion.scale[0])),
                              TrackerOptions(colour_weight=weight, seed=seed, first_light=False))
            tracker.step(video[0])
            assert (tracker._colour is not None) == (weight > 0)
            tracker._index, tracker._frame = 1, video[1]  # as the step to frame 1 leaves them before its search
            got = tracker._searched(pyramid(video[1], 1)[0], tracker.pose, [c])
            errors.append(float(np.linalg.norm(body.part_poses(got.q)[0][hand, :2] - truth)) * motion.scale[0])
        found[weight] = sum(e < 2.0 for e in errors)
    assert found[0.0] <= 2 and found[1.0] >= 5


def _brought_across(body: Body, frames_after: int) -> tuple[Motion, int]:
    """Tai Chi's first frame, then ``frames_after`` frames of the left upper arm rolled in and the elbow bent
    (the elbow where it was, the hand some 25 px away), and the left hand's index."""
    m = taichi_motion(body, 1)
    c = next(i for i, ch in enumerate(body.chains) if ch.name.startswith("left_shoulder"))
    idx = list(body.chains[c].q_index)
    q1 = m.q[0].copy()
    q1[idx[2]] += 0.9  # the shoulder's rotation, about the upper arm's own axis
    q1[idx[3]] += 0.8  # the elbow's bend
    q = np.stack([m.q[0]] + [body.clip(q1)] * frames_after)
    motion = Motion(q=q, scale=np.repeat(m.scale[:1], len(q)), fps=30, name="across")
    return motion, next(k for k, p in enumerate(body.parts) if p.name == "left_hand")


def test_a_forearm_brought_across_is_found_from_the_elbow_that_stays(body):
    """The left upper arm rolled in and the elbow bent between two frames, its elbow where it was (the hand
    moves some 25 px over untextured, tinted parts): the search from the elbow keeps the elbow exactly and
    finds the hand within 2.5 px on every seeded search; the whole arm's search finds the hand too but moves
    the elbow more than 2 px off on most, which is what ``colour_judge``'s elbow test turns down."""
    motion, hand = _brought_across(body, 1)
    c = next(i for i, ch in enumerate(body.chains) if ch.name.startswith("left_shoulder"))
    grey = list(frames(body, motion, RenderOptions(texture_contrast=0.0, background_speed_px=0.0)))
    video = [_tinted(body, motion, k, g) for k, g in enumerate(grey)]
    scale = float(motion.scale[0])
    elbow = body.model.getJointId("left_elbow_flexion")
    data = body.model.createData()

    def elbow_px(q: np.ndarray) -> np.ndarray:
        pin.forwardKinematics(body.model, data, q)
        return data.oMi[elbow].translation[:2] * scale

    truth_hand = body.part_poses(motion.q[1])[0][hand, :2] * scale
    assert np.linalg.norm(body.part_poses(motion.q[0])[0][hand, :2] * scale - truth_hand) > 20.0
    hand_off, elbow_off = {}, {}
    for from_elbow in (True, False):
        hand_off[from_elbow], elbow_off[from_elbow] = [], []
        for seed in range(6):
            # the light at none, as the flow preset (which searches from the elbow) starts it; with the light
            # fitted to the first frame's shading (an option) one seed of six leaves the hand 17 px off
            tracker = Tracker(body, Pose(motion.q[0], scale),
                              TrackerOptions(colour_weight=1.0, seed=seed, first_light=False))
            tracker.step(video[0])
            tracker._index, tracker._frame = 1, video[1]
            got = tracker._searched(pyramid(video[1], 1)[0], tracker.pose, [c], from_elbow=from_elbow).q
            hand_off[from_elbow].append(np.linalg.norm(body.part_poses(got)[0][hand, :2] * scale - truth_hand))
            elbow_off[from_elbow].append(np.linalg.norm(elbow_px(got) - elbow_px(motion.q[1])))
    assert max(elbow_off[True]) < 1e-6 and max(hand_off[True]) < 2.5
    assert min(hand_off[False]) < 2.5 and sum(e > 2.0 for e in elbow_off[False]) >= 4


def test_the_flow_preset_finds_a_forearm_brought_across_at_the_next_sweep(body):
    """Over untextured, tinted parts the solve leaves the left hand 25 px behind when the forearm is brought
    across in one frame; the left arm's sweep at frame 5 finds it from the elbow and the colour judge takes
    it, on each of four seeds: within 3 px from then on. (Before the colour's choice was tried alone, the
    restart's assembly took the right arm from the search's solution as well, failed its acceptance and
    dropped the left arm with it, at frame 5 on all four.)"""
    motion, hand = _brought_across(body, 7)
    grey = list(frames(body, motion, RenderOptions(texture_contrast=0.0, background_speed_px=0.0)))
    video = [_tinted(body, motion, k, g) for k, g in enumerate(grey)]
    scale = float(motion.scale[0])
    truth = body.part_poses(motion.q[1])[0][hand, :2] * scale
    for seed in range(4):
        tracker = Tracker(body, Pose(motion.q[0], scale), replace(TrackerOptions.flow(), seed=seed))
        off = [np.linalg.norm(body.part_poses(tracker.step(f).q)[0][hand, :2] * scale - truth) for f in video]
        assert min(off[1:5]) > 20.0 and max(off[5:]) < 3.0, (seed, np.round(off, 1))


def _flow_own_colours() -> TrackerOptions:
    """``TrackerOptions.flow()`` with the parts' own first-frame colours only (no generic skin)."""
    return replace(TrackerOptions.flow(), colour_skin=False)


def test_the_flow_presets_sweep_runs_on_colour_video_only(body):
    """``TrackerOptions.flow()`` sweeps only the arms whose hands' colour can score the search (here without
    the generic skin colour, which would give the right hand one too): on a grey
    frame no arm is swept; with the hands tinted skin and the rest of the body a sweater's colour the left
    arm comes round, its hand telling by its colour, and the right arm does not (the first frame hides most
    of its hand, which then has no colour to tell by)."""
    motion, _, _ = _thrown_arm(body)
    rendered = next(iter(frames(body, motion, RenderOptions())))
    grey = cv2.cvtColor(cv2.cvtColor(rendered, cv2.COLOR_BGR2GRAY), cv2.COLOR_GRAY2BGR)
    swept = {}
    for name, frame in (("grey", grey), ("tinted", _tinted(body, motion, 0, grey))):
        tracker = Tracker(body, Pose(motion.q[0], float(motion.scale[0])), _flow_own_colours())
        tracker.step(frame)
        chains = set()
        for index in range(1, 11):
            tracker._index = index
            chains.update(tracker._swept([]))
        swept[name] = chains
    assert tracker._colour is not None
    names = {p.name for p, telling in zip(body.parts, tracker._colour.telling, strict=True) if telling}
    left = next(i for i, ch in enumerate(body.chains) if ch.name.startswith("left_shoulder"))
    assert names == {"left_hand"} and swept["grey"] == set() and swept["tinted"] == {left}
    assert left in tracker._sweep_chains and len(tracker._sweep_chains) == 2


def test_a_hand_the_first_frame_hides_can_take_a_generic_skin_colour():
    """With the hand out of the picture it has no colour of its own, and tells nothing; given the generic
    skin chroma it tells from the sweater, the face (skin too) left out of what it must differ from; a
    part that tells by its own colour keeps it."""
    frame, part = _scene((-50, -50))
    model = ColourModel.of(frame, part, _CHAIN_OF)
    assert model is not None and not model.known[_HAND] and not model.telling[_HAND]
    skin = model.with_skin([_HAND], [_HEAD])
    assert skin.known[_HAND] and skin.telling[_HAND]
    assert np.array_equal(skin.histograms[_TORSO], model.histograms[_TORSO])
    shown = ColourModel.of(*_scene((110, 100)), _CHAIN_OF)
    assert shown is not None and shown.telling[_HAND]
    assert np.array_equal(shown.with_skin([_HAND], [_HEAD]).histograms[_HAND], shown.histograms[_HAND])


def test_the_colour_judge_sees_each_chains_colour_score_and_elbow(body):
    """``Tracker._chain_colour`` gives, for an arm with a telling hand, the search's colour score at each
    pose and the image position of the elbow; none for an arm whose hand does not tell, or without the
    colour model."""
    motion, _, _ = _thrown_arm(body)
    grey = next(iter(frames(body, motion, RenderOptions())))
    tracker = Tracker(body, Pose(motion.q[0], float(motion.scale[0])), _flow_own_colours())
    tracker.step(_tinted(body, motion, 0, grey))
    tracker._index, tracker._frame = 1, _tinted(body, motion, 1, grey)
    poses = [Pose(q, float(motion.scale[0])) for q in motion.q]
    left, right = (next(i for i, ch in enumerate(body.chains) if ch.name.startswith(f"{s}_shoulder"))
                   for s in ("left", "right"))
    got = tracker._chain_colour(poses, [left, right])
    assert set(got) == {left}
    score, elbows = got[left]
    assert score[1] > score[0] + 0.3  # frame 1's hand is where the thrown pose puts it
    cam = tracker._camera(0, poses[1])
    data = body.model.createData()
    pin.forwardKinematics(body.model, data, motion.q[1])
    elbow = next(j for j in range(body.model.njoints) if body.model.names[j] == "left_elbow_flexion")
    assert np.allclose(elbows[1], cam.project(data.oMi[elbow].translation[None])[0])
    assert Tracker(body, poses[0])._chain_colour(poses, [left]) == {}


def test_the_flow_preset_gives_the_hand_the_first_frame_hides_the_skin_colour(body):
    """On the tinted rendering the first frame hides most of the right hand: under ``flow()`` it takes the
    generic skin colour and tells, as the shown left hand does by its own."""
    motion, _, _ = _thrown_arm(body)
    frame = _tinted(body, motion, 0, next(iter(frames(body, motion, RenderOptions()))))
    told = {}
    for name, options in (("own", _flow_own_colours()), ("skin", TrackerOptions.flow())):
        tracker = Tracker(body, Pose(motion.q[0], float(motion.scale[0])), options)
        tracker.step(frame)
        assert tracker._colour is not None
        told[name] = {p.name for p, t in zip(body.parts, tracker._colour.telling, strict=True) if t}
    assert told["own"] == {"left_hand"} and told["skin"] == {"left_hand", "right_hand"}
