"""The exception hierarchy: every error pintrack raises on user input derives from PintrackError."""

from __future__ import annotations

from collections.abc import Iterable


class PintrackError(Exception):
    """Root of every error pintrack raises on bad input or a failed run.

    The command line prints ``str(error)`` on one line and exits non-zero.
    """


class BodyError(PintrackError):
    """A body URDF that cannot be loaded or tracked (missing, malformed, unsupported joints, no geometry)."""


class NameNotFoundError(PintrackError, KeyError):
    """A name (link, joint, format) that is not among the valid ones.

    Attributes:
        kind: what was looked up ("link", "joint", ...).
        name: the offending name.
        valid: the names that exist.
    """

    def __init__(self, kind: str, name: str, valid: Iterable[str]) -> None:
        self.kind = kind
        self.name = name
        self.valid = tuple(valid)
        super().__init__(f"{kind} {name!r} not in [{', '.join(self.valid)}]")

    def __str__(self) -> str:
        return self.args[0]


class InitError(PintrackError):
    """An initial-pose file or pose that is missing, malformed or impossible."""


class OptionError(PintrackError):
    """A tracker option given as text (``--set NAME=VALUE``) whose value cannot be read as the option's type."""


class VideoError(PintrackError):
    """A video that is missing, unreadable, empty, or whose frames change size."""


class ResultError(PintrackError):
    """A result file that is missing or malformed, or an output path that cannot be written."""


class KeypointError(PintrackError):
    """A keypoint file or keypoint map that is missing or malformed, or too few keypoints to fit a pose."""
