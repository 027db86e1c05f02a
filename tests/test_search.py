import numpy as np
import pinocchio as pin

from pintrack.body import Body
from pintrack.image import pyramid
from pintrack.options import TrackerOptions
from pintrack.pose import Pose, matrix_to_quat_xyzw, quat_xyzw_to_matrix
from pintrack.reparam import rotation_vector_matrix
from pintrack.search import ChainKinematics, appearance_scores, elbow_held, search_angles, seen_share
from pintrack.synth.motion import Motion, taichi_motion
from pintrack.synth.render import RenderOptions
from pintrack.synth.sequence import frames
from pintrack.tracker import Tracker
from tests.conftest import random_pose


def test_the_chains_joint_frames_are_pinocchios_forward_kinematics(body):
    rng = np.random.default_rng(3)
    data = body.model.createData()
    for chain in body.chains:
        kin = ChainKinematics.of(body, chain)
        q = random_pose(body, rng)
        angles = rng.uniform(kin.lower, kin.upper, (4, len(chain.q_index)))
        pin.forwardKinematics(body.model, data, q)
        got = kin.frames(data.oMi[kin.parent].homogeneous, angles)
        for h, a in enumerate(angles):
            qq = q.copy()
            qq[list(chain.q_index)] = a
            pin.forwardKinematics(body.model, data, qq)
            want = np.array([data.oMi[int(j)].homogeneous for j in kin.joints])
            assert np.allclose(got[h], want, atol=1e-12)


def test_the_search_from_the_elbow_holds_the_joints_that_move_it_and_only_those(body):
    """For every limb with two stages or more (arms, legs), at random angles, turning a joint
    :func:`elbow_held` holds moves the elbow (knee) and turning any other up to it does not: the arm's are
    the shoulder's flexion and abduction, the rotation about the upper arm's own axis left free."""
    rng = np.random.default_rng(5)
    data = body.model.createData()
    names = [body.model.names[j] for j in range(body.model.njoints)]
    tried = 0
    for chain in body.chains:
        kin = ChainKinematics.of(body, chain)
        carriers = np.unique([list(kin.joints).index(body.parts[k].joint_id) for k in chain.parts])
        if len(carriers) < 2:
            continue
        q = random_pose(body, rng)
        pin.forwardKinematics(body.model, data, q)
        parent = data.oMi[kin.parent].homogeneous
        angles = rng.uniform(kin.lower, kin.upper)
        held = elbow_held(kin, carriers, parent, angles)
        elbow = kin.frames(parent, angles[None])[0, carriers[0] + 1, :3, 3]
        for j in range(carriers[0] + 1):
            turned = angles.copy()
            turned[j] += 0.3
            moved = np.linalg.norm(kin.frames(parent, turned[None])[0, carriers[0] + 1, :3, 3] - elbow)
            assert (moved > 1e-3) == held[j], (chain.name, j)
        assert not held[carriers[0] + 1:].any()
        if chain.name.startswith("left_shoulder"):
            assert [names[int(kin.joints[j])] for j in np.flatnonzero(held)] == [
                "left_shoulder_flexion", "left_shoulder_abduction"]
        tried += 1
    assert tried >= 4


def _thrown_arm(body: Body) -> tuple[Motion, list[int], np.ndarray]:
    """Tai Chi's first frame, then the same with the left arm swung far (abducted, the elbow bent)."""
    m = taichi_motion(body, 1)
    arm = next(c for c in body.chains if c.name.startswith("left_shoulder"))
    idx = list(arm.q_index)
    q1 = m.q[0].copy()
    q1[idx[1]] += np.radians(50.0)
    q1[idx[3]] += np.radians(35.0)
    q1 = body.clip(q1)
    return Motion(q=np.stack([m.q[0], q1]), scale=np.repeat(m.scale[:1], 2), fps=30, name="thrown"), idx, q1[idx]


def _arm_points_px(body: Body, q: np.ndarray, scale: float, parts: tuple[int, ...]) -> np.ndarray:
    centres, _ = body.part_poses(q)
    return centres[list(parts), :2] * scale


def _render_light() -> np.ndarray:
    """(3,) the renderer's light as :mod:`pintrack.lighting` writes it: 0.45 + 0.75 max(n . l, 0) over 0.45."""
    light = np.array([-0.35, -0.55, -0.75])
    return (0.75 / 0.45) * light / np.linalg.norm(light)


def test_a_limb_swung_beyond_the_solves_reach_is_found_by_its_appearance(body):
    """The left arm swings 50 degrees out and its elbow bends 35 between two frames (its hand moves some
    25 px): searched from where it was, the arm is found within 2 px by half or more of eight seeded
    searches (the others find a forearm rolled against a straighter elbow, which nearly fits as well). Its
    true angles score far better than the old ones, and better still with the model relit for its turned
    normals."""
    motion, idx, true_angles = _thrown_arm(body)
    video = list(frames(body, motion, RenderOptions()))
    scale = float(motion.scale[0])
    tracker = Tracker(body, Pose(motion.q[0], scale))
    tracker.step(video[0])
    assert tracker._keys is not None
    chain = next(ch for ch in body.chains if ch.name.startswith("left_shoulder"))
    kin = ChainKinematics.of(body, chain)
    model = tracker._part_model(tracker._keys[0], chain.parts, kin)
    img = pyramid(video[1], 1)[0]
    cam = tracker._camera(0, tracker.pose)
    data = body.model.createData()
    pin.forwardKinematics(body.model, data, motion.q[0])
    parent = data.oMi[kin.parent].homogeneous
    old = motion.q[0][idx]
    light = _render_light()
    lit = appearance_scores(kin, model, parent, np.stack([old, true_angles]), img, cam, 0.25, light)
    unlit = appearance_scores(kin, model, parent, true_angles[None], img, cam, 0.25, np.zeros(3))
    assert lit[1] > 0.9 and lit[0] < 0.2 and unlit[0] < lit[1] - 0.1
    truth = _arm_points_px(body, motion.q[1], scale, chain.parts)
    start_px = np.linalg.norm(_arm_points_px(body, motion.q[0], scale, chain.parts) - truth, axis=1)
    assert start_px.max() > 20.0
    found_px = []
    for seed in range(8):
        found, score = search_angles(kin, model, parent, old[None], img, cam, 0.25, light,
                                     np.random.default_rng(seed))
        q = motion.q[0].copy()
        q[idx] = found
        found_px.append(np.linalg.norm(_arm_points_px(body, q, scale, chain.parts) - truth, axis=1).max())
        if found_px[-1] < 2.0:
            assert score >= lit[1] - 0.05  # found there, it scores as the truth does
    assert sum(e < 2.0 for e in found_px) >= 4


def _turned(q: np.ndarray, deg: float) -> np.ndarray:
    """``q`` with the whole body turned by ``deg`` about the camera's vertical axis through its root."""
    out = q.copy()
    turn = rotation_vector_matrix(np.array([0.0, np.radians(deg), 0.0]))
    out[3:7] = matrix_to_quat_xyzw(turn @ quat_xyzw_to_matrix(q[3:7]))
    return out


def _first_frame_tracker(body: Body, options: TrackerOptions | None = None) -> tuple[Tracker, list, Motion]:
    """A tracker that has seen the first frame of :func:`_thrown_arm`, the video, and the motion."""
    motion, _, _ = _thrown_arm(body)
    video = list(frames(body, motion, RenderOptions()))
    tracker = Tracker(body, Pose(motion.q[0], float(motion.scale[0])), options)
    tracker.step(video[0])
    return tracker, video, motion


def test_a_limb_turned_to_show_its_unmodelled_side_shows_little_of_its_model(body):
    """The first-frame model of the left arm is all seen at the first pose; with the body turned about its
    vertical the share falls, to nothing once the modelled side faces away; outside the frame it is 0."""
    tracker, _, motion = _first_frame_tracker(body)
    chain = next(ch for ch in body.chains if ch.name.startswith("left_shoulder"))
    kin = ChainKinematics.of(body, chain)
    model = tracker._part_model(tracker._keys[0], chain.parts, kin)
    cam = tracker._camera(0, tracker.pose)
    data = body.model.createData()
    angles = motion.q[0][list(chain.q_index)][None]
    shares = []
    for deg in (0.0, 60.0, 180.0):
        pin.forwardKinematics(body.model, data, _turned(motion.q[0], deg))
        shares.append(float(seen_share(kin, model, data.oMi[kin.parent].homogeneous, angles, cam, 0.25)[0]))
    assert shares[0] > 0.99 and 0.05 < shares[1] < 0.95 and shares[2] < 0.02
    away = motion.q[0].copy()
    away[0] += 10.0  # 10 m to the side: far outside the frame
    pin.forwardKinematics(body.model, data, away)
    assert seen_share(kin, model, data.oMi[kin.parent].homogeneous, angles, cam, 0.25)[0] == 0.0


def test_a_limb_that_shows_too_little_of_its_model_is_not_searched_for(body):
    """Turned to face away, the left arm shows none of its first-frame model, so any sample that turns the
    modelled side back would outscore its true angles: it is left where it is, unless the option allows
    the search anyway."""
    tracker, video, motion = _first_frame_tracker(body)
    anyway, _, _ = _first_frame_tracker(body, TrackerOptions(search_min_seen=0.0))
    c = next(i for i, ch in enumerate(body.chains) if ch.name.startswith("left_shoulder"))
    idx = list(body.chains[c].q_index)
    img = pyramid(video[1], 1)[0]
    facing_away = Pose(_turned(motion.q[0], 180.0), float(motion.scale[0]))
    assert np.array_equal(tracker._searched(img, facing_away, [c]).q[idx], facing_away.q[idx])
    assert not np.allclose(anyway._searched(img, facing_away, [c]).q[idx], facing_away.q[idx])
    facing = Pose(motion.q[0], float(motion.scale[0]))
    assert not np.allclose(tracker._searched(img, facing, [c]).q[idx], facing.q[idx])


def test_a_limbs_coverage_counts_the_evidence_under_its_silhouette(body):
    """With evidence +1 on every pixel, a chain's coverage is its parts' silhouette areas (each part
    rasterised alone) over their face-on areas; with the evidence +1 on exactly the pixels of the chain at
    some angles and -1 elsewhere, those angles score highest among others drawn within the limits."""
    from pintrack.camera import Camera
    from pintrack.raster import rasterize
    from pintrack.search import ChainShapes, Coverage, coverage_scores

    rng = np.random.default_rng(5)
    q = taichi_motion(body, 1).q[0]
    cam = Camera(320, 240, 100.0)
    data = body.model.createData()
    pin.forwardKinematics(body.model, data, q)
    for chain in body.chains:
        kin = ChainKinematics.of(body, chain)
        shapes = ChainShapes.of(body, chain, kin)
        parent = data.oMi[kin.parent].homogeneous
        idx = list(chain.q_index)
        angles = np.concatenate([q[idx][None], rng.uniform(kin.lower, kin.upper, (30, len(idx)))])
        everywhere = Coverage(shapes, np.ones((240, 320), np.float32), 1.0)
        got = coverage_scores(kin, everywhere, parent, angles[:3], cam)
        for h in range(3):
            qq = q.copy()
            qq[idx] = angles[h]
            centres, rots = body.part_poses(qq)
            pixels = sum(int(np.sum(rasterize(cam, centres[[k]], rots[[k]], shapes.semi_axes[[i]]).part_id == 0))
                         for i, k in enumerate(sorted(chain.parts)))
            face_on = sum(np.pi * cam.scale_px_per_m**2 * np.prod(np.sort(a)[1:]) for a in shapes.semi_axes)
            assert abs(got[h] - pixels / face_on) < 0.05 * pixels / face_on + 0.01
        centres, rots = body.part_poses(q)
        own = sorted(chain.parts)
        on_chain = rasterize(cam, centres[own], rots[own], shapes.semi_axes).part_id >= 0
        exact = Coverage(shapes, np.where(on_chain, 1.0, -1.0).astype(np.float32), 1.0)
        scores = coverage_scores(kin, exact, parent, angles, cam)
        assert scores[0] > 0.5 * got[0] and scores[0] >= scores[1:].max()
