"""The meshcat preview: the tracked motion as coloured ellipsoids, live or as one self-contained page."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pintrack.body import Body

# camera frame (x right, y down, z forward) to the viewer's world (z up, y away from the viewer)
CAMERA_TO_VIEWER = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
ROOT_HEIGHT_M = 0.9  # the root is shown this high above the viewer's ground grid (hips of a standing adult)
_COLOURS = {"left": 0x3A6FE0, "right": 0xE04A3A, "centre": 0xC8C0B0}


def add_parts(vis: object, body: Body) -> list[str]:
    """Add the body's colour-coded ellipsoids under ``body/`` of a meshcat visualizer; returns their names."""
    import meshcat.geometry as mg

    names = [f"{k:02d}_{part.name}" for k, part in enumerate(body.parts)]
    for name, part in zip(names, body.parts, strict=True):
        vis["body"][name].set_object(  # type: ignore[index]
            mg.Ellipsoid(list(map(float, part.semi_axes))), mg.MeshLambertMaterial(color=_COLOURS[part.side])
        )
    return names


def part_matrices(
    body: Body, q: NDArray[np.float64], offset: NDArray[np.float64], data: object = None
) -> NDArray[np.float64]:
    """(P, 4, 4) float64 viewer-frame placements of every part at q, with ``offset`` (3,) [m] taken off."""
    centres, rots = body.part_poses(q, data)  # type: ignore[arg-type]
    mats = np.tile(np.eye(4), (len(body.parts), 1, 1))
    mats[:, :3, :3] = CAMERA_TO_VIEWER @ rots
    mats[:, :3, 3] = (centres - offset) @ CAMERA_TO_VIEWER.T + [0.0, 0.0, ROOT_HEIGHT_M]
    return mats


def look_at(vis: object) -> None:
    """Aim meshcat's camera at a standing body from the front, as the video's camera sees it."""
    import meshcat.transformations as tf

    vis["/Cameras/default"].set_transform(tf.translation_matrix([0.0, 0.0, ROOT_HEIGHT_M]))  # type: ignore[index]
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.0, 0.1, 3.8])  # type: ignore[index]


def _scene(body: Body, q: NDArray[np.float64], fps: float, play: bool = True, quiet: bool = False):  # noqa: ANN202
    import meshcat
    from meshcat.animation import Animation

    # meshcat prints the address of the server it starts; a page written to a file has no use for it
    with contextlib.redirect_stdout(io.StringIO()) if quiet else contextlib.nullcontext():
        vis = meshcat.Visualizer()
    vis.delete()
    names = add_parts(vis, body)
    look_at(vis)
    offset = q[:, :3].mean(axis=0)
    data = body.model.createData()
    anim = Animation(default_framerate=max(int(round(fps)), 1))
    for t in range(len(q)):
        mats = part_matrices(body, q[t], offset, data)
        with anim.at_frame(vis, t) as frame:
            for name, mat in zip(names, mats, strict=True):
                frame["body"][name].set_transform(mat)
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
    vis = _scene(body, q, fps, quiet=True)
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
