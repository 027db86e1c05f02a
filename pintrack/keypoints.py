"""2D keypoints of a person (MediaPipe 33-landmark or COCO 17-keypoint layout) and where they sit on a body.

A keypoint file is JSON in one of these shapes:

- the MediaPipe dump in ../shared/data/video: ``{clip: {"landmark_names": [33 names], "width", "height",
  "frames": [[[x_px, y_px, visibility] * 33] per frame]}}`` (pick the clip by name; one clip needs none);
- one clip on its own: ``{"landmark_names": [...], "width", "height", "frames": [...]}``, where
  ``landmark_names`` may be left out when there are 33 (MediaPipe) or 17 (COCO) points a frame;
- COCO's person annotation: ``{"keypoints": [x, y, v] * 17, ...}`` (v in {0, 1, 2}: 0 is not labelled), or a
  list of such annotations (the first is used).

Pixel coordinates follow the camera convention: (0, 0) is the top-left corner of the top-left pixel.

A body's *keypoint map* says which body point each named keypoint is: ``{keypoint name: {"link": link name,
"point": [x, y, z] in that link's frame [m]}}``. The default body's map is ``models/human28.keypoints.json``;
any body's map is looked up beside its URDF as ``<urdf stem>.keypoints.json``, so no body's names live here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from pintrack.body import Body
from pintrack.errors import KeypointError, NameNotFoundError
from pintrack.io import read_json

MEDIAPIPE_33 = (
    "nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner", "right_eye", "right_eye_outer",
    "left_ear", "right_ear", "mouth_left", "mouth_right", "left_shoulder", "right_shoulder", "left_elbow",
    "right_elbow", "left_wrist", "right_wrist", "left_pinky", "right_pinky", "left_index", "right_index",
    "left_thumb", "right_thumb", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle",
    "left_heel", "right_heel", "left_foot_index", "right_foot_index",
)  # fmt: skip
COCO_17 = (
    "nose", "left_eye", "right_eye", "left_ear", "right_ear", "left_shoulder", "right_shoulder", "left_elbow",
    "right_elbow", "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle",
    "right_ankle",
)  # fmt: skip
LAYOUTS = {"mediapipe": MEDIAPIPE_33, "coco": COCO_17}


@dataclass(frozen=True)
class Keypoints:
    """The 2D keypoints of one frame.

    Attributes:
        names: (K,) keypoint names (the person's own left and right).
        pixels: (K, 2) float64 image positions (u, v) [px].
        visibility: (K,) float64 confidence in [0, 1] (0: not detected).
        width: image width [px], or 0 when the file does not say.
        height: image height [px], or 0 when the file does not say.
    """

    names: tuple[str, ...]
    pixels: NDArray[np.float64]
    visibility: NDArray[np.float64]
    width: int = 0
    height: int = 0

    def get(self, name: str) -> tuple[NDArray[np.float64], float]:
        """(2,) pixel position [px] and visibility of a keypoint by name.

        Raises:
            NameNotFoundError: no keypoint has that name.
        """
        if name not in self.names:
            raise NameNotFoundError("keypoint", name, self.names)
        i = self.names.index(name)
        return self.pixels[i], float(self.visibility[i])


@dataclass(frozen=True)
class KeypointTrack:
    """The keypoints of every frame of one clip.

    Attributes:
        names: (K,) keypoint names.
        pixels: (T, K, 2) float64 image positions [px].
        visibility: (T, K) float64 confidence in [0, 1].
        width: image width [px] (0 when unknown).
        height: image height [px] (0 when unknown).
    """

    names: tuple[str, ...]
    pixels: NDArray[np.float64]
    visibility: NDArray[np.float64]
    width: int = 0
    height: int = 0

    def __len__(self) -> int:
        """Number of frames."""
        return len(self.pixels)

    def frame(self, index: int) -> Keypoints:
        """The keypoints of frame ``index``.

        Raises:
            KeypointError: the clip has no such frame.
        """
        if not 0 <= index < len(self):
            raise KeypointError(f"keypoint frame {index} out of range: the clip has {len(self)} frames")
        return Keypoints(self.names, self.pixels[index], self.visibility[index], self.width, self.height)


def _frames_array(frames: Any, where: str, n_names: int | None) -> NDArray[np.float64]:
    try:
        arr = np.asarray(frames, dtype=np.float64)
    except (ValueError, TypeError):
        raise KeypointError(f"{where}: 'frames' must be a list of frames of [x, y, visibility] points") from None
    if arr.ndim != 3 or arr.shape[2] not in (2, 3) or len(arr) == 0:
        raise KeypointError(f"{where}: 'frames' must be a non-empty list of frames of [x, y, visibility] points")
    if n_names is not None and arr.shape[1] != n_names:
        raise KeypointError(f"{where}: frames have {arr.shape[1]} points but {n_names} landmark names")
    if arr.shape[2] == 2:
        arr = np.concatenate([arr, np.ones(arr.shape[:2] + (1,))], axis=2)
    return arr


def _layout_names(n: int, where: str) -> tuple[str, ...]:
    for names in LAYOUTS.values():
        if len(names) == n:
            return names
    raise KeypointError(f"{where}: {n} points a frame and no 'landmark_names'; the layouts known are "
                        f"mediapipe (33) and coco (17)")


def _clip_track(doc: dict[str, Any], where: str) -> KeypointTrack:
    names = doc.get("landmark_names")
    if names is not None and not (isinstance(names, list) and all(isinstance(n, str) for n in names)):
        raise KeypointError(f"{where}: 'landmark_names' must be a list of strings")
    arr = _frames_array(doc["frames"], where, None if names is None else len(names))
    names_t = tuple(names) if names is not None else _layout_names(arr.shape[1], where)
    width, height = doc.get("width", 0), doc.get("height", 0)
    if not all(isinstance(v, int) and v >= 0 for v in (width, height)):
        raise KeypointError(f"{where}: 'width' and 'height' must be non-negative integers")
    vis = np.clip(np.nan_to_num(arr[..., 2], nan=0.0), 0.0, 1.0)
    pixels = arr[..., :2]
    vis[~np.all(np.isfinite(pixels), axis=-1)] = 0.0
    return KeypointTrack(names_t, np.nan_to_num(pixels), vis, width, height)


def _coco_track(annotations: list[Any], where: str) -> KeypointTrack:
    rows = []
    for ann in annotations:
        kp = ann.get("keypoints") if isinstance(ann, dict) else None
        if not isinstance(kp, list) or len(kp) != 3 * len(COCO_17):
            raise KeypointError(f"{where}: a COCO annotation needs 'keypoints' with {3 * len(COCO_17)} numbers")
        rows.append(kp)
    arr = _frames_array([np.reshape(r, (-1, 3)).tolist() for r in rows], where, len(COCO_17))
    vis = (arr[..., 2] > 0).astype(np.float64)  # COCO's v: 0 not labelled, 1 labelled but hidden, 2 visible
    return KeypointTrack(COCO_17, arr[..., :2], vis)


def read_keypoints(path: str | Path, clip: str | None = None) -> KeypointTrack:
    """Read a keypoint file (see the module docstring for the shapes it takes).

    Args:
        path: the JSON file.
        clip: which clip of a multi-clip file (by key, e.g. "book.mkv"; also matched by file stem).

    Raises:
        KeypointError: missing or malformed file, or a clip that is not in it (naming the ones that are).
    """
    p = Path(path)
    where = f"keypoint file {str(p)!r}"
    doc = read_json(p, "keypoint file", KeypointError)
    if isinstance(doc, list):
        return _coco_track(doc, where)
    if not isinstance(doc, dict):
        raise KeypointError(f"{where} must hold a JSON object or a list of COCO annotations")
    if "keypoints" in doc:
        return _coco_track([doc], where)
    if "frames" in doc:
        return _clip_track(doc, where)
    clips = {k: v for k, v in doc.items() if isinstance(v, dict) and "frames" in v}
    if not clips:
        raise KeypointError(f"{where} has no 'frames', no 'keypoints' and no clips holding frames")
    if clip is None:
        if len(clips) > 1:
            raise KeypointError(f"{where} holds several clips; choose one of [{', '.join(clips)}]")
        clip = next(iter(clips))
    key = clip if clip in clips else next((k for k in clips if Path(k).stem == Path(clip).stem), None)
    if key is None:
        raise NameNotFoundError("clip", clip, clips)
    return _clip_track(clips[key], f"{where} clip {key!r}")


@dataclass(frozen=True)
class KeypointMap:
    """Where each named keypoint sits on a body.

    Attributes:
        names: (M,) keypoint names.
        links: (M,) the link each sits on.
        points: (M, 3) float64 positions in the links' frames [m].
    """

    names: tuple[str, ...]
    links: tuple[str, ...]
    points: NDArray[np.float64]

    def project(
        self, body: Body, q: NDArray[np.float64], scale_px_per_m: float, size: tuple[int, int],
        names: tuple[str, ...] | None = None, data: pin.Data | None = None,
    ) -> NDArray[np.float64]:
        """Image positions of the body's keypoints at a pose.

        Args:
            body: the body the map belongs to.
            q: (nq,) configuration.
            scale_px_per_m: projection scale [px/m].
            size: (width, height) of the image [px].
            names: which keypoints (default: all of the map's, in its order).
            data: Pinocchio data to reuse.

        Returns:
            (M, 2) float64 pixel positions (u, v) [px].

        Raises:
            NameNotFoundError: a name the map does not have.
        """
        data = body.model.createData() if data is None else data
        pin.framesForwardKinematics(body.model, data, q)
        out = []
        for name in self.names if names is None else names:
            if name not in self.names:
                raise NameNotFoundError("keypoint", name, self.names)
            i = self.names.index(name)
            out.append(data.oMf[body.model.getFrameId(self.links[i])].act(self.points[i]))
        world = np.array(out).reshape(-1, 3)
        return scale_px_per_m * world[:, :2] + np.array([size[0] / 2.0, size[1] / 2.0])


def keypoint_map_path(body: Body) -> Path:
    """The keypoint map that goes with a body: ``<urdf stem>.keypoints.json`` beside its URDF."""
    return body.path.with_suffix(".keypoints.json")


def read_keypoint_map(body: Body, path: str | Path | None = None) -> KeypointMap:
    """Read a body's keypoint map (by default the one beside its URDF).

    Raises:
        KeypointError: the file is missing or malformed.
        NameNotFoundError: a link that the body does not have.
    """
    p = keypoint_map_path(body) if path is None else Path(path)
    where = f"keypoint map {str(p)!r}"
    doc = read_json(p, "keypoint map", KeypointError, "; give the body's map with --keypoint-map")
    if not isinstance(doc, dict) or not doc:
        raise KeypointError(f"{where} must map keypoint names to {{'link': ..., 'point': [x, y, z]}}")
    names, links, points = [], [], []
    for name, entry in doc.items():
        ok = isinstance(entry, dict) and isinstance(entry.get("link"), str)
        pt = entry.get("point", [0.0, 0.0, 0.0]) if ok else None
        if not ok or not (isinstance(pt, list) and len(pt) == 3 and all(isinstance(v, int | float) for v in pt)):
            raise KeypointError(f"{where}: entry {name!r} must be {{'link': name, 'point': [x, y, z]}}")
        if entry["link"] not in body.link_names:
            raise NameNotFoundError("link", entry["link"], body.link_names)
        names.append(name)
        links.append(entry["link"])
        points.append([float(v) for v in pt])
    return KeypointMap(tuple(names), tuple(links), np.array(points, dtype=np.float64))
