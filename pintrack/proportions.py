"""A body's proportions changed: a URDF rewritten with longer or shorter segments and thicker or thinner parts.

Lengths (joint and geometry origins, and geometry extent along each link's z axis, the long axis of a limb
in the default body) scale by ``length``; extents across it (x, y) by ``girth``. Meshes keep their files and
change their ``scale``; primitives change their sizes.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from pintrack.errors import BodyError


def _scaled(values: str, factors: tuple[float, float, float]) -> str:
    nums = [float(v) for v in values.split()]
    return " ".join(f"{v * f:.6g}" for v, f in zip(nums, factors, strict=True))


def scale_urdf(src: str | Path, dst: str | Path, length: float = 1.0, girth: float = 1.0) -> Path:
    """Write a copy of the URDF ``src`` at ``dst`` with its proportions changed.

    Args:
        src: the body URDF to start from.
        dst: where to write the new URDF (mesh paths are made absolute so it works from anywhere).
        length: factor on segment lengths (joint offsets) and on part extents along z.
        girth: factor on part extents along x and y.

    Raises:
        BodyError: the file is missing or not a URDF, or a factor is not positive.
    """
    if not (length > 0 and girth > 0):
        raise BodyError(f"proportion factors must be positive, got length {length} and girth {girth}")
    src = Path(src)
    try:
        root = ET.parse(src).getroot()
    except (OSError, ET.ParseError) as exc:
        raise BodyError(f"body URDF {str(src)!r} cannot be read: {exc}") from None
    for joint in root.findall("joint"):
        _scale_origin(joint, (length, length, length))
    for link in root.findall("link"):
        _scale_link_geometry(link, (girth, girth, length), src)
    out = Path(dst)
    ET.ElementTree(root).write(out, encoding="unicode", xml_declaration=True)
    return out


def _scale_origin(elem: ET.Element, factors: tuple[float, float, float]) -> None:
    origin = elem.find("origin")
    if origin is not None and origin.get("xyz"):
        origin.set("xyz", _scaled(origin.get("xyz", ""), factors))


def _scale_link_geometry(link: ET.Element, part: tuple[float, float, float], src: Path,
                         only_unrotated: bool = False) -> None:
    """Scale a link's visual and collision geometry (origins and extents) by ``part`` along its x, y, z."""
    for elem in link.findall("visual") + link.findall("collision"):
        origin = elem.find("origin")
        if only_unrotated and origin is not None and any(float(v) for v in origin.get("rpy", "0 0 0").split()):
            continue  # a rotated geometry's own axes are not the link's: left as it is
        _scale_origin(elem, part)
        geom = elem.find("geometry")
        if geom is None:
            continue
        for g in geom:
            if g.tag == "mesh":
                fname = g.get("filename", "")
                if fname and not fname.startswith(("package://", "/")):
                    g.set("filename", str((src.parent / fname).resolve()))
                g.set("scale", _scaled(g.get("scale", "1 1 1"), part))
            elif g.tag == "box":
                g.set("size", _scaled(g.get("size", ""), part))
            elif g.tag == "cylinder":
                g.set("radius", f"{float(g.get('radius', '0')) * (part[0] * part[1]) ** 0.5:.6g}")
                g.set("length", f"{float(g.get('length', '0')) * part[2]:.6g}")
            elif g.tag == "sphere":
                g.set("radius", f"{float(g.get('radius', '0')) * (part[0] * part[1] * part[2]) ** (1 / 3):.6g}")


def scale_links(src: str | Path, dst: str | Path, joints: dict[str, list[float]],
                links: dict[str, list[float]]) -> Path:
    """Write a copy of the URDF ``src`` at ``dst`` with chosen joint offsets and link geometries scaled.

    Args:
        src: the body URDF to start from.
        dst: where to write the new URDF (relative mesh paths are made absolute).
        joints: URDF joint name -> (3,) factors on its origin's x, y, z.
        links: link name -> (3,) factors on its geometry along the link's x, y, z (geometry whose origin
            is rotated is left as it is).

    Raises:
        BodyError: the file is missing or not a URDF, or a factor is not positive.
    """
    src = Path(src)
    if any(f <= 0 for fs in list(joints.values()) + list(links.values()) for f in fs):
        raise BodyError("proportion factors must be positive")
    try:
        root = ET.parse(src).getroot()
    except (OSError, ET.ParseError) as exc:
        raise BodyError(f"body URDF {str(src)!r} cannot be read: {exc}") from None
    for joint in root.findall("joint"):
        name = joint.get("name", "")
        if name in joints:
            _scale_origin(joint, tuple(joints[name]))  # type: ignore[arg-type]
    for link in root.findall("link"):
        name = link.get("name", "")
        if name in links:
            _scale_link_geometry(link, tuple(links[name]), src, only_unrotated=True)  # type: ignore[arg-type]
        else:
            _scale_link_geometry(link, (1.0, 1.0, 1.0), src)  # mesh paths made absolute all the same
    out = Path(dst)
    ET.ElementTree(root).write(out, encoding="unicode", xml_declaration=True)
    return out
