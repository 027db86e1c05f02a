"""Shared small factories for the tests (fixed seeds, tiny sequences)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pintrack.body import Body

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data"


@pytest.fixture(scope="session")
def body() -> Body:
    return Body.from_urdf()


def shared_or_skip(rel: str) -> Path:
    path = SHARED / rel
    if not path.exists():
        pytest.skip(f"{path} is absent (../shared/data is not beside this checkout)")
    return path


def random_pose(body: Body, rng: np.random.Generator) -> np.ndarray:
    from pintrack.synth.motion import root_orientation

    q = body.neutral()
    q[:3] = [rng.uniform(-0.1, 0.1), rng.uniform(0.0, 0.1), 3.0]
    q[3:7] = root_orientation(rng.uniform(-0.6, 0.6), rng.uniform(-0.1, 0.1))
    q[7:] = rng.uniform(body.lower, body.upper) * 0.5 + 0.25 * (body.lower + body.upper)
    return q


def taichi_pair(body: Body):
    """Frames 0 and 2 of the Tai Chi motion: a known motion of a few pixels for one frame pair."""
    from pintrack.synth.motion import Motion, taichi_motion

    m = taichi_motion(body, 40)
    return Motion(q=m.q[[0, 2]], scale=m.scale[[0, 2]], fps=30, name="pair")
