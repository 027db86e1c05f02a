"""The meshcat preview: the tracked motion as coloured ellipsoids, live or as one self-contained page."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pintrack.body import Body

# camera frame (x right, y down, z forward) to the viewer's world (z up, y away from the viewer)
CAMERA_TO_VIEWER = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
_COLOURS = {"left": 0x3A6FE0, "right": 0xE04A3A, "centre": 0xC8C0B0}


def _scene(body: Body, q: NDArray[np.float64], fps: float, play: bool = True):  # noqa: ANN202
    import meshcat
    import meshcat.geometry as mg
    from meshcat.animation import Animation

    vis = meshcat.Visualizer()
    vis.delete()
    for k, part in enumerate(body.parts):
        vis["body"][f"{k:02d}_{part.name}"].set_object(
            mg.Ellipsoid(list(map(float, part.semi_axes))), mg.MeshLambertMaterial(color=_COLOURS[part.side])
        )
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.0, 0.3, 3.2])
    offset = np.array([np.mean(q[:, 0]), np.mean(q[:, 1]), np.mean(q[:, 2])])
    data = body.model.createData()
    anim = Animation(default_framerate=max(int(round(fps)), 1))
    for t in range(len(q)):
        centres, rots = body.part_poses(q[t], data)
        with anim.at_frame(vis, t) as frame:
            for k, part in enumerate(body.parts):
                mat = np.eye(4)
                mat[:3, :3] = CAMERA_TO_VIEWER @ rots[k]
                mat[:3, 3] = CAMERA_TO_VIEWER @ (centres[k] - offset)
                frame["body"][f"{k:02d}_{part.name}"].set_transform(mat)
    vis.set_animation(anim, play=play, repetitions=0)
    return vis


def write_page(path: str | Path, body: Body, q: NDArray[np.float64], fps: float = 30.0) -> Path:
    """Write one self-contained HTML page (no network needed) that plays the motion.

    Args:
        path: the .html file to write.
        body: the tracked body.
        q: (T, nq) configurations.
        fps: playback rate [1/s].
    """
    vis = _scene(body, q, fps)
    html = vis.static_html()
    proc = getattr(vis.window, "server_proc", None)  # the zmq server meshcat started for the export
    if proc is not None:
        proc.kill()
    out = Path(path)
    out.write_text(html)
    return out


def serve(body: Body, q: NDArray[np.float64], fps: float = 30.0) -> str:
    """Show the motion in the live meshcat viewer; returns its address."""
    vis = _scene(body, q, fps)
    return str(vis.url())
