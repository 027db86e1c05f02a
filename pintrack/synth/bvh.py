"""A BVH (Biovision hierarchy) reader: skeleton, channels and motion, and global joint positions."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pintrack.errors import PintrackError
from pintrack.reparam import axis_angle_matrix

_AXES = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]), "Z": np.array([0.0, 0.0, 1.0])}


class BvhError(PintrackError):
    """A BVH file that is missing or malformed."""


@dataclass(frozen=True)
class Bvh:
    """A BVH clip.

    Attributes:
        names: joint names (End Sites are named "<parent>_end").
        parents: parent index per joint (-1 for the root).
        offsets: (J, 3) float64 joint offsets from the parent [file units].
        channels: per joint, its channel names in file order (e.g. ("Zrotation", "Yrotation", "Xrotation")).
        motion: (F, C) float64 channel values per frame (degrees for rotations).
        frame_time: seconds per frame.
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: NDArray[np.float64]
    channels: tuple[tuple[str, ...], ...]
    motion: NDArray[np.float64]
    frame_time: float

    def index(self, name: str) -> int:
        """Index of a joint by name."""
        if name not in self.names:
            raise BvhError(f"joint {name!r} not in the BVH [{', '.join(self.names)}]")
        return self.names.index(name)

    def global_transforms(self, frame: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Global rotations (J, 3, 3) and positions (J, 3) [file units] of every joint at one frame.

        A joint's local transform is a translation by its offset (plus any position channels) followed by
        its rotation channels applied in file order (intrinsic): e.g. Z Y X gives Rz Ry Rx.
        """
        n = len(self.names)
        rots = np.empty((n, 3, 3))
        pos = np.empty((n, 3))
        vals = self.motion[frame]
        col = 0
        for j in range(n):
            t = self.offsets[j].copy()
            r = np.eye(3)
            for ch in self.channels[j]:
                v = vals[col]
                col += 1
                if ch.endswith("position"):
                    t = t + v * _AXES[ch[0]]
                else:
                    r = r @ axis_angle_matrix(_AXES[ch[0]], np.radians(v))
            p = self.parents[j]
            if p < 0:
                rots[j], pos[j] = r, t
            else:
                rots[j] = rots[p] @ r
                pos[j] = rots[p] @ t + pos[p]
        return rots, pos


def read_bvh(path: str | Path) -> Bvh:
    """Read a BVH file.

    Raises:
        BvhError: the file is missing or malformed.
    """
    p = Path(path)
    if not p.is_file():
        raise BvhError(f"BVH file {str(p)!r} not found")
    tokens = p.read_text(errors="replace").split()
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[tuple[str, ...]] = []
    stack: list[int] = []
    i = 0
    try:
        if tokens[i] != "HIERARCHY":
            raise BvhError(f"{str(p)!r} does not start with HIERARCHY")
        i += 1
        while tokens[i] != "MOTION":
            tok = tokens[i]
            if tok in ("ROOT", "JOINT"):
                names.append(tokens[i + 1])
                parents.append(stack[-1] if stack else -1)
                i += 2
            elif tok == "End":
                names.append(f"{names[stack[-1]]}_end")
                parents.append(stack[-1])
                channels.append(())
                i += 2
            elif tok == "{":
                stack.append(len(names) - 1)
                i += 1
            elif tok == "}":
                stack.pop()
                i += 1
            elif tok == "OFFSET":
                offsets.append([float(x) for x in tokens[i + 1 : i + 4]])
                i += 4
            elif tok == "CHANNELS":
                k = int(tokens[i + 1])
                channels.append(tuple(tokens[i + 2 : i + 2 + k]))
                i += 2 + k
            else:
                raise BvhError(f"{str(p)!r}: unexpected token {tok!r} in HIERARCHY")
        n_frames = int(tokens[i + 2])
        frame_time = float(tokens[i + 5])
        values = np.array([float(x) for x in tokens[i + 6 :]])
    except (IndexError, ValueError) as exc:
        raise BvhError(f"{str(p)!r} is not a valid BVH file: {exc}") from None
    n_ch = sum(len(c) for c in channels)
    if len(offsets) != len(names) or n_ch == 0 or values.size < n_frames * n_ch:
        raise BvhError(f"{str(p)!r} is not a valid BVH file: motion does not match the hierarchy")
    return Bvh(
        names=tuple(names), parents=tuple(parents), offsets=np.array(offsets), channels=tuple(channels),
        motion=values[: n_frames * n_ch].reshape(n_frames, n_ch), frame_time=frame_time,
    )
