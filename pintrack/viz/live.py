"""The live meshcat view of the pose while tracking runs."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pintrack.body import Body
from pintrack.viz.preview import _COLOURS, CAMERA_TO_VIEWER


class LiveView:
    """A meshcat viewer showing one pose at a time (started on construction)."""

    def __init__(self, body: Body) -> None:
        """Start the viewer and add the body's ellipsoids."""
        import meshcat
        import meshcat.geometry as mg

        self.body = body
        self._vis = meshcat.Visualizer()
        self._data = body.model.createData()
        self._offset: NDArray[np.float64] | None = None
        for k, part in enumerate(body.parts):
            self._vis["body"][f"{k:02d}_{part.name}"].set_object(
                mg.Ellipsoid(list(map(float, part.semi_axes))), mg.MeshLambertMaterial(color=_COLOURS[part.side])
            )

    @property
    def url(self) -> str:
        """The viewer's address."""
        return str(self._vis.url())

    def show(self, q: NDArray[np.float64]) -> None:
        """Move the body to configuration q (nq,)."""
        if self._offset is None:
            self._offset = np.array(q[:3], dtype=np.float64)
        centres, rots = self.body.part_poses(q, self._data)
        for k, part in enumerate(self.body.parts):
            mat = np.eye(4)
            mat[:3, :3] = CAMERA_TO_VIEWER @ rots[k]
            mat[:3, 3] = CAMERA_TO_VIEWER @ (centres[k] - self._offset)
            self._vis["body"][f"{k:02d}_{part.name}"].set_transform(mat)
