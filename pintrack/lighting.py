"""One distant light shared by every part: how a surface point's brightness changes as its normal turns.

A Lambertian surface under an ambient term and one distant light has brightness
``albedo * a * (1 + max(n . m, 0))``: n is the outward unit normal and m the light's direction scaled by its
strength relative to the ambient a. A template pixel taken when its normal was n0 and seen now with normal n1
is then expected at ``value * S(n1) / S(n0)``. That ratio varies across a part that turns: one side brightens
while the other darkens, which the part's brightness gain and offset cannot take up, and which the solve
otherwise explains by rolling the part about its long axis (a forearm's pronation ran 30 degrees off in 6
frames of a whole-body turn, BENCHMARKS.md). The light is one vector for the whole body, so it cannot take up
one part's misalignment the way a shading field per part did.

Only the light's components in the plane the normals turn in are seen: a turn about the vertical tells
nothing of the light's vertical component, which a prior holds at its last value.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pintrack.robust import CAUCHY_WIDTH, residual_scale

MAX_LIGHT = 3.0  # the light's strength is kept within this many times the ambient's


def shading(normals: NDArray[np.float64], light: NDArray[np.float64]) -> NDArray[np.float64]:
    """Relative brightness of surface points under the light.

    Args:
        normals: (N, 3) outward unit normals, in the light's frame.
        light: (3,) the light's direction times its strength relative to the ambient.

    Returns:
        (N,) float64 ``1 + max(n . light, 0)`` (1: lit by the ambient alone).
    """
    return 1.0 + np.maximum(normals @ light, 0.0)


def relit(value: NDArray[np.float64], normal_then: NDArray[np.float64], normal_now: NDArray[np.float64],
          light: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N,) float64 template brightness [grey] as the light shows it with the points' normals turned.

    Args:
        value: (N,) template brightness [grey], taken with the normals ``normal_then``.
        normal_then: (N, 3) the points' unit normals when the template was taken (camera frame).
        normal_now: (N, 3) their unit normals now (camera frame).
        light: (3,) the light (camera frame, see :func:`shading`).
    """
    return value * shading(normal_now, light) / shading(normal_then, light)


def relit_turn_rate(value: NDArray[np.float64], normal_then: NDArray[np.float64], normal_now: NDArray[np.float64],
                    light: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 3) float64 how :func:`relit` brightness changes as each point's part turns [grey/rad].

    A turn by the small rotation vector w moves a normal n by w x n, so n . light by w . (n x light): the
    relit brightness changes by ``value / S(n then) * [n now . light > 0] * (n now x light) . w``.

    Args:
        value: (N,) template brightness [grey].
        normal_then: (N, 3) unit normals when the template was taken (camera frame).
        normal_now: (N, 3) unit normals now (camera frame).
        light: (3,) the light (camera frame, see :func:`shading`).
    """
    lit = (normal_now @ light > 0.0) / shading(normal_then, light)
    return np.asarray((value * lit)[:, None] * np.cross(normal_now, light), dtype=np.float64)


def light_step(value: NDArray[np.float64], normal_then: NDArray[np.float64], normal_now: NDArray[np.float64],
               light: NDArray[np.float64], prior: NDArray[np.float64], gain: NDArray[np.float64],
               bias: NDArray[np.float64], frame: NDArray[np.float64], weight: NDArray[np.float64],
               ridge: float) -> NDArray[np.float64]:
    """One robust Gauss-Newton step of the light, the template's gain and offset held.

    Minimises ``sum w rho(frame - (gain relit(value) + bias)) + ridge sum(w) |light - prior|^2`` (Cauchy
    weights at 2.385 times the residuals' robust scale, so background leaking onto a lost limb does not
    tilt the light).

    Args:
        value: (N,) template brightness [grey].
        normal_then: (N, 3) unit normals when the template was taken (camera frame).
        normal_now: (N, 3) unit normals now (camera frame).
        light: (3,) the light the step starts from.
        prior: (3,) the light the prior holds to (the last frame's).
        gain: (N,) each pixel's brightness gain.
        bias: (N,) each pixel's brightness offset [grey].
        frame: (N,) the frame's brightness where the points land now [grey].
        weight: (N,) per-pixel weights (0: not seen).
        ridge: the prior's weight per unit of pixel weight [grey^2 per unit of light squared].

    Returns:
        (3,) float64 the light after the step, its strength at most :data:`MAX_LIGHT`.
    """
    dot_then, dot_now = normal_then @ light, normal_now @ light
    s_then = 1.0 + np.maximum(dot_then, 0.0)
    s_now = 1.0 + np.maximum(dot_now, 0.0)
    residual = frame - (gain * value * s_now / s_then + bias)
    # d(s_now / s_then)/d light; at the kink (n . light = 0, as at light 0) the lit side's slope, so the
    # first step from no light can start
    lit_then = (dot_then >= 0.0)[:, None] * normal_then
    lit_now = (dot_now >= 0.0)[:, None] * normal_now
    jac = (gain * value / s_then**2)[:, None] * (lit_now * s_then[:, None] - lit_then * s_now[:, None])
    seen = weight > 0
    scale = CAUCHY_WIDTH * residual_scale(residual, seen)
    w = weight / (1.0 + (residual / scale) ** 2)
    lam = ridge * max(float(np.sum(weight)), 1.0)
    hess = (jac * w[:, None]).T @ jac + lam * np.eye(3)
    new = light + np.linalg.solve(hess, jac.T @ (w * residual) - lam * (light - prior))
    strength = float(np.linalg.norm(new))
    return new * (MAX_LIGHT / strength) if strength > MAX_LIGHT else new


def light_from_shading(value: NDArray[np.float64], normal: NDArray[np.float64], part: NDArray[np.intp],
                       weight: NDArray[np.float64], n_parts: int, steps: int = 60) -> NDArray[np.float64]:
    """The light that best explains one image's shading across the parts, each part of its own albedo.

    Fits ``value ~ a_k (1 + max(n . light, 0))`` by robust Gauss-Newton on the light, each part's albedo
    ``a_k`` refitted in closed form before each step (Cauchy weights at 2.385 times the residuals' robust
    scale, so a part's texture counts as noise about its shading). From no light the first step takes the
    lit side's slope everywhere, as :func:`light_step` does. Why: the light :func:`light_step` fits from frame
    to frame starts at none and learns only from normals that turn, slowly; a limb that rolls under a light
    the tracker does not know keeps its shading where it was in the image, which holds the roll back.

    Args:
        value: (N,) the image's brightness at the parts' pixels [grey].
        normal: (N, 3) their outward unit normals (camera frame).
        part: (N,) their parts.
        weight: (N,) per-pixel weights (0: not seen).
        n_parts: P.
        steps: at most this many Gauss-Newton steps (the albedo refitted between them makes each short of
            the whole way: about forty are needed from no light), fewer once a step moves the light by
            under 1e-4.

    Returns:
        (3,) float64 the camera-frame light (see :func:`shading`), its strength at most :data:`MAX_LIGHT`.
    """
    light = np.zeros(3)
    robust = np.ones(len(value))
    seen = weight > 0
    for _ in range(steps):
        dot = normal @ light
        s = 1.0 + np.maximum(dot, 0.0)
        w = weight * robust
        albedo = np.bincount(part, w * value * s, n_parts) / np.maximum(np.bincount(part, w * s * s, n_parts), 1e-9)
        a = albedo[part]
        residual = value - a * s
        scale = CAUCHY_WIDTH * residual_scale(residual, seen)
        robust = 1.0 / (1.0 + (residual / scale) ** 2)
        w = weight * robust
        jac = (a * (dot >= 0.0))[:, None] * normal  # d(a s)/d light, the lit side's slope at the kink
        hess = (jac * w[:, None]).T @ jac + 1e-6 * max(float(np.sum(w)), 1.0) * np.eye(3)
        step = np.linalg.solve(hess, jac.T @ (w * residual))
        light = light + step
        strength = float(np.linalg.norm(light))
        if strength > MAX_LIGHT:
            light *= MAX_LIGHT / strength
        if float(np.linalg.norm(step)) < 1e-4:
            break
    return light
