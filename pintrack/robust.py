"""The residuals' robust scale: the median absolute residual, as a Gaussian's standard deviation.

The Cauchy weights of the solve and of the light's fit sit at ``CAUCHY_WIDTH`` times this scale. The median
is taken by one partial sort, as :func:`numpy.median` takes it (to the bit), without its general-purpose
wrapping, which took as long again as the sort on the few thousand residuals of a template.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

MAD_TO_SIGMA = 1.4826  # a Gaussian's standard deviation over its median absolute deviation
CAUCHY_WIDTH = 2.385  # the Cauchy weights' width in scales: 95 % efficiency at the Gaussian


def residual_scale(residual: NDArray[np.float64], seen: NDArray[np.bool_]) -> float:
    """``MAD_TO_SIGMA`` times the median of ``|residual|`` where ``seen``, at least 1 (1 where nothing is seen).

    Args:
        residual: (N,) float64 residuals [grey].
        seen: (N,) bool the residuals that count.

    Returns:
        The scale [grey]: NaN if a counted residual is NaN, as with :func:`numpy.median`.
    """
    a = np.abs(residual[seen])
    n = a.size
    if n == 0:
        return 1.0
    half = n // 2
    if n % 2:
        part = np.partition(a, (half, n - 1))
        mid = float(part[half])
    else:
        part = np.partition(a, (half - 1, half, n - 1))
        mid = float((part[half - 1] + part[half]) / 2.0)
    if np.isnan(part[n - 1]):  # a NaN sorts last; numpy's median is then NaN
        mid = float("nan")
    return max(MAD_TO_SIGMA * mid, 1.0)
