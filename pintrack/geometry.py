"""URDF geometry primitives and meshes turned into the ellipsoids the tracker uses.

The rules (CONVENTIONS.md): sphere r -> (r, r, r); box (a, b, c) -> (a/2, b/2, c/2); cylinder (r, l) ->
(r, r, l/2) along its axis; unit-sphere mesh with scale -> the scale; any other mesh -> the ellipsoid of its
vertices' principal axes, sized to their extent.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pintrack.errors import BodyError


@dataclass(frozen=True)
class Ellipsoid:
    """An ellipsoid fixed in a link frame.

    Attributes:
        centre: (3,) float64 centre in the link frame [m].
        rotation: (3, 3) float64 rotation whose columns are the semi-axis directions in the link frame.
        semi_axes: (3,) float64 semi-axis lengths [m], all positive.
    """

    centre: NDArray[np.float64]
    rotation: NDArray[np.float64]
    semi_axes: NDArray[np.float64]


def _unit_sphere_like(vertices: NDArray[np.float64]) -> bool:
    r = np.linalg.norm(vertices, axis=1)
    return bool(len(r) >= 12 and np.all(np.abs(r - 1.0) < 0.02))


def ellipsoid_from_vertices(vertices: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Principal-axes ellipsoid of a vertex cloud, sized to its extent along each axis.

    Args:
        vertices: (N, 3) float64 vertex positions in the geometry frame [m].

    Returns:
        centre (3,), rotation (3, 3) (right-handed, columns = axes) and semi_axes (3,) [m].
    """
    mean = vertices.mean(axis=0)
    _, _, vt = np.linalg.svd(vertices - mean, full_matrices=False)
    rot = vt.T.copy()
    if np.linalg.det(rot) < 0:
        rot[:, 2] *= -1
    local = (vertices - mean) @ rot
    lo, hi = local.min(axis=0), local.max(axis=0)
    centre = mean + rot @ ((lo + hi) / 2)
    semi = np.maximum((hi - lo) / 2, 1e-4)
    return centre, rot, semi


def load_mesh_vertices(path: Path) -> NDArray[np.float64]:
    """Read a mesh file's vertices (OBJ read directly, any other format through trimesh).

    Args:
        path: the mesh file.

    Returns:
        (N, 3) float64 vertices in the mesh's own units.

    Raises:
        BodyError: the file is missing or has no vertices.
    """
    if not path.is_file():
        raise BodyError(f"mesh file {str(path)!r} not found")
    if path.suffix.lower() == ".obj":
        verts = [
            [float(x) for x in line.split()[1:4]]
            for line in path.read_text(errors="replace").splitlines()
            if line.startswith("v ")
        ]
        arr = np.asarray(verts, dtype=np.float64).reshape(-1, 3)
    else:
        import trimesh  # yourdfpy's own dependency; only needed for non-OBJ meshes

        mesh = trimesh.load(str(path), force="mesh")
        arr = np.asarray(mesh.vertices, dtype=np.float64)  # type: ignore[attr-defined]  # trimesh is untyped
    if len(arr) < 4:
        raise BodyError(f"mesh file {str(path)!r} has fewer than 4 vertices")
    return arr


def ellipsoid_from_geometry(geometry: object, origin: NDArray[np.float64], base_dir: Path) -> Ellipsoid | None:
    """The ellipsoid of one URDF geometry element, in its link frame.

    A geometry of size zero in every direction (a placeholder, as on the zero-mass "fake" links some
    generators emit between revolutes) is no body part: None.

    Args:
        geometry: a yourdfpy ``Geometry`` (sphere, box, cylinder or mesh).
        origin: (4, 4) float64 homogeneous placement of the geometry in the link frame [m].
        base_dir: folder against which relative mesh paths resolve.

    Returns:
        The ellipsoid in the link frame, or None for a zero-size placeholder.

    Raises:
        BodyError: an empty geometry, a negative, partly zero or non-finite size, or an unreadable mesh.
    """
    centre = np.zeros(3)
    rot = np.eye(3)
    if getattr(geometry, "sphere", None) is not None:
        r = float(geometry.sphere.radius)  # type: ignore[attr-defined]
        semi = np.array([r, r, r])
    elif getattr(geometry, "box", None) is not None:
        semi = np.asarray(geometry.box.size, dtype=np.float64) / 2  # type: ignore[attr-defined]
    elif getattr(geometry, "cylinder", None) is not None:
        cyl = geometry.cylinder  # type: ignore[attr-defined]
        semi = np.array([cyl.radius, cyl.radius, cyl.length / 2], dtype=np.float64)
    elif getattr(geometry, "mesh", None) is not None:
        mesh = geometry.mesh  # type: ignore[attr-defined]
        scale = np.ones(3) if mesh.scale is None else np.broadcast_to(np.asarray(mesh.scale, float), (3,))
        fname = str(mesh.filename)
        for prefix in ("package://", "file://"):
            if fname.startswith(prefix):
                fname = fname[len(prefix):]
        path = Path(fname) if Path(fname).is_absolute() else base_dir / fname
        verts = load_mesh_vertices(path)
        if _unit_sphere_like(verts):
            semi = np.abs(scale).astype(np.float64)
        else:
            centre, rot, semi = ellipsoid_from_vertices(verts * scale)
    else:
        raise BodyError("a geometry element has no sphere, box, cylinder or mesh")
    if np.all(np.isfinite(semi)) and np.all(semi == 0):
        return None
    if not np.all(np.isfinite(semi)) or np.any(semi <= 0):
        raise BodyError(f"geometry has a non-positive or non-finite size {semi.tolist()}")
    origin = np.asarray(origin, dtype=np.float64)
    return Ellipsoid(
        centre=origin[:3, :3] @ centre + origin[:3, 3],
        rotation=origin[:3, :3] @ rot,
        semi_axes=np.asarray(semi, dtype=np.float64),
    )
