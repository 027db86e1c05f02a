"""The tracker's compiled code (numba): the photometric evaluation's, the silhouette term's and the rasteriser's loops.

At the few thousand pixels of a template, numpy's per-call overhead, not its arithmetic, was most of an
evaluation's cost: thirty-odd array operations, each a pass over every pixel. The evaluation here is three
compiled passes instead (about 0.5 ms against 1.2 ms for the numpy code it replaced, on the core issue's
131_01 rendering at 320x240). What they compute is spelled out in :mod:`pintrack.constraints` (the rows of
[A | B]), :mod:`pintrack.lighting` (the relighting) and :class:`pintrack.tracker.Tracker` (the brightness
gain and offset, the robust cost). The decomposition of a spherical joint's rotation into its URDF angles
(:func:`pintrack.reparam.decompose`), called at every step for every re-parametrised joint, is here too, and
the z-buffer loop of :func:`pintrack.raster.rasterize` (0.4 ms a full frame against 1.8 ms in numpy, which
made a dozen full-frame temporaries per part). So are the search's scores (:mod:`pintrack.search`): each
sample's chain frames composed and every model point sampled in one pass, 4 to 7 times faster than the numpy
code they replaced, which built a (samples, points) array for each of a dozen steps. The small loops that run
at every solver step (the pixel flow of the step prior's anchors, the per-part feature maps of the normal
equations, the relit template's factors) are here for the same reason: numpy's calls cost most of them.

Everything compiles on first use (10-15 s, once: numba's ``cache=True`` keeps the machine code
beside this file, or under the user's cache directory where that is not writable); :func:`warm_up` does it
ahead of a timed run. The compiled code is written in scalars: numba's array expressions and its LAPACK
wrappers took it half a minute to compile.
"""

from __future__ import annotations

import time
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

# the brightness fit's ridge towards gain 1 [grey^2] (keeps flat, textureless parts from fitting an arbitrary
# gain), and the least weight a part's pixels must sum to before it is fitted at all
_GAIN_RIDGE, _MIN_FIT_WEIGHT = 4.0, 20.0


class Rows(NamedTuple):
    """More rows of the normal equations at some of a template's pixels (the silhouette term's).

    Attributes:
        pixel: (M,) int the pixels' indices in the template.
        gradient: (M, 2) float64 the rows' image gradient [per level px].
        weight: (M,) float64 their weights.
        residual: (M,) float64 their residuals.
    """

    pixel: NDArray[np.intp]
    gradient: NDArray[np.float64]
    weight: NDArray[np.float64]
    residual: NDArray[np.float64]


_NO_ROWS = Rows(np.zeros(0, dtype=np.intp), np.zeros((0, 2)), np.zeros(0), np.zeros(0))


@njit(cache=True, nogil=True, inline="always")
def _bilinear(stack: Any, u: float, v: float) -> Any:  # pragma: no cover
    # (I, Ix, Iy) bilinear at (u, v), pixel centres at integers, u and v within the image (w - 1, h - 1)
    h, w = stack.shape[0], stack.shape[1]
    u0, v0 = int(u), int(v)  # non-negative: truncation is the floor
    u1, v1 = min(u0 + 1, w - 1), min(v0 + 1, h - 1)
    fu, fv = u - u0, v - v0
    a00, a01, a10, a11 = (1.0 - fu) * (1.0 - fv), fu * (1.0 - fv), (1.0 - fu) * fv, fu * fv
    r0, r1 = stack[v0], stack[v1]
    return (a00 * r0[u0, 0] + a01 * r0[u1, 0] + a10 * r1[u0, 0] + a11 * r1[u1, 0],
            a00 * r0[u0, 1] + a01 * r0[u1, 1] + a10 * r1[u0, 1] + a11 * r1[u1, 1],
            a00 * r0[u0, 2] + a01 * r0[u1, 2] + a10 * r1[u0, 2] + a11 * r1[u1, 2])


@njit(cache=True, nogil=True)
def _photometric(stack: Any, frames: Any, local: Any, part: Any, value: Any, weight: Any, group: Any,
                 gain: Any, bias: Any, scale: float, cx: float, cy: float, light: Any, normal: Any,
                 normal_cam: Any, gain_lo: float, gain_hi: float, relight: bool, fit: bool) -> Any:  # pragma: no cover
    n, h, w = part.shape[0], stack.shape[0], stack.shape[1]
    points = np.empty((n, 3))
    gradient = np.empty((n, 2))
    seen = np.empty(n)
    w_in = np.empty(n)
    expected = np.empty(n)
    residual = np.empty(n)
    sums = np.zeros((gain.shape[0], 5))
    if relight:  # value * S(n now) / S(n then), S(n) = 1 + max(n . light, 0)
        # a pass of its own, a run of one part's pixels at a time (one frame for the run): in the pass below
        # its division waited on the samples, and the pass took half as long again as it does now
        i0 = 0
        while i0 < n:
            kp, i1 = part[i0], i0 + 1
            while i1 < n and part[i1] == kp:
                i1 += 1
            f00, f10, f20 = frames[kp, 0, 0], frames[kp, 1, 0], frames[kp, 2, 0]
            f01, f11, f21 = frames[kp, 0, 1], frames[kp, 1, 1], frames[kp, 2, 1]
            f02, f12, f22 = frames[kp, 0, 2], frames[kp, 1, 2], frames[kp, 2, 2]
            l0, l1, l2 = light[0], light[1], light[2]
            for i in range(i0, i1):
                nx, ny, nz = normal[i, 0], normal[i, 1], normal[i, 2]
                now = ((nx * f00 + ny * f10 + nz * f20) * l0
                       + (nx * f01 + ny * f11 + nz * f21) * l1
                       + (nx * f02 + ny * f12 + nz * f22) * l2)
                then = normal_cam[i, 0] * l0 + normal_cam[i, 1] * l1 + normal_cam[i, 2] * l2
                expected[i] = value[i] * ((1.0 + max(now, 0.0)) / (1.0 + max(then, 0.0)))
            i0 = i1
    else:
        expected[:] = value
    for i in range(n):
        f = frames[part[i]]
        lx, ly, lz = local[i, 0], local[i, 1], local[i, 2]
        px = lx * f[0, 0] + ly * f[1, 0] + lz * f[2, 0] + f[3, 0]
        py = lx * f[0, 1] + ly * f[1, 1] + lz * f[2, 1] + f[3, 1]
        points[i, 0], points[i, 1] = px, py
        points[i, 2] = lx * f[0, 2] + ly * f[1, 2] + lz * f[2, 2] + f[3, 2]
        # bilinear at pixel centres (+0.5), the border replicated, as Level.sample (OpenCV's remap)
        u, v = px * scale + cx - 0.5, py * scale + cy - 0.5
        inside = u >= 0.0 and v >= 0.0 and u <= w - 1.0 and v <= h - 1.0
        s0, gradient[i, 0], gradient[i, 1] = _bilinear(stack, min(max(u, 0.0), w - 1.0), min(max(v, 0.0), h - 1.0))
        seen[i] = s0
        wi = weight[i] if inside else 0.0
        w_in[i] = wi
        x = expected[i]
        g = group[i]
        wx = wi * x
        sums[g, 0] += wi
        sums[g, 1] += wx
        sums[g, 2] += wi * s0
        sums[g, 3] += wx * x
        sums[g, 4] += wx * s0
    if fit:
        for g in range(gain.shape[0]):
            sw = max(sums[g, 0], 1e-9)
            mx, my = sums[g, 1] / sw, sums[g, 2] / sw
            if sums[g, 0] > _MIN_FIT_WEIGHT:
                k = (sums[g, 4] / sw - mx * my + _GAIN_RIDGE) / (sums[g, 3] / sw - mx * mx + _GAIN_RIDGE)
                gain[g] = min(max(k, gain_lo), gain_hi)
                bias[g] = my - gain[g] * mx
            else:
                gain[g], bias[g] = min(max(1.0, gain_lo), gain_hi), 0.0
    for i in range(n):
        residual[i] = seen[i] - (gain[group[i]] * expected[i] + bias[group[i]])
    return points, gradient, seen, w_in, expected, residual


def photometric_residuals(
    stack: NDArray[np.float32], frames: NDArray[np.float64], local: NDArray[np.float64], part: NDArray[np.intp],
    value: NDArray[np.float64], weight: NDArray[np.float64], group: NDArray[np.intp], gain: NDArray[np.float64],
    bias: NDArray[np.float64], scale_px_per_m: float, centre: NDArray[np.float64],
    light: NDArray[np.float64] | None, normal: NDArray[np.float64], normal_cam: NDArray[np.float64],
    gain_range: tuple[float, float] | None,
) -> tuple[NDArray[np.float64], ...]:
    """A template's pixels at a pose: where they land, what the frame shows there, and the residual.

    Each pixel's joint-frame point is carried to the camera frame by its part's joint frame and projected;
    the frame's (I, Ix, Iy) is sampled there (bilinear, as :meth:`pintrack.image.Level.sample`). With a
    light, the template brightness is relit for the normal's turn (:func:`pintrack.lighting.relit`). With a
    gain range, each group's (source and part's) brightness gain and offset are fitted (weighted least
    squares of frame on template, a ridge towards gain 1, clipped to the range) and written into ``gain``
    and ``bias``; without one they are used as given.

    Args:
        stack: (H, W, 3) float32 the level's (I, Ix, Iy) [grey, grey/px].
        frames: (P, 4, 3) float64 each part's joint frame as a right factor (``[p, 1] @ F[k]``) [m].
        local: (N, 3) float64 joint-frame points [m].
        part: (N,) int their parts.
        value: (N,) float64 template brightness [grey].
        weight: (N,) float64 template weights.
        group: (N,) int each pixel's gain group (``source * P + part``).
        gain: (G,) float64 brightness gain per group (written with a gain range).
        bias: (G,) float64 brightness offset per group [grey] (written with a gain range).
        scale_px_per_m: the level's projection scale [px/m].
        centre: (2,) float64 the level's image centre [px].
        light: (3,) float64 the camera-frame light, or None not to relight.
        normal: (N, 3) float64 joint-frame unit normals (read only with a light).
        normal_cam: (N, 3) float64 camera-frame unit normals when the template was taken (with a light).
        gain_range: (lowest, highest) gain, or None to keep ``gain`` and ``bias``.

    Returns:
        points (N, 3) camera-frame [m], gradient (N, 2) (Ix, Iy) [grey/px], brightness (N,) seen [grey],
        weight (N,) the template weights with pixels outside the image at 0, expected (N,) the template
        brightness relit [grey], residual (N,) seen minus gain times expected minus offset [grey]; float64.
    """
    relight = light is not None
    lit = np.zeros(3) if light is None else np.asarray(light, dtype=np.float64)
    lo, hi = (1.0, 1.0) if gain_range is None else (float(gain_range[0]), float(gain_range[1]))
    out = _photometric(stack, np.ascontiguousarray(frames), local, part, value, weight, group, gain, bias,
                       float(scale_px_per_m), float(centre[0]), float(centre[1]), lit, normal, normal_cam, lo, hi,
                       relight, gain_range is not None)
    return tuple(out)


@njit(cache=True, nogil=True)
def _outside(stack: Any, points: Any, part: Any, rows: Any, weight: Any, scale: float, cx: float, cy: float,
             alpha: float, c: float, n_parts: int) -> Any:  # pragma: no cover
    n, h, w = rows.shape[0], stack.shape[0], stack.shape[1]
    index = np.empty(n, dtype=np.intp)
    gradient = np.empty((n, 2))
    robust_weight = np.empty(n)
    residual = np.empty(n)
    part_cost = np.zeros(n_parts)
    cost = 0.0
    j = 0
    for i in range(n):
        if not rows[i] or weight[i] <= 0.0:
            continue
        u, v = points[i, 0] * scale + cx - 0.5, points[i, 1] * scale + cy - 0.5
        if not (u >= 0.0 and v >= 0.0 and u <= w - 1.0 and v <= h - 1.0):
            continue  # outside the frame: no distance, no pull
        d, gx, gy = _bilinear(stack, u, v)
        if d == 0.0 and gx == 0.0 and gy == 0.0:
            continue  # deep in the foreground (most of the body): a row of zeros, left out
        r2 = (d / c) ** 2
        rho = alpha * 0.5 * c * c * np.log1p(r2)
        index[j] = i
        gradient[j, 0], gradient[j, 1] = gx, gy
        residual[j] = d
        robust_weight[j] = alpha / (1.0 + r2)
        cost += rho
        part_cost[part[i]] += rho
        j += 1
    return index[:j], gradient[:j], robust_weight[:j], residual[:j], cost, part_cost


def outside_rows(
    stack: NDArray[np.float32], points: NDArray[np.float64], part: NDArray[np.intp], rows: NDArray[np.bool_],
    weight: NDArray[np.float64], scale_px_per_m: float, centre: NDArray[np.float64], term_weight: float,
    scale_px: float, n_parts: int,
) -> tuple[Rows, float, NDArray[np.float64]]:
    """The silhouette term's rows: each pixel's distance to the foreground, its gradient and Cauchy weight.

    The distance image is sampled as :meth:`pintrack.image.Level.sample` samples a frame (bilinear at pixel
    centres). A pixel's cost is ``term_weight * c^2 / 2 log(1 + (d / c)^2)`` with ``c = scale_px``. Only the
    pixels of ``rows`` with a positive weight, inside the frame, and not deep in the foreground (distance and
    gradient both 0: a row of zeros in the normal equations) are returned.

    Args:
        stack: (H, W, 3) float32 the distance to the foreground and its gradient [level px, px/px].
        points: (N, 3) float64 camera-frame template points [m].
        part: (N,) int their parts.
        rows: (N,) bool the pixels that take part.
        weight: (N,) float64 their template weights (only their sign counts).
        scale_px_per_m: the level's projection scale [px/m].
        centre: (2,) float64 the level's image centre [px].
        term_weight: the term's weight [grey^2 / px^2].
        scale_px: the Cauchy scale c [level px].
        n_parts: P.

    Returns:
        The returned pixels' :class:`Rows` (their indices, the distance's gradient there, the Cauchy weight
        times ``term_weight``, the distance [level px]), the cost, and (P,) float64 the cost per part.
    """
    out = _outside(stack, np.ascontiguousarray(points, dtype=np.float64), part, rows,
                   np.ascontiguousarray(weight, dtype=np.float64), float(scale_px_per_m), float(centre[0]),
                   float(centre[1]), float(term_weight), float(scale_px), n_parts)
    index, gradient, robust_weight, residual, cost, part_cost = out
    return Rows(index, gradient, robust_weight, residual), float(cost), part_cost


@njit(cache=True, nogil=True)
def _robust(residual: Any, weight: Any, scale: Any, source: Any, part: Any, n_parts: int,
            robust: bool) -> Any:  # pragma: no cover
    n = residual.shape[0]
    robust_weight = np.empty(n)
    evidence = np.zeros(n_parts)
    part_cost = np.zeros(n_parts)
    cost = squares = total = inliers = 0.0
    n_pixels = 0
    for i in range(n):
        w, r = weight[i], residual[i]
        if robust:
            c = scale[source[i]]
            r2 = (r / c) ** 2
            rw = 1.0 / (1.0 + r2)
            rho = w * 0.5 * c * c * np.log1p(r2)
        else:
            rw = 1.0
            rho = w * 0.5 * r * r
        robust_weight[i] = w * rw
        cost += rho
        squares += w * r * r
        total += w
        if rw > 0.5:
            inliers += w
        if w > 0.0:
            n_pixels += 1
        evidence[part[i]] += w * rw
        part_cost[part[i]] += rho
    return robust_weight, cost, squares, total, inliers, n_pixels, evidence, part_cost


def robust_sums(
    residual: NDArray[np.float64], weight: NDArray[np.float64], scale: NDArray[np.float64] | None,
    source: NDArray[np.intp], part: NDArray[np.intp], n_parts: int,
) -> tuple[NDArray[np.float64], float, float, float, float, int, NDArray[np.float64], NDArray[np.float64]]:
    """The Cauchy (Lorentzian) cost of weighted residuals and what the solve and its statistics need of it.

    ``rho(r) = c^2 / 2 log(1 + (r / c)^2)`` with its weight ``1 / (1 + (r / c)^2)``, c per source; without
    scales, the plain squares (weight 1).

    Args:
        residual: (N,) float64 [grey].
        weight: (N,) float64 pixel weights.
        scale: (S,) float64 the Cauchy scale c of each source [grey], or None for least squares.
        source: (N,) int each pixel's source.
        part: (N,) int each pixel's part.
        n_parts: P.

    Returns:
        The robust weight times the pixel weight (N,), the cost, the weighted sum of squares, the sum of
        weights, the weight of the inliers (robust weight over 0.5), the number of pixels of non-zero
        weight, and per part (P,) the robust weight summed and the cost.
    """
    robust = scale is not None
    c = np.ones(1) if scale is None else np.asarray(scale, dtype=np.float64)
    rw, cost, squares, total, inliers, n_pixels, evidence, part_cost = _robust(
        residual, np.ascontiguousarray(weight, dtype=np.float64), c, source, part, n_parts, robust)
    return rw, float(cost), float(squares), float(total), float(inliers), int(n_pixels), evidence, part_cost


@njit(cache=True, nogil=True)
def _grams(points: Any, gradient: Any, weight: Any, residual: Any, part: Any, n_parts: int,
           scale: float, normal: Any, frames: Any, light: Any, coef: Any, n_lit: int, extra_pixel: Any,
           extra_gradient: Any, extra_weight: Any, extra_residual: Any) -> Any:  # pragma: no cover
    gram = np.zeros((n_parts, 6, 6))
    rhs = np.zeros((n_parts, 6))
    f = np.empty(6)
    n = points.shape[0]
    # the extra rows come after the pixels' own, in the order a concatenation would put them
    for t in range(n + extra_pixel.shape[0]):
        if t < n:
            i = t
            w, r, ix, iy = weight[i], residual[i], gradient[i, 0], gradient[i, 1]
        else:
            j = t - n
            i = extra_pixel[j]
            w, r, ix, iy = extra_weight[j], extra_residual[j], extra_gradient[j, 0], extra_gradient[j, 1]
        if w == 0.0:
            continue
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        f[0] = scale * (ix * x + iy * y)
        f[1] = scale * ix
        f[2] = scale * iy
        f[3] = -scale * (iy * z)
        f[4] = scale * (ix * z)
        f[5] = scale * (iy * x - ix * y)
        k = part[i]
        if t < n_lit and coef[i] != 0.0:  # (i is t on the pixels' own rows)
            # the relit template's turn rate (pintrack.lighting.relit_turn_rate) times coef: the normal now
            # is the joint-frame normal carried by the part's frame, and only its lit side changes
            fk = frames[k]
            nx = normal[i, 0] * fk[0, 0] + normal[i, 1] * fk[1, 0] + normal[i, 2] * fk[2, 0]
            ny = normal[i, 0] * fk[0, 1] + normal[i, 1] * fk[1, 1] + normal[i, 2] * fk[2, 1]
            nz = normal[i, 0] * fk[0, 2] + normal[i, 1] * fk[1, 2] + normal[i, 2] * fk[2, 2]
            if nx * light[0] + ny * light[1] + nz * light[2] > 0.0:
                c = coef[i]
                f[3] += c * (ny * light[2] - nz * light[1])
                f[4] += c * (nz * light[0] - nx * light[2])
                f[5] += c * (nx * light[1] - ny * light[0])
        wr = w * r
        for a in range(6):
            wa = w * f[a]
            rhs[k, a] += f[a] * wr
            for b in range(a + 1):
                gram[k, a, b] += wa * f[b]
    for k in range(n_parts):
        for a in range(6):
            for b in range(a):
                gram[k, b, a] = gram[k, a, b]
    return gram, rhs


@njit(cache=True, nogil=True)
def _relight_factors(gain: Any, group: Any, value: Any, shading_then: Any) -> Any:  # pragma: no cover
    out = np.empty(value.shape[0])
    for i in range(value.shape[0]):
        out[i] = (-gain[group[i]] * value[i]) / shading_then[i]
    return out


def relight_factors(gain: NDArray[np.float64], group: NDArray[np.intp], value: NDArray[np.float64],
                    shading_then: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N,) float64 the factors :func:`part_grams` takes for the relit template's turn, ``-gain * value / S``.

    Args:
        gain: (G,) float64 each group's brightness gain.
        group: (N,) int each pixel's group.
        value: (N,) float64 the template's brightness [grey].
        shading_then: (N,) float64 the shading of each pixel's normal when the template was taken.
    """
    return _relight_factors(gain, group, value, shading_then)


def part_grams(
    points: NDArray[np.float64], gradient: NDArray[np.floating], weight: NDArray[np.float64],
    residual: NDArray[np.float64], part: NDArray[np.intp], n_parts: int, scale_px_per_m: float,
    relight: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None,
    extra: Rows | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per part, ``G^T W G`` and ``G^T W r`` of the pixels' six features (``constraints.normal_equations``).

    A pixel's features are ``s [Ix X + Iy Y, Ix, Iy, -Iy Z, Ix Z, Iy X - Ix Y]``; the pixels may come in any
    order of parts.

    Args:
        points: (N, 3) float64 camera-frame surface points [m].
        gradient: (N, 2) float32 or float64 image gradients (Ix, Iy) [grey/px].
        weight: (N,) float64 row weights.
        residual: (N,) float64 residuals [grey].
        part: (N,) int their parts.
        n_parts: P.
        scale_px_per_m: the level's scale s [px/m].
        relight: or None; else ``(normal, frames, light, coef)``: the first M pixels' (M, 3) joint-frame unit
            normals, the (P, 4, 3) joint frames (``pintrack.tracker._Frames``), the (3,) light, and (M,)
            factors [grey]. Each of those pixels' rotation features gains ``coef`` times the relit turn rate
            without its value and shading factor, ``[n . light > 0] (n x light)`` with n its normal now:
            the residual's change with its part's turn that the image gradient does not give.
        extra: or None; else more rows at some of the pixels (the silhouette term's, :func:`outside_rows`),
            summed after the pixels' own as if concatenated to them: the same sums, without the copies.

    Returns:
        (P, 6, 6) float64 Gram matrices and (P, 6) float64 right-hand sides.
    """
    if relight is None:
        normal, frames, light, coef = np.zeros((0, 3)), np.zeros((1, 4, 3)), np.zeros(3), np.zeros(0)
    else:
        normal, frames, light, coef = (np.ascontiguousarray(a, dtype=np.float64) for a in relight)
    gram, rhs = _grams(np.ascontiguousarray(points, dtype=np.float64),
                       np.ascontiguousarray(gradient, dtype=np.float64),
                       np.ascontiguousarray(weight, dtype=np.float64),
                       np.ascontiguousarray(residual, dtype=np.float64), part, n_parts, float(scale_px_per_m),
                       normal, frames, light, coef, len(coef), *(_NO_ROWS if extra is None else extra))
    return gram, rhs


@njit(cache=True, nogil=True)
def _flow(active: Any, linear: Any, angular: Any, points: Any, part: Any, scale: float) -> Any:  # pragma: no cover
    n, m = points.shape[0], linear.shape[0]
    flow = np.empty((n, 2, m))
    for i in range(n):
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        act = active[part[i]]
        flow[i, 0, 0] = scale * x
        flow[i, 1, 0] = scale * y
        for j in range(1, m):
            a = 1.0 if act[j] else 0.0
            v, w = linear[j], angular[j]
            # the operations in the order of the numpy code this replaced, so the same bits: the active mask
            # times v + w x p, then the scale
            flow[i, 0, j] = (a * (v[0] + (w[1] * z - w[2] * y))) * scale
            flow[i, 1, j] = (a * (v[1] + (w[2] * x - w[0] * z))) * scale
    return flow


@njit(cache=True, nogil=True)
def _maps(active: Any, linear: Any, angular: Any) -> Any:  # pragma: no cover
    n_parts, m = active.shape[0], linear.shape[0]
    maps = np.zeros((n_parts, 6, m))
    for k in range(n_parts):
        maps[k, 0, 0] = 1.0
        for j in range(1, m):
            a = 1.0 if active[k, j] else 0.0
            # the twist times the mask, as numpy's product of the two arrays gave it (signed zeros too)
            maps[k, 1, j] = linear[j, 0] * a
            maps[k, 2, j] = linear[j, 1] * a
            maps[k, 3, j] = angular[j, 0] * a
            maps[k, 4, j] = angular[j, 1] * a
            maps[k, 5, j] = angular[j, 2] * a
    return maps


def feature_maps(active: NDArray[np.bool_], linear: NDArray[np.float64], angular: NDArray[np.float64],
                 ) -> NDArray[np.float64]:
    """(P, 6, n) float64 each part's feature-to-row matrix (:func:`pintrack.constraints.normal_equations`).

    Row 0 picks the scale column (a pixel's feature ``Ix X + Iy Y`` is its row's entry there); rows 1-5 are
    the part's twists [Vx, Vy, Wx, Wy, Wz] where the parameter moves the part, else 0, with the scale column 0.

    Args:
        active: (P, n) bool whether parameter j moves part k.
        linear: (n, 3) float64 each parameter's twist, linear part [m/unit].
        angular: (n, 3) float64 its angular part [rad/unit].
    """
    return _maps(active, np.ascontiguousarray(linear, dtype=np.float64),
                 np.ascontiguousarray(angular, dtype=np.float64))


def pixel_flow_rows(active: NDArray[np.bool_], linear: NDArray[np.float64], angular: NDArray[np.float64],
                    points: NDArray[np.float64], part: NDArray[np.intp], scale_px_per_m: float) -> NDArray[np.float64]:
    """(N, 2, n) float64 each point's pixel motion per unit of each motion parameter [px/unit].

    The loop of :func:`pintrack.constraints.pixel_flow`, which says what it computes: at a few dozen points
    (the step prior's, at every step) numpy's dozen calls over (N, n) arrays cost most of it.

    Args:
        active: (P, n) bool whether parameter j moves part k.
        linear: (n, 3) float64 each parameter's twist, linear part [m/unit].
        angular: (n, 3) float64 its angular part [rad/unit].
        points: (N, 3) float64 camera-frame points [m].
        part: (N,) int their parts.
        scale_px_per_m: the level's scale s [px/m].
    """
    lin, ang = np.ascontiguousarray(linear, dtype=np.float64), np.ascontiguousarray(angular, dtype=np.float64)
    return _flow(active, lin, ang, np.ascontiguousarray(points, dtype=np.float64), part, float(scale_px_per_m))


@njit(cache=True, nogil=True)
def _raster(height: int, width: int, scale: float, cx: float, cy: float, centres: Any, quadrics: Any,
            boxes: Any) -> Any:  # pragma: no cover
    depth = np.full((height, width), np.inf)
    part_id = np.full((height, width), -1, dtype=np.int16)
    points = np.zeros((height, width, 3))
    normal_z = np.zeros((height, width), dtype=np.float32)
    for k in range(centres.shape[0]):
        m = quadrics[k]
        c0, c1, c2 = centres[k, 0], centres[k, 1], centres[k, 2]
        qa = m[2, 2]
        for v in range(boxes[k, 2], boxes[k, 3]):
            y = (v + 0.5 - cy) / scale
            dy = y - c1
            for u in range(boxes[k, 0], boxes[k, 1]):
                x = (u + 0.5 - cx) / scale
                dx = x - c0
                # the operations in the order of the numpy code this replaced, so the same pixels are hit
                qb = m[0, 2] * dx + m[1, 2] * dy
                qc = m[0, 0] * (dx * dx) + 2.0 * m[0, 1] * dx * dy + m[1, 1] * (dy * dy) - 1.0
                disc = qb * qb - qa * qc
                if disc < 0.0:
                    continue
                t = (-qb - np.sqrt(disc)) / qa
                z = c2 + t
                if not z < depth[v, u]:
                    continue
                depth[v, u] = z
                part_id[v, u] = k
                points[v, u, 0] = x
                points[v, u, 1] = y
                points[v, u, 2] = z
                n0 = m[0, 0] * dx + m[0, 1] * dy + m[0, 2] * t
                n1 = m[1, 0] * dx + m[1, 1] * dy + m[1, 2] * t
                n2 = m[2, 0] * dx + m[2, 1] * dy + m[2, 2] * t
                normal_z[v, u] = n2 / np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    return part_id, points, normal_z


@njit(cache=True, nogil=True)
def _covered(height: int, width: int, scale: float, cx: float, cy: float, centres: Any, quadrics: Any,
             boxes: Any) -> Any:  # pragma: no cover
    # _raster's hit test alone: a pixel any ellipsoid's ray meets, whichever is nearest
    covered = np.zeros((height, width), dtype=np.bool_)
    for k in range(centres.shape[0]):
        m = quadrics[k]
        c0, c1 = centres[k, 0], centres[k, 1]
        qa = m[2, 2]
        for v in range(boxes[k, 2], boxes[k, 3]):
            y = (v + 0.5 - cy) / scale
            dy = y - c1
            for u in range(boxes[k, 0], boxes[k, 1]):
                if covered[v, u]:
                    continue
                x = (u + 0.5 - cx) / scale
                dx = x - c0
                qb = m[0, 2] * dx + m[1, 2] * dy
                qc = m[0, 0] * (dx * dx) + 2.0 * m[0, 1] * dx * dy + m[1, 1] * (dy * dy) - 1.0
                if qb * qb - qa * qc >= 0.0:
                    covered[v, u] = True
    return covered


@njit(cache=True, nogil=True)
def _interior(part_id: Any, margin: int) -> Any:  # pragma: no cover
    h, w = part_id.shape
    ok = part_id >= 0
    pid = part_id.copy()
    for _ in range(margin):
        out = ok.copy()
        for r in range(h):
            for c in range(w):
                if not ok[r, c]:
                    continue
                k = pid[r, c]
                if ((r > 0 and pid[r - 1, c] != k) or (r < h - 1 and pid[r + 1, c] != k)
                        or (c > 0 and pid[r, c - 1] != k) or (c < w - 1 and pid[r, c + 1] != k)):
                    out[r, c] = False
        ok = out
        for r in range(h):
            for c in range(w):
                if not ok[r, c]:
                    pid[r, c] = -2
    return ok


def interior_pixels(part_id: NDArray[np.int16], margin: int) -> NDArray[np.bool_]:
    """(H, W) bool the labelled pixels (``part_id >= 0``) at least ``margin`` 4-neighbour steps from any other label.

    Each step drops the pixels with a 4-neighbour of another label (or dropped), inside the image (its
    border is not a label); :func:`pintrack.raster.interior_mask` says why. A dozen whole-array numpy
    operations a step cost ten times this loop on a body's box.
    """
    return _interior(np.ascontiguousarray(part_id, dtype=np.int16), int(margin))


def covered_pixels(
    height: int, width: int, scale_px_per_m: float, centre: NDArray[np.float64], centres: NDArray[np.float64],
    quadrics: NDArray[np.float64], boxes: NDArray[np.intp],
) -> NDArray[np.bool_]:
    """(H, W) bool the pixels :func:`raster_ellipsoids` gives a part, without its depths, points and normals.

    Args: as :func:`raster_ellipsoids`'s.
    """
    return np.asarray(_covered(int(height), int(width), float(scale_px_per_m), float(centre[0]), float(centre[1]),
                               np.ascontiguousarray(centres, dtype=np.float64),
                               np.ascontiguousarray(quadrics, dtype=np.float64),
                               np.ascontiguousarray(boxes, dtype=np.intp)))


def raster_ellipsoids(
    height: int, width: int, scale_px_per_m: float, centre: NDArray[np.float64], centres: NDArray[np.float64],
    quadrics: NDArray[np.float64], boxes: NDArray[np.intp],
) -> tuple[NDArray[np.int16], NDArray[np.float64], NDArray[np.float32]]:
    """The z-buffered rasterisation of :func:`pintrack.raster.rasterize`, at pixel centres.

    Args:
        height: image rows H.
        width: image columns W.
        scale_px_per_m: the projection scale [px/m].
        centre: (2,) float64 the image centre [px].
        centres: (P, 3) float64 camera-frame ellipsoid centres [m].
        quadrics: (P, 3, 3) float64 each ellipsoid's M = R diag(1/a^2) R^T [1/m^2].
        boxes: (P, 4) int each ellipsoid's pixel box (u0, u1, v0, v1), clipped to the image (empty to skip).

    Returns:
        part_id (H, W) int16 (-1 for background), points (H, W, 3) float64 camera-frame [m], normal_z (H, W)
        float32 the z component of the outward unit normal.
    """
    out = _raster(int(height), int(width), float(scale_px_per_m), float(centre[0]), float(centre[1]),
                  np.ascontiguousarray(centres, dtype=np.float64), np.ascontiguousarray(quadrics, dtype=np.float64),
                  np.ascontiguousarray(boxes, dtype=np.intp))
    return out[0], out[1], out[2]


def warm_up() -> float:
    """Compile (or load from the cache) every function here on tiny inputs; returns the seconds it took."""
    start = time.perf_counter()
    n, part = 4, np.zeros(4, dtype=np.intp)
    zeros, ones = np.zeros((n, 3)), np.ones(n)
    photometric_residuals(np.zeros((2, 2, 3), dtype=np.float32), np.zeros((1, 4, 3)), zeros, part, ones, ones, part,
                          np.ones(1), np.zeros(1), 1.0, np.zeros(2), np.zeros(3), zeros, zeros, (0.5, 2.0))
    robust_sums(ones, ones, np.ones(1), part, part, 1)
    part_grams(zeros, zeros[:, :2], ones, ones, part, 1, 1.0)
    spherical_angles(np.eye(3), np.eye(3), np.eye(3), np.zeros(3), -np.ones(3), np.ones(3))
    raster_ellipsoids(2, 2, 1.0, np.ones(2), np.zeros((1, 3)), np.eye(3)[None], np.array([[0, 2, 0, 2]]))
    covered_pixels(2, 2, 1.0, np.ones(2), np.zeros((1, 3)), np.eye(3)[None], np.array([[0, 2, 0, 2]]))
    outside_rows(np.zeros((2, 2, 3), dtype=np.float32), zeros, part, ones > 0, ones, 1.0, np.zeros(2), 1.0, 1.0, 1)
    one_joint, angles = np.eye(4)[None], np.zeros((2, 1))
    appearance_ncc(np.zeros((2, 2, 3), dtype=np.float32), np.eye(4), one_joint, np.eye(3)[:1], angles, part, part,
                   zeros, zeros, ones, ones, ones, 1.0, np.zeros(2), 0.5, np.zeros(3))
    coverage_sums(np.zeros((2, 2), dtype=np.float32), np.eye(4), one_joint, np.eye(3)[:1], angles, part[:1],
                  zeros[:1], np.eye(3)[None], np.ones((1, 3)), 1.0, np.zeros(2), np.zeros((2, 2)))
    distinct_best(angles, np.arange(2), np.ones(1, dtype=bool), 0.1, 1)
    relight_factors(np.ones(1), part, ones, ones)
    interior_pixels(np.zeros((2, 2), dtype=np.int16), 1)
    feature_maps(np.ones((1, 2), dtype=bool), np.zeros((2, 3)), np.zeros((2, 3)))
    pixel_flow_rows(np.ones((1, 2), dtype=bool), np.zeros((2, 3)), np.zeros((2, 3)), zeros, part, 1.0)
    return time.perf_counter() - start


def spherical_angles(
    axes: NDArray[np.float64], offset: NDArray[np.float64], rotation: NDArray[np.float64],
    previous: NDArray[np.float64], lower: NDArray[np.float64], upper: NDArray[np.float64],
) -> NDArray[np.float64]:
    """URDF angles (3,) [rad] of a spherical joint group's rotation (see :func:`pintrack.reparam.decompose`).

    Args:
        axes: (3, 3) float64 the group's axes b_k (columns) in the frame before it.
        offset: (3, 3) float64 its constant factor P.
        rotation: (3, 3) float64 the group's rotation in the frame before it.
        previous: (3,) float64 the angles at the last step [rad].
        lower: (3,) float64 lower limits [rad].
        upper: (3,) float64 upper limits [rad].
    """
    f = np.float64
    return np.asarray(_decompose(np.ascontiguousarray(axes, dtype=f), np.ascontiguousarray(offset, dtype=f),
                                 np.ascontiguousarray(rotation, dtype=f), np.ascontiguousarray(previous, dtype=f),
                                 np.ascontiguousarray(lower, dtype=f), np.ascontiguousarray(upper, dtype=f)))


@njit(cache=True)
def _product(a: Any, b: Any) -> Any:  # pragma: no cover
    """(3, 3) a @ b, written out: numba's matrix product goes through BLAS wrappers that take long to compile."""
    out = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
    return out


@njit(cache=True)
def _rotation_about(axis: Any, angle: float) -> Any:  # pragma: no cover
    """As :func:`axis_angle_matrix`, compiled."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * _product(k, k)


@njit(cache=True)
def _angles_rotation(axes: Any, offset: Any, angles: Any) -> Any:  # pragma: no cover
    """As :func:`group_rotation`, compiled."""
    r = np.eye(3)
    for k in range(3):
        r = _product(r, _rotation_about(axes[:, k], angles[k]))
    return _product(r, offset)


@njit(cache=True)
def _decompose(axes: Any, offset: Any, rotation: Any, previous: Any, lower: Any,
               upper: Any) -> Any:  # pragma: no cover
    b1, b2 = axes[:, 0], axes[:, 1]
    c = np.empty((3, 3))
    c[:, 0], c[:, 1] = b1, b2
    c[0, 2] = b1[1] * b2[2] - b1[2] * b2[1]
    c[1, 2] = b1[2] * b2[0] - b1[0] * b2[2]
    c[2, 2] = b1[0] * b2[1] - b1[1] * b2[0]
    lam = np.sign(axes[0, 2] * c[0, 2] + axes[1, 2] * c[1, 2] + axes[2, 2] * c[2, 2])
    m = _product(_product(_product(c.T, rotation), offset.T), c)
    s2 = min(max(m[0, 2], -1.0), 1.0)
    cands = np.empty((2, 3))
    n = 2
    if abs(s2) > 1.0 - 1e-10:
        # Rx(q1) Ry(+pi/2) Rz(c) has row 1 = (sin(c + q1), cos(c + q1), 0) and Rx(q1) Ry(-pi/2) Rz(c) has
        # (sin(c - q1), cos(c - q1), 0), with c = lam q3: only that sum or difference is defined.
        combo = np.arctan2(m[1, 0], m[1, 1])
        q1 = previous[0]
        cands[0, 0], cands[0, 1] = q1, np.arcsin(s2)
        cands[0, 2] = lam * (combo - q1 if s2 > 0 else combo + q1)
        n = 1
    else:
        q2a = np.arcsin(s2)
        for j in range(2):
            q2 = q2a if j == 0 else np.pi - q2a
            cb = np.cos(q2)
            cands[j, 0] = np.arctan2(-m[1, 2] / cb, m[2, 2] / cb)
            cands[j, 1] = q2
            cands[j, 2] = lam * np.arctan2(-m[0, 1] / cb, m[0, 0] / cb)
    best = np.empty(3)
    best_cost = np.inf
    inside = True
    for j in range(n):
        cand = np.empty(3)
        over = moved = 0.0
        for k in range(3):  # the 2 pi copy nearest previous
            cand[k] = previous[k] + (cands[j, k] - previous[k] + np.pi) % (2 * np.pi) - np.pi
            over += max(lower[k] - cand[k], 0.0) + max(cand[k] - upper[k], 0.0)
            moved += (cand[k] - previous[k]) ** 2
        cost = 100.0 * over + moved
        if cost < best_cost:
            best, best_cost, inside = cand, cost, over == 0.0
    if inside:
        return best
    for k in range(3):
        best[k] = min(max(best[k], lower[k]), upper[k])
    return _nearest_within_limits(axes, offset, rotation, best, lower, upper)


@njit(cache=True)
def _least_squares(jac: Any, r: Any, free: Any) -> Any:  # pragma: no cover
    """(3,) the step of least norm minimising ``|jac step + r|`` over the ``free`` coordinates, the others 0.

    The normal equations with a ridge of 1e-12 of their trace, solved by Gauss-Jordan: near the singularity
    q1 and q3 move the rotation alike and the equations are nearly singular, where the ridge gives the
    least-norm step (as an SVD would).
    """
    a = np.zeros((3, 4))
    trace = 0.0
    for i in range(3):
        for j in range(3):
            if free[i] and free[j]:
                for k in range(9):
                    a[i, j] += jac[k, i] * jac[k, j]
        if free[i]:
            for k in range(9):
                a[i, 3] -= jac[k, i] * r[k]
            trace += a[i, i]
    for i in range(3):
        a[i, i] += 1e-12 * trace if free[i] else 1.0  # a held coordinate: the row 1 * step = 0
    for i in range(3):  # symmetric positive definite: no pivoting needed
        d = a[i, i]
        for j in range(4):
            a[i, j] /= d
        for k in range(3):
            if k != i:
                f = a[k, i]
                for j in range(4):
                    a[k, j] -= f * a[i, j]
    step = np.zeros(3)
    for i in range(3):
        step[i] = a[i, 3] if free[i] else 0.0
    return step


@njit(cache=True)
def _distance2(rot: Any, target: Any) -> float:  # pragma: no cover
    """The squared Frobenius distance of two (3, 3) rotations."""
    d = 0.0
    for i in range(3):
        for j in range(3):
            d += (rot[i, j] - target[i, j]) ** 2
    return d


@njit(cache=True)
def _nearest_within_limits(axes: Any, offset: Any, rotation: Any, start: Any, lower: Any,
                           upper: Any) -> Any:  # pragma: no cover
    """Angles within the limits whose rotation is nearest ``rotation``: projected Gauss-Newton on the rotation."""
    lo = np.empty(3)
    a = np.empty(3)
    for k in range(3):
        lo[k] = min(lower[k], upper[k] - 1e-9)
        a[k] = min(max(start[k], lo[k]), upper[k])
    r_rot = _angles_rotation(axes, offset, a)
    cost = _distance2(r_rot, rotation)
    jac = np.empty((9, 3))
    r = np.empty(9)
    free = np.empty(3, dtype=np.bool_)
    for _ in range(15):
        # d/dq_k of E(b1 q1) E(b2 q2) E(b3 q3) P is [c_k]x R with c_k = E(b1 q1)..E(b_{k-1} q_{k-1}) b_k
        turn = np.eye(3)
        for k in range(3):
            c = np.empty(3)
            for i in range(3):
                c[i] = turn[i, 0] * axes[0, k] + turn[i, 1] * axes[1, k] + turn[i, 2] * axes[2, k]
            skew = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
            d = _product(skew, r_rot)
            for i in range(9):
                jac[i, k] = d[i // 3, i % 3]
            turn = _product(turn, _rotation_about(axes[:, k], a[k]))
        for i in range(9):
            r[i] = r_rot[i // 3, i % 3] - rotation[i // 3, i % 3]
        # coordinates held at a bound with the step pushing outwards are fixed for this step
        for k in range(3):
            free[k] = True
        step = _least_squares(jac, r, free)
        n_free = 0
        for k in range(3):
            free[k] = not ((a[k] <= lo[k] and step[k] < 0) or (a[k] >= upper[k] and step[k] > 0))
            n_free += free[k]
        if n_free == 0:
            break
        step = _least_squares(jac, r, free)
        trial = np.empty(3)
        for k in range(3):
            trial[k] = min(max(a[k] + step[k], lo[k]), upper[k])
        t_rot = _angles_rotation(axes, offset, trial)
        t_cost = _distance2(t_rot, rotation)
        if t_cost >= cost - 1e-18:
            break
        a, cost, r_rot = trial, t_cost, t_rot
    return a


# --- the search's scores (pintrack.search): every sample of a chain's angles, all its points, in one pass ---


@njit(cache=True, nogil=True)
def _chain_frames(parent: Any, placements: Any, axes: Any, angles: Any, out: Any) -> None:  # pragma: no cover
    """Writes into ``out`` (J, 3, 4) the camera-frame placements of a chain's joints at ``angles`` (J,).

    ``parent @ M_1 @ Rot(a_1, q_1) @ ... @ M_j @ Rot(a_j, q_j)``, as :meth:`pintrack.search.ChainKinematics.frames`.
    """
    cur = np.empty((3, 4))
    tmp = np.empty((3, 4))
    for i in range(3):
        for j in range(4):
            cur[i, j] = parent[i, j]
    for k in range(angles.shape[0]):
        m = placements[k]
        for i in range(3):  # cur @ M (both rigid: the bottom rows are 0 0 0 1)
            for j in range(4):
                tmp[i, j] = cur[i, 0] * m[0, j] + cur[i, 1] * m[1, j] + cur[i, 2] * m[2, j]
            tmp[i, 3] += cur[i, 3]
        ax, ay, az = axes[k, 0], axes[k, 1], axes[k, 2]
        s, c = np.sin(angles[k]), np.cos(angles[k])
        t = 1.0 - c  # Rodrigues: c I + s [a]x + (1 - c) a a^T
        r00, r01, r02 = c + t * ax * ax, t * ax * ay - s * az, t * ax * az + s * ay
        r10, r11, r12 = t * ax * ay + s * az, c + t * ay * ay, t * ay * az - s * ax
        r20, r21, r22 = t * ax * az - s * ay, t * ay * az + s * ax, c + t * az * az
        for i in range(3):
            a0, a1, a2 = tmp[i, 0], tmp[i, 1], tmp[i, 2]
            cur[i, 0] = a0 * r00 + a1 * r10 + a2 * r20
            cur[i, 1] = a0 * r01 + a1 * r11 + a2 * r21
            cur[i, 2] = a0 * r02 + a1 * r12 + a2 * r22
            cur[i, 3] = tmp[i, 3]
            for j in range(4):
                out[k, i, j] = cur[i, j]


@njit(cache=True, nogil=True)
def _appearance(stack: Any, parent: Any, placements: Any, axes: Any, angles: Any, joint: Any, part: Any, local: Any,
                normal: Any, value: Any, shade_then: Any, weight: Any, n_parts: int, scale: float, cx: float,
                cy: float, min_facing: float, light: Any) -> Any:  # pragma: no cover
    n_samples, n = angles.shape[0], joint.shape[0]
    h, w = stack.shape[0], stack.shape[1]
    frames = np.empty((angles.shape[1], 3, 4))
    sums = np.empty((n_parts, 6))
    total = 0.0
    for i in range(n):
        total += weight[i]
    out = np.empty(n_samples)
    for s in range(n_samples):
        _chain_frames(parent, placements, axes, angles[s], frames)
        sums[:] = 0.0
        for i in range(n):
            f = frames[joint[i]]
            nx, ny, nz = normal[i, 0], normal[i, 1], normal[i, 2]
            facing = -(f[2, 0] * nx + f[2, 1] * ny + f[2, 2] * nz)
            if not facing > min_facing:
                continue
            lx, ly, lz = local[i, 0], local[i, 1], local[i, 2]
            u = (f[0, 0] * lx + f[0, 1] * ly + f[0, 2] * lz + f[0, 3]) * scale + cx - 0.5
            v = (f[1, 0] * lx + f[1, 1] * ly + f[1, 2] * lz + f[1, 3]) * scale + cy - 0.5
            if not (u >= 0.0 and v >= 0.0 and u <= w - 1.0 and v <= h - 1.0):
                continue
            u0, v0 = int(u), int(v)
            u1, v1 = min(u0 + 1, w - 1), min(v0 + 1, h - 1)
            fu, fv = u - u0, v - v0
            y = ((1.0 - fv) * ((1.0 - fu) * stack[v0, u0, 0] + fu * stack[v0, u1, 0])
                 + fv * ((1.0 - fu) * stack[v1, u0, 0] + fu * stack[v1, u1, 0]))
            now = ((f[0, 0] * nx + f[0, 1] * ny + f[0, 2] * nz) * light[0]
                   + (f[1, 0] * nx + f[1, 1] * ny + f[1, 2] * nz) * light[1] - facing * light[2])
            x = value[i] * (1.0 + max(now, 0.0)) / shade_then[i]
            wi = weight[i]
            k = part[i]
            sums[k, 0] += wi
            sums[k, 1] += wi * x
            sums[k, 2] += wi * y
            sums[k, 3] += wi * x * x
            sums[k, 4] += wi * y * y
            sums[k, 5] += wi * x * y
        score = 0.0
        for k in range(n_parts):
            sw = sums[k, 0]
            if sw > 5.0:
                mx, my = sums[k, 1] / sw, sums[k, 2] / sw
                vx, vy = sums[k, 3] / sw - mx * mx, sums[k, 4] / sw - my * my
                cxy = sums[k, 5] / sw - mx * my
                score += cxy / np.sqrt(max(vx * vy, 1e-9)) * sw
        out[s] = score / max(total, 1e-9)
    return out


def appearance_ncc(
    stack: NDArray[np.float32], parent: NDArray[np.float64], placements: NDArray[np.float64],
    axes: NDArray[np.float64], angles: NDArray[np.float64], joint: NDArray[np.intp], part: NDArray[np.intp],
    local: NDArray[np.float64], normal: NDArray[np.float64], value: NDArray[np.float64],
    shade_then: NDArray[np.float64], weight: NDArray[np.float64], scale_px_per_m: float, centre: NDArray[np.float64],
    min_facing: float, light: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The appearance score of each sample of a chain's angles (:func:`pintrack.search.appearance_scores`).

    Per sample, the chain's joint frames are composed, each model point facing the camera by more than
    ``min_facing`` and inside the image is sampled (bilinear at pixel centres, as
    :meth:`pintrack.image.Level.sample`), and its brightness relit; each part's weighted normalised
    cross-correlation, times its seen weight, is summed over the parts and divided by the model's weight.

    Args:
        stack: (H, W, 3) float32 the level's (I, Ix, Iy) [grey, grey/px] (only I is read).
        parent: (4, 4) float64 camera-frame placement of the chain's parent joint [m].
        placements: (J, 4, 4) float64 each joint's placement in its parent's frame [m].
        axes: (J, 3) float64 the joints' unit axes in their own frames.
        angles: (S, J) float64 the samples [rad].
        joint: (N,) int the chain joint carrying each model point.
        part: (N,) int each point's part, 0..K-1.
        local: (N, 3) float64 points in their joint's frame [m].
        normal: (N, 3) float64 unit normals in their joint's frame.
        value: (N,) float64 the model's brightness [grey].
        shade_then: (N,) float64 each point's shading when the model was taken (:func:`pintrack.lighting.shading`).
        weight: (N,) float64 the points' weights.
        scale_px_per_m: the level's projection scale [px/m].
        centre: (2,) float64 the level's image centre [px].
        min_facing: the least cosine between a seen point's normal and the direction to the camera.
        light: (3,) float64 the camera-frame light (zero: none).

    Returns:
        (S,) float64 scores in [-1, 1].
    """
    f = np.float64
    n_parts = int(part.max()) + 1 if len(part) else 1
    return np.asarray(_appearance(
        stack, np.ascontiguousarray(parent, dtype=f), np.ascontiguousarray(placements, dtype=f),
        np.ascontiguousarray(axes, dtype=f), np.ascontiguousarray(angles, dtype=f), np.ascontiguousarray(joint),
        np.ascontiguousarray(part), np.ascontiguousarray(local, dtype=f), np.ascontiguousarray(normal, dtype=f),
        np.ascontiguousarray(value, dtype=f), np.ascontiguousarray(shade_then, dtype=f),
        np.ascontiguousarray(weight, dtype=f), n_parts, float(scale_px_per_m), float(centre[0]), float(centre[1]),
        float(min_facing), np.ascontiguousarray(light, dtype=f)))


@njit(cache=True, nogil=True)
def _coverage(evidence: Any, parent: Any, placements: Any, axes: Any, angles: Any, joint: Any, centre: Any,
              rotation: Any, a2: Any, scale: float, cx: float, cy: float, disc: Any) -> Any:  # pragma: no cover
    n_samples, n_parts, n_disc = angles.shape[0], joint.shape[0], disc.shape[0]
    h, w = evidence.shape[0], evidence.shape[1]
    frames = np.empty((angles.shape[1], 3, 4))
    ax = np.empty((3, 3))
    out = np.empty(n_samples)
    for s in range(n_samples):
        _chain_frames(parent, placements, axes, angles[s], frames)
        total = 0.0
        for k in range(n_parts):
            f = frames[joint[k]]
            c = centre[k]
            u = (f[0, 0] * c[0] + f[0, 1] * c[1] + f[0, 2] * c[2] + f[0, 3]) * scale + cx
            v = (f[1, 0] * c[0] + f[1, 1] * c[1] + f[1, 2] * c[2] + f[1, 3]) * scale + cy
            for i in range(2):  # only the image rows of the ellipsoid's axes count under orthography
                for j in range(3):
                    ax[i, j] = f[i, 0] * rotation[k, 0, j] + f[i, 1] * rotation[k, 1, j] + f[i, 2] * rotation[k, 2, j]
            c00, c10, c11 = 0.0, 0.0, 0.0
            for j in range(3):
                c00 += ax[0, j] * ax[0, j] * a2[k, j]
                c10 += ax[1, j] * ax[0, j] * a2[k, j]
                c11 += ax[1, j] * ax[1, j] * a2[k, j]
            c00, c10, c11 = c00 * scale * scale, c10 * scale * scale, c11 * scale * scale
            # the silhouette is {c + L u : |u| <= 1} with L L^T the image block of the covariance (Cholesky,
            # closed form for 2x2), so the disc's points land spread evenly over it
            l00 = np.sqrt(max(c00, 1e-12))
            l10 = c10 / l00
            l11 = np.sqrt(max(c11 - l10 * l10, 0.0))
            seen = 0.0
            for d in range(n_disc):
                x = u + l00 * disc[d, 0]
                y = v + l10 * disc[d, 0] + l11 * disc[d, 1]
                col, row = int(np.floor(x)), int(np.floor(y))
                if col >= 0 and col < w and row >= 0 and row < h:
                    seen += evidence[row, col]
            total += np.pi * l00 * l11 * seen / n_disc
        out[s] = total
    return out


def coverage_sums(
    evidence: NDArray[np.float32], parent: NDArray[np.float64], placements: NDArray[np.float64],
    axes: NDArray[np.float64], angles: NDArray[np.float64], joint: NDArray[np.intp], centre: NDArray[np.float64],
    rotation: NDArray[np.float64], semi_axes: NDArray[np.float64], scale_px_per_m: float,
    image_centre: NDArray[np.float64], disc: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The foreground evidence each sample of a chain's angles covers (:func:`pintrack.search.coverage_scores`).

    Args:
        evidence: (H, W) float32 the frame's foreground evidence in [-1, 1].
        parent: (4, 4) float64 camera-frame placement of the chain's parent joint [m].
        placements: (J, 4, 4) float64 each joint's placement in its parent's frame [m].
        axes: (J, 3) float64 the joints' unit axes in their own frames.
        angles: (S, J) float64 the samples [rad].
        joint: (K,) int the chain joint carrying each part.
        centre: (K, 3) float64 the ellipsoids' centres in their joint's frame [m].
        rotation: (K, 3, 3) float64 their axes (columns) in their joint's frame.
        semi_axes: (K, 3) float64 their semi-axes [m].
        scale_px_per_m: the evidence's projection scale [px/m].
        image_centre: (2,) float64 its image centre [px].
        disc: (D, 2) float64 points spread evenly over the unit disc.

    Returns:
        (S,) float64 the sum over the parts of the mean evidence under each part's silhouette times its area [px^2].
    """
    f = np.float64
    return np.asarray(_coverage(
        np.ascontiguousarray(evidence, dtype=np.float32), np.ascontiguousarray(parent, dtype=f),
        np.ascontiguousarray(placements, dtype=f), np.ascontiguousarray(axes, dtype=f),
        np.ascontiguousarray(angles, dtype=f), np.ascontiguousarray(joint), np.ascontiguousarray(centre, dtype=f),
        np.ascontiguousarray(rotation, dtype=f), np.ascontiguousarray(semi_axes, dtype=f) ** 2,
        float(scale_px_per_m), float(image_centre[0]), float(image_centre[1]), np.ascontiguousarray(disc, dtype=f)))


@njit(cache=True, nogil=True)
def _distinct(pool: Any, order: Any, joints: Any, apart: float, keep: int) -> Any:  # pragma: no cover
    chosen = np.empty(keep, dtype=np.intp)
    n = 0
    for i in order:
        far = True
        for c in range(n):
            d = 0.0
            for m in range(pool.shape[1]):
                if joints[m]:
                    d = max(d, abs(pool[i, m] - pool[chosen[c], m]))
            if d <= apart:
                far = False
                break
        if far:
            chosen[n] = i
            n += 1
            if n == keep:
                break
    return chosen[:n]


def distinct_best(pool: NDArray[np.float64], order: NDArray[np.intp], joints: NDArray[np.bool_], apart: float,
                  keep: int) -> NDArray[np.intp]:
    """Indices of the best samples that are not near copies of better ones (:func:`pintrack.search._distinct`).

    Args:
        pool: (M, J) float64 the samples [rad].
        order: (M,) int the samples, best first.
        joints: (J,) bool the joints compared.
        apart: a pick differs from every earlier one by more than this at some compared joint [rad].
        keep: how many to pick at most.

    Returns:
        (<= keep,) int the picks, best first.
    """
    return np.asarray(_distinct(np.ascontiguousarray(pool, dtype=np.float64), np.ascontiguousarray(order),
                                np.ascontiguousarray(joints), float(apart), int(keep)))
