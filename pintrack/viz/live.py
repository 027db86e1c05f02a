"""The live meshcat view of the pose while tracking runs."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pintrack.body import Body
from pintrack.viz.preview import add_parts, look_at, part_matrices


class LiveView:
    """A meshcat viewer showing one pose at a time (started on construction)."""

    def __init__(self, body: Body) -> None:
        """Start the viewer and add the body's ellipsoids."""
        import meshcat

        self.body = body
        self._vis = meshcat.Visualizer()
        self._data = body.model.createData()
        self._offset: NDArray[np.float64] | None = None
        self._names = add_parts(self._vis, body)
        look_at(self._vis)

    @property
    def url(self) -> str:
        """The viewer's address."""
        return str(self._vis.url())

    def show(self, q: NDArray[np.float64]) -> None:
        """Move the body to configuration q (nq,)."""
        if self._offset is None:
            self._offset = np.array(q[:3], dtype=np.float64)
        for name, mat in zip(self._names, part_matrices(self.body, q, self._offset, self._data), strict=True):
            self._vis["body"][name].set_transform(mat)
