"""A rendered ground-truth sequence: frames streamed from a motion, and its files on disk."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pintrack.body import Body
from pintrack.io import write_init, write_result
from pintrack.pose import Pose
from pintrack.synth.motion import Motion
from pintrack.synth.render import Renderer, RenderOptions


def frames(body: Body, motion: Motion, options: RenderOptions | None = None) -> Iterator[NDArray[np.uint8]]:
    """Yield the (H, W, 3) uint8 BGR frames of a motion, rendered one at a time."""
    renderer = Renderer(body, options)
    for k in range(len(motion)):
        yield renderer.render(motion.q[k], float(motion.scale[k]), k)


def write_sequence(
    out_dir: str | Path, body: Body, motion: Motion, options: RenderOptions | None = None
) -> dict[str, Path]:
    """Render a motion to ``out_dir``: video.mkv, init.json and truth.npz.

    video.mkv is a lossless container of the already noisy, JPEG-compressed frames; init.json holds frame 0's
    pose and truth.npz the ground-truth q and scale of every frame.

    Returns:
        The written paths by name ("video", "init", "truth").
    """
    from pintrack.viz.overlay import VideoWriter  # writing video is kept out of the core

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    opts = options or RenderOptions()
    paths = {"video": out / "video.mkv", "init": out / "init.json", "truth": out / "truth.npz"}
    with VideoWriter(paths["video"], motion.fps, (opts.width, opts.height)) as writer:
        for frame in frames(body, motion, opts):
            writer.write(frame)
    write_init(paths["init"], Pose(motion.q[0], float(motion.scale[0])))
    write_result(paths["truth"], body, {"q": motion.q, "scale": motion.scale, "fps": np.array(motion.fps)})
    return paths
