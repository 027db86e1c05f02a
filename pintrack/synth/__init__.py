"""Synthetic ground truth: a textured, shaded performer of the body's ellipsoids, rendered from a motion."""

from pintrack.synth.motion import Motion, taichi_motion
from pintrack.synth.render import Renderer, RenderOptions

__all__ = ["Motion", "RenderOptions", "Renderer", "taichi_motion"]
