"""Each part's colour in the first frame, and where a later frame shows it: evidence for the search.

Brightness constancy and the search's correlation score see grey levels only, and normalised ones: a bare
hand and the sleeve it has swung in front of can have the same grey and no texture, so neither tells where
the hand is. Their colours differ. Each part's chroma (CIE Lab's a and b, which leave out the brightness a
turn under the light changes) is histogrammed over its pixels in the first frame, and so are the pixels
no part covers (the background). In a later frame each pixel's chroma then gives the evidence in [-1, 1]
that it shows the part rather than what the rest of the body's pose puts there, or the background
(``(p_part - p_other) / (p_part + p_other)``, a likelihood ratio squashed), the map the search scores a
sample's silhouettes against (:func:`pintrack.search.coverage_scores`), as it does the background
mosaic's foreground.

A grey video has no chroma: the model is then absent and costs nothing. (The synthetic renderer tints
the body's left side slightly blue and its right side red; few parts tell by so little.)
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np
from numpy.typing import NDArray

_BINS = 32  # chroma bins a channel: 8 of Lab's 8-bit a and b levels a bin
_SMOOTH_BINS = 1.0  # the histograms smoothed by this Gaussian [bins]: a chroma seen nearby counts too
_MIN_CHROMA = 4.0  # below this range of a and b over the frame [levels] it is taken as grey
_MIN_PIXELS = 20  # a part with fewer pixels in the first frame gets no map
_ERODE_PX = 2  # the parts' masks shrunk by this: their edges mix in what lies beside them
_BLUR_PX = 5  # each map box-blurred over this: single pixels' chroma is noisy under compression
# a part tells by its colour when its histogram and the rest of the body's overlap less than this (one minus
# their Bhattacharyya coefficient): on the real clips the bare hands scored 0.50-0.53, the sleeves, legs and
# torso 0.00-0.16. Every part's colour scored at once let a sleeve over the background outvote the hand
# (BENCHMARKS.md, "Colour in the search")
_MIN_DISTINCT = 0.3
# a generic skin chroma, for bare hands the first frame does not show: a Gaussian over the chroma bins at the
# bin where the faces and the hands of the three real clips (../shared/data/video) all peak, (16, 17)
_SKIN_BIN, _SKIN_SIGMA_BINS = (16.5, 17.5), 1.0


def chroma_bins(frame: NDArray[np.uint8]) -> NDArray[np.intp] | None:
    """(H, W) int the chroma bin (a * _BINS + b) of each pixel of a BGR ``frame``, None if it is grey."""
    if frame.ndim != 3 or frame.shape[2] != 3:
        return None
    lab = cv2.cvtColor(np.ascontiguousarray(frame, dtype=np.uint8), cv2.COLOR_BGR2Lab)
    a, b = lab[:, :, 1], lab[:, :, 2]
    if max(int(np.ptp(a)), int(np.ptp(b))) < _MIN_CHROMA:
        return None
    shift = int(np.log2(256 // _BINS))
    return (a.astype(np.intp) >> shift) * _BINS + (b.astype(np.intp) >> shift)


@dataclass(frozen=True)
class ColourModel:
    """Each part's first-frame chroma, and the background's.

    Attributes:
        histograms: (P + 1, _BINS * _BINS) float64 per part, then for the background (the pixels no part
            covered), the share of its first-frame pixels in each chroma bin.
        known: (P,) bool whether each part has a histogram.
        distinct: (P,) float64 in [0, 1] how unlike the rest of the body's colours each part's are (one
            minus the Bhattacharyya coefficient of its histogram and the pooled one of the parts outside
            its chain; 0 for a part without a histogram). A sleeve the colour of the sweater tells nothing
            on the sweater; a bare hand does.
        counts: (P + 1,) float64 the first-frame pixels of each histogram, the background's last.
        chain_of: (P,) int each part's chain (-1: none).
    """

    histograms: NDArray[np.float64]
    known: NDArray[np.bool_]
    distinct: NDArray[np.float64]
    counts: NDArray[np.float64]
    chain_of: NDArray[np.intp]

    @classmethod
    def of(cls, frame: NDArray[np.uint8], part_id: NDArray[np.integer],
           chain_of: NDArray[np.intp]) -> ColourModel | None:
        """The model of the first ``frame`` whose pixels show the parts ``part_id``; None if the frame is grey.

        Args:
            frame: (H, W, 3) uint8 the first frame, BGR.
            part_id: (H, W) int the part each pixel shows at the initial pose (-1: none).
            chain_of: (P,) int each part's chain (-1: none).
        """
        bins = chroma_bins(frame)
        if bins is None:
            return None
        n_parts = len(chain_of)
        kernel = np.ones((2 * _ERODE_PX + 1, 2 * _ERODE_PX + 1), np.uint8)
        hist = np.zeros((n_parts + 1, _BINS * _BINS))
        counts = np.zeros(n_parts + 1)
        for k in [*range(n_parts), -1]:
            mask = cv2.erode((part_id == k).astype(np.uint8), kernel) > 0
            counts[k] = mask.sum()
            if counts[k] >= _MIN_PIXELS:
                hist[k] = _histogram(bins[mask]).ravel()
        known = counts >= _MIN_PIXELS
        if not known[-1]:
            return None
        chain_of = np.asarray(chain_of, dtype=np.intp)
        distinct = np.array([_distinct(hist, counts, known, chain_of, k) for k in range(n_parts)])
        return cls(hist, known[:-1], distinct, counts, chain_of)

    def with_skin(self, parts: list[int], skin_coloured: list[int]) -> ColourModel:
        """This model with a generic skin chroma for those of ``parts`` that do not tell by their own colour.

        For bare hands the first frame hides (at the cuffs, out of the picture): their histograms hold
        sleeve, or nothing. The parts ``skin_coloured`` (the face) are left out of the rest of the body
        such a hand must differ from: where they stand the evidence is even anyway (their colour is the
        hand's).
        """
        bins = np.arange(_BINS) + 0.5
        d2 = (bins[:, None] - _SKIN_BIN[0]) ** 2 + (bins[None, :] - _SKIN_BIN[1]) ** 2
        skin = np.exp(-d2 / (2 * _SKIN_SIGMA_BINS**2)).ravel()
        given = [k for k in parts if self.distinct[k] < _MIN_DISTINCT]
        hist, known, distinct = self.histograms.copy(), np.append(self.known, True), self.distinct.copy()
        pooled = known.copy()
        pooled[list(skin_coloured) + given] = False  # nor do the other hands given the same skin
        for k in given:
            hist[k], known[k] = skin / skin.sum(), True
            distinct[k] = _distinct(hist, self.counts, pooled | (np.arange(len(known)) == k), self.chain_of, k)
        return replace(self, histograms=hist, known=known[:-1], distinct=distinct)

    @property
    def telling(self) -> NDArray[np.bool_]:
        """(P,) bool the parts whose colour tells them from the rest of the body (``distinct`` at least 0.3)."""
        return np.asarray(self.distinct >= _MIN_DISTINCT)

    def evidence(self, bins: NDArray[np.intp], part: int, behind: NDArray[np.intp]) -> NDArray[np.float32]:
        """(H, W) float32 the evidence in [-1, 1] that each pixel shows ``part`` rather than what else is there.

        What else is there is ``behind``'s part at each pixel (the rest of the body at the current pose),
        or the background where it is -1 or a part without a histogram: a hand over the face (both skin)
        then scores 0, over the torso's sweater 1 if the hand's colour is not the sweater's.

        Args:
            bins: (H, W) int each pixel's chroma bin (:func:`chroma_bins`).
            part: the part.
            behind: (H, W) int the part each pixel would show without ``part``'s chain (-1: none).
        """
        alt = np.where((behind >= 0) & self.known[np.maximum(behind, 0)], behind, len(self.known))
        own = self.histograms[part][bins]
        other = self.histograms[alt, bins]
        ev = (own - other) / np.maximum(own + other, 1e-6)
        return np.asarray(cv2.blur(ev.astype(np.float32), (_BLUR_PX, _BLUR_PX)), dtype=np.float32)


def _distinct(hist: NDArray[np.float64], counts: NDArray[np.float64], known: NDArray[np.bool_],
              chain_of: NDArray[np.intp], k: int) -> float:
    """How unlike part ``k``'s colours are to the pooled ones of the known parts outside its chain.

    One minus the Bhattacharyya coefficient of the two histograms; 0 for a part without a histogram, or
    with no such parts.

    Args:
        hist: (P + 1, B) float64 the histograms, the background's last.
        counts: (P + 1,) float64 their first-frame pixels.
        known: (P + 1,) bool which may be pooled (and whether ``k`` has a histogram).
        chain_of: (P,) int each part's chain (-1: none).
        k: the part.
    """
    if not known[k]:
        return 0.0
    body = known[:-1] & ((chain_of != chain_of[k]) | (chain_of < 0))
    body[k] = False
    others = np.flatnonzero(body)
    if not len(others) or counts[others].sum() <= 0:
        return 0.0
    pooled = counts[others] @ hist[others] / counts[others].sum()
    return float(np.clip(1.0 - np.sqrt(hist[k] * pooled).sum(), 0.0, 1.0))


def _histogram(bins: NDArray[np.intp]) -> NDArray[np.float64]:
    """(_BINS, _BINS) float64 the smoothed, normalised histogram of chroma ``bins`` (N,)."""
    counts = np.bincount(bins, minlength=_BINS * _BINS).astype(np.float64).reshape(_BINS, _BINS)
    smooth = np.asarray(cv2.GaussianBlur(counts, (0, 0), _SMOOTH_BINS), dtype=np.float64)
    return smooth / max(float(smooth.sum()), 1e-12)
