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
    lgth = (length, length, length)
    part = (girth, girth, length)
    for joint in root.findall("joint"):
        origin = joint.find("origin")
        if origin is not None and origin.get("xyz"):
            origin.set("xyz", _scaled(origin.get("xyz", ""), lgth))
    for link in root.findall("link"):
        for elem in link.findall("visual") + link.findall("collision"):
            origin = elem.find("origin")
            if origin is not None and origin.get("xyz"):
                origin.set("xyz", _scaled(origin.get("xyz", ""), lgth))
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
                    g.set("radius", f"{float(g.get('radius', '0')) * girth:.6g}")
                    g.set("length", f"{float(g.get('length', '0')) * length:.6g}")
                elif g.tag == "sphere":
                    g.set("radius", f"{float(g.get('radius', '0')) * (girth * girth * length) ** (1 / 3):.6g}")
    out = Path(dst)
    ET.ElementTree(root).write(out, encoding="unicode", xml_declaration=True)
    return out
