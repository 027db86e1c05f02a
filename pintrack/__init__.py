"""pintrack: markerless monocular tracking of articulated human motion on any URDF body (CPU only).

The public core: load a :class:`Body`, give a :class:`Tracker` the first frame's :class:`Pose`, and feed it
frames; each yields a :class:`FrameResult` in the URDF's own joint angles.
"""

from pintrack.body import Body, JointGroup, Part, default_body_path
from pintrack.camera import Camera
from pintrack.errors import (
    BodyError,
    InitError,
    NameNotFoundError,
    OptionError,
    PintrackError,
    ResultError,
    VideoError,
)
from pintrack.io import ResultLog, VideoReader, read_init, read_result, result_arrays, write_init, write_result
from pintrack.options import TrackerOptions
from pintrack.pose import Pose
from pintrack.tracker import FrameResult, Tracker

__all__ = [
    "Body",
    "BodyError",
    "Camera",
    "FrameResult",
    "InitError",
    "JointGroup",
    "NameNotFoundError",
    "OptionError",
    "Part",
    "PintrackError",
    "Pose",
    "ResultError",
    "ResultLog",
    "Tracker",
    "TrackerOptions",
    "VideoError",
    "VideoReader",
    "default_body_path",
    "read_init",
    "read_result",
    "result_arrays",
    "write_init",
    "write_result",
]
__version__ = "0.1.0"
