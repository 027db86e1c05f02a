"""The ground-truth renderer: textured, shaded ellipsoids over a moving background, with noise and JPEG.

Ellipsoids carry a texture fixed to each part under Lambertian shading, over a moving textured background;
camera pan is already in q (which is camera-frame); sensor noise and lossy compression follow.

Each part's albedo is a smooth 3D noise field in the part's own ellipsoid coordinates, so texture moves
rigidly with the part; shading follows the surface normal, so brightness changes as parts turn (the paper's
shadows). Rendering is supersampled 2x and area-averaged, so silhouettes are anti-aliased as in a real camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter, map_coordinates

from pintrack.body import Body
from pintrack.camera import Camera
from pintrack.raster import rasterize


@dataclass(frozen=True)
class RenderOptions:
    """What the rendered video shows.

    Attributes:
        width: frame width [px].
        height: frame height [px].
        shading: Lambertian shading under a fixed light (else flat albedo).
        background_speed_px: drift of the background texture per frame [px] (0 = static).
        noise_sigma: standard deviation of additive Gaussian noise [grey levels].
        jpeg_quality: per-frame JPEG quality (0 = no compression).
        texture_contrast: amplitude of the part textures [grey levels].
        seed: random seed of textures, background and noise.
        plain_clothes: the performer dressed as on the real clips: one sweater colour for the torso and the
            arms, one trouser colour for the legs, and skin for the hands and the head (else each part a
            grey of its own, the left side tinted a little blue and the right a little red). Pair it with a
            low ``texture_contrast`` for untextured clothes.
    """

    width: int = 320
    height: int = 240
    shading: bool = True
    background_speed_px: float = 0.7
    noise_sigma: float = 2.0
    jpeg_quality: int = 75
    texture_contrast: float = 70.0
    seed: int = 0
    plain_clothes: bool = False


_CELL = 0.01  # texture grid spacing [m]
_AMBIENT, _DIFFUSE = 0.45, 0.75  # the shading's ambient and diffuse terms (a part's brightness factor)


class Renderer:
    """Renders a body's performer (textures are drawn once at construction from the seed)."""

    def __init__(self, body: Body, options: RenderOptions | None = None) -> None:
        """Draw the textures and background for ``body``."""
        self.body = body
        self.options = options or RenderOptions()
        rng = np.random.default_rng(self.options.seed)
        self._textures = []
        for p in body.parts:
            # a metric texture (cells of _CELL m over the ellipsoid's box), like a print on clothing
            shape = tuple(int(np.ceil(2 * a / _CELL)) + 3 for a in p.semi_axes)
            fine = gaussian_filter(rng.standard_normal(shape), 1.2, mode="wrap")
            coarse = gaussian_filter(rng.standard_normal(shape), 4.0, mode="wrap")
            tex = fine / fine.std() + 0.6 * coarse / coarse.std()
            self._textures.append(tex / tex.std())
        self._base = rng.uniform(90, 170, size=len(body.parts))
        self._tint = np.array([_tint(p.side) for p in body.parts])
        if self.options.plain_clothes:
            wear = [_wear(p.name) for p in body.parts]
            self._base = np.array([_PLAIN[w][0] for w in wear])
            self._tint = np.array([_PLAIN[w][1] for w in wear])
        bw, bh = 3 * self.options.width, 2 * self.options.height
        bg = gaussian_filter(rng.standard_normal((bh, bw)), 3.0) + 1.5 * gaussian_filter(
            rng.standard_normal((bh, bw)), 12.0
        )
        bg = 110 + 35 * bg / bg.std()
        self._background = np.clip(bg, 0, 255).astype(np.float32)
        self._noise = np.random.default_rng(self.options.seed + 1)
        light = np.array([-0.35, -0.55, -0.75])
        self._light = light / np.linalg.norm(light)

    @property
    def light(self) -> NDArray[np.float64]:
        """(3,) float64 the shading's light as :mod:`pintrack.lighting` writes one (camera frame).

        The renderer's shading is ``ambient + diffuse * max(n . l, 0)``, which is the ambient times
        ``1 + max(n . light, 0)`` with ``light = l * diffuse / ambient``: what the tracker's light would be
        if it fitted the renderer's exactly.
        """
        return np.asarray(self._light * (_DIFFUSE / _AMBIENT), dtype=np.float64)

    def render(self, q: NDArray[np.float64], scale_px_per_m: float, frame_index: int = 0) -> NDArray[np.uint8]:
        """One frame.

        Args:
            q: (nq,) camera-frame configuration.
            scale_px_per_m: projection scale [px/m].
            frame_index: frame number (drives the background drift).

        Returns:
            (H, W, 3) uint8 BGR frame.
        """
        o = self.options
        ss = 2
        cam = Camera(o.width * ss, o.height * ss, scale_px_per_m * ss)
        centres, rots = self.body.part_poses(q)
        semi = np.array([p.semi_axes for p in self.body.parts])
        ras = rasterize(cam, centres, rots, semi)
        img = cv2.resize(self._background_at(frame_index), (cam.width, cam.height), interpolation=cv2.INTER_LINEAR)
        img = np.repeat(img[:, :, None], 3, axis=2)
        for k, part in enumerate(self.body.parts):
            sel = ras.part_id == k
            if not sel.any():
                continue
            pts = ras.points[sel]
            local = (pts - centres[k]) @ rots[k]  # ellipsoid-frame coordinates [m]
            e = local / part.semi_axes
            coords = ((local + part.semi_axes) / _CELL + 1.0).T
            tex = map_coordinates(self._textures[k], coords, order=1, mode="wrap")
            albedo = self._base[k] + o.texture_contrast * 0.5 * tex
            if o.shading:
                normal = (rots[k] @ ((e / part.semi_axes).T)).T
                normal /= np.linalg.norm(normal, axis=1, keepdims=True)
                shade = _AMBIENT + _DIFFUSE * np.maximum(normal @ self._light, 0.0)
            else:
                shade = np.ones(len(pts))
            img[sel] = (albedo * shade)[:, None] * self._tint[k][None, :]
        small = np.asarray(cv2.resize(img, (o.width, o.height), interpolation=cv2.INTER_AREA), dtype=np.float32)
        if o.noise_sigma > 0:
            small += self._noise.normal(0.0, o.noise_sigma, small.shape).astype(np.float32)
        out = np.clip(small, 0, 255).astype(np.uint8)
        if o.jpeg_quality > 0:
            ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, int(o.jpeg_quality)])
            out = np.asarray(cv2.imdecode(buf, cv2.IMREAD_COLOR), dtype=np.uint8)
        return out

    def _background_at(self, frame_index: int) -> NDArray[np.float32]:
        o = self.options
        bh, bw = self._background.shape
        # a steady drift with a slow sway, so the background moves unlike the performer and the camera
        shift = o.background_speed_px * frame_index
        x0 = (bw - o.width) / 2 + shift
        y0 = (bh - o.height) / 2 + 0.2 * o.height * np.sin(shift / 50.0)
        mat = np.array([[1.0, 0.0, x0], [0.0, 1.0, y0]], dtype=np.float32)
        out = cv2.warpAffine(self._background, mat, (o.width, o.height), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                             borderMode=cv2.BORDER_REFLECT)
        return np.asarray(out, dtype=np.float32)


# plain_clothes: each kind of part's grey albedo and BGR tint (a blue sweater, dark trousers, bare skin)
_PLAIN = {"sweater": (120.0, np.array([1.45, 0.95, 0.55])), "trousers": (70.0, np.ones(3)),
          "skin": (150.0, np.array([0.75, 0.92, 1.25]))}


def _wear(name: str) -> str:
    """What a part named ``name`` shows under ``plain_clothes``: skin, trousers or sweater."""
    low = name.lower()
    if "hand" in low or "head" in low:
        return "skin"
    if any(w in low for w in ("thigh", "calf", "shin", "leg", "foot")):
        return "trousers"
    return "sweater"


def _tint(side: str) -> NDArray[np.float64]:
    # BGR: the left side a little blue, the right a little red, the centre neutral
    return {"left": np.array([1.1, 0.95, 0.85]), "right": np.array([0.85, 0.95, 1.1])}.get(side, np.ones(3))
