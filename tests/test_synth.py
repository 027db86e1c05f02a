import numpy as np
import pytest
from conftest import shared_or_skip

from pintrack.camera import Camera
from pintrack.colour import ColourModel
from pintrack.errors import OptionError
from pintrack.raster import rasterize
from pintrack.synth.bvh import read_bvh
from pintrack.synth.motion import taichi_motion
from pintrack.synth.render import Renderer, RenderOptions
from pintrack.synth.retarget import retarget


def test_render_is_deterministic_and_shows_the_performer(body):
    m = taichi_motion(body, 2)
    a = Renderer(body, RenderOptions(seed=4)).render(m.q[0], m.scale[0], 0)
    b = Renderer(body, RenderOptions(seed=4)).render(m.q[0], m.scale[0], 0)
    assert a.shape == (240, 320, 3) and np.array_equal(a, b)
    # the performer is about 170 px tall at 100 px/m: rows 40..220 hold it
    plain = Renderer(body, RenderOptions(noise_sigma=0, jpeg_quality=0, texture_contrast=0))
    diff = np.abs(plain.render(m.q[0], m.scale[0], 0).astype(int) - plain._background_at(0)[:, :, None]).sum(2)
    rows = np.nonzero((diff > 30).sum(axis=1) > 2)[0]
    assert 150 < rows.max() - rows.min() < 190


def _colours_telling(body, options: RenderOptions) -> set[str]:
    """The parts whose first-frame colours tell them from the rest of the body, on Tai Chi's first frame."""
    m = taichi_motion(body, 1)
    frame = Renderer(body, options).render(m.q[0], m.scale[0], 0)
    centres, rots = body.part_poses(m.q[0])
    part = rasterize(Camera(320, 240, float(m.scale[0])), centres, rots,
                     np.array([p.semi_axes for p in body.parts])).part_id
    chain_of = np.full(len(body.parts), -1)
    for c, chain in enumerate(body.chains):
        chain_of[list(chain.parts)] = c
    model = ColourModel.of(frame, part, chain_of)
    assert model is not None
    return {p.name for p, t in zip(body.parts, model.telling, strict=True) if t}


def test_plain_clothes_show_a_bare_hand_by_its_colour_and_the_forearms_as_the_sweater(body):
    """Under ``plain_clothes`` the hand Tai Chi's first frame shows (the left) tells by its colour
    (:mod:`pintrack.colour`) and the forearms in the sweater's colour do not; in the default renderings'
    slightly tinted parts no hand does. (The upper arms sit at the threshold there, 0.30-0.33: shading
    moves a tinted grey's chroma, and the rest of the body pools sweater, trousers and skin.)"""
    plain = _colours_telling(body, RenderOptions(plain_clothes=True, texture_contrast=15.0))
    assert "left_hand" in plain and not plain & {"left_forearm", "right_forearm"}
    assert not {"left_hand", "right_hand"} & _colours_telling(body, RenderOptions())


def test_a_motion_that_cannot_make_frames_is_refused_by_name(body):
    for kwargs, message in (({"n_frames": 0}, "frames 0"), ({"speed": -1.0}, "speed -1.0"),
                            ({"speed": float("nan")}, "speed nan"), ({"fps": 0.0}, "fps 0.0")):
        with pytest.raises(OptionError, match=message):
            taichi_motion(body, **kwargs)
    assert len(taichi_motion(body, 1)) == 1


def test_bvh_bone_lengths_are_constant():
    bvh = read_bvh(shared_or_skip("mocap/131_02.bvh"))
    i, j = bvh.index("LeftShoulder"), bvh.index("LeftElbow")
    lengths = [np.linalg.norm(np.subtract(*bvh.global_transforms(f)[1][[i, j]])) for f in (1, 200, 400)]
    assert np.allclose(lengths, lengths[0])


def test_retargeted_limbs_point_like_the_clip(body):
    bvh = read_bvh(shared_or_skip("mocap/131_03.bvh"))
    m = retarget(body, bvh, n_frames=20)
    assert m.q.shape == (20, body.nq) and np.all(np.isfinite(m.q))
    assert np.all(m.q[:, 7:] >= body.lower - 1e-9) and np.all(m.q[:, 7:] <= body.upper + 1e-9)
