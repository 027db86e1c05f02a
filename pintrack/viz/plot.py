"""A joint-angle plot of a result (PNG), one panel per joint group, for a report."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pintrack.body import Body


def plot_angles(path: str | Path, body: Body, result: dict[str, NDArray[Any]], fps: float = 30.0) -> Path:
    """Write a PNG of every joint angle [deg] against time [s], one panel per joint group.

    Args:
        path: the .png to write.
        body: the tracked body.
        result: at least ``q`` (T, nq); ``time_s`` (T,) when present.
        fps: frame rate used when the result has no times [1/s].
    """
    import matplotlib

    matplotlib.use("Agg")  # headless: no display is needed or wanted
    import matplotlib.pyplot as plt

    q = np.asarray(result["q"], dtype=np.float64)
    t = np.asarray(result["time_s"]) if "time_s" in result else np.arange(len(q)) / fps
    groups = body.groups
    cols = 2
    rows = -(-len(groups) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(11, 2.0 * rows), sharex=True, squeeze=False)
    for ax, g in zip(axes.ravel(), groups, strict=False):
        for iq in g.q_index:
            name = body.joint_names[iq - 7]
            ax.plot(t, np.degrees(q[:, iq]), label=name[len(g.name):].strip("_") or name, lw=1.2)
        ax.set_title(g.name, fontsize=9)
        ax.set_ylabel("deg", fontsize=8)
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(groups):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]", fontsize=8)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
