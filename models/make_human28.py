"""Generate models/human28.urdf, the default 28-DOF body (run once; the URDF is committed).

Body frame: x forward (out of the chest), y to the body's left, z up. Each link's origin is the
centre of the joint that moves it; each part's ellipsoid is a unit-sphere mesh scaled by its semi-axes.
Proportions: an adult of about 1.70 m with the torso origin at the hip centres, 0.90 m above the floor.
"""

from pathlib import Path

MESH = "meshes/unit_sphere.obj"

# link: (ellipsoid centre in the link frame [m], semi-axes [m], rgba)
PARTS = {
    "torso": ((0.0, 0.0, 0.26), (0.11, 0.165, 0.32)),
    "head": ((0.015, 0.0, 0.12), (0.10, 0.08, 0.12)),
    "upper_arm": ((0.0, 0.0, -0.145), (0.05, 0.05, 0.165)),
    "forearm": ((0.0, 0.0, -0.125), (0.04, 0.04, 0.145)),
    "hand": ((0.0, 0.0, -0.08), (0.045, 0.02, 0.085)),
    "thigh": ((0.0, 0.0, -0.21), (0.075, 0.075, 0.24)),
    "calf": ((0.0, 0.0, -0.215), (0.055, 0.055, 0.24)),
}


def _inertial(mass: float) -> str:
    i = 0.01 * mass
    return (
        f'    <inertial><mass value="{mass}"/><origin xyz="0 0 0"/>'
        f'<inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>\n'
    )


def _part_link(name: str, kind: str, mass: float) -> str:
    centre, axes = PARTS[kind]
    xyz = " ".join(f"{c:g}" for c in centre)
    scale = " ".join(f"{a:g}" for a in axes)
    geom = f'<origin xyz="{xyz}" rpy="0 0 0"/><geometry><mesh filename="{MESH}" scale="{scale}"/></geometry>'
    return (
        f'  <link name="{name}">\n{_inertial(mass)}'
        f"    <visual>{geom}</visual>\n    <collision>{geom}</collision>\n  </link>\n"
    )


def _empty_link(name: str) -> str:
    return f'  <link name="{name}">\n{_inertial(0.01)}  </link>\n'


def _revolute(name, parent, child, xyz, axis, lower, upper) -> str:
    return (
        f'  <joint name="{name}" type="revolute">\n'
        f'    <parent link="{parent}"/><child link="{child}"/>\n'
        f'    <origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>\n'
        f'    <limit lower="{lower}" upper="{upper}" effort="100" velocity="10"/>\n'
        f"  </joint>\n"
    )


def _chain(joint: str, parent: str, child: str, xyz: str, dofs) -> str:
    """Revolutes meeting in one point: zero-length, geometry-free links between them."""
    out = ""
    links = [f"{joint}_link{k + 1}" for k in range(len(dofs) - 1)] + [child]
    prev = parent
    for k, (dof, axis, lower, upper) in enumerate(dofs):
        if k < len(dofs) - 1:
            out += _empty_link(links[k])
        out += _revolute(f"{joint}_{dof}", prev, links[k], xyz if k == 0 else "0 0 0", axis, lower, upper)
        prev = links[k]
    return out


def main() -> None:
    out = '<?xml version="1.0"?>\n<robot name="human28">\n'
    out += _part_link("torso", "torso", 30.0)
    out += _part_link("head", "head", 5.0)
    out += '  <joint name="neck" type="fixed"><parent link="torso"/><child link="head"/>'
    out += '<origin xyz="0 0 0.57" rpy="0 0 0"/></joint>\n'
    for side, sy in (("left", 1), ("right", -1)):
        m = "" if sy > 0 else "-"  # mirror the axes that flip with the side
        out += _part_link(f"{side}_upper_arm", "upper_arm", 2.0)
        out += _part_link(f"{side}_forearm", "forearm", 1.5)
        out += _part_link(f"{side}_hand", "hand", 0.5)
        out += _part_link(f"{side}_thigh", "thigh", 8.0)
        out += _part_link(f"{side}_calf", "calf", 4.0)
        out += _chain(
            f"{side}_shoulder", "torso", f"{side}_upper_arm", f"0 {sy * 0.19:g} 0.50",
            [("flexion", "0 -1 0", -1.0, 3.0), ("abduction", f"{m}1 0 0", -0.6, 2.8),
             ("rotation", f"0 0 {m}1", -1.6, 1.6)],
        )
        out += _chain(
            f"{side}_elbow", f"{side}_upper_arm", f"{side}_forearm", "0 0 -0.29",
            [("flexion", "0 -1 0", 0.0, 2.6), ("pronation", f"0 0 {m}1", -1.5, 1.5)],
        )
        out += _chain(
            f"{side}_wrist", f"{side}_forearm", f"{side}_hand", "0 0 -0.25",
            [("flexion", f"{'-' if sy > 0 else ''}1 0 0", -1.2, 1.2), ("deviation", "0 1 0", -0.5, 0.5)],
        )
        out += _chain(
            f"{side}_hip", "torso", f"{side}_thigh", f"0 {sy * 0.09:g} 0",
            [("flexion", "0 -1 0", -0.5, 2.0), ("abduction", f"{m}1 0 0", -0.5, 0.8),
             ("rotation", f"0 0 {m}1", -0.7, 0.7)],
        )
        out += _chain(
            f"{side}_knee", f"{side}_thigh", f"{side}_calf", "0 0 -0.42",
            [("flexion", "0 1 0", 0.0, 2.4)],
        )
    out += "</robot>\n"
    here = Path(__file__).parent
    (here / "human28.urdf").write_text(out)
    (here / "meshes").mkdir(exist_ok=True)
    (here / "meshes" / "unit_sphere.obj").write_text(_unit_sphere_obj())


def _unit_sphere_obj(n_lat: int = 12, n_lon: int = 24) -> str:
    import math

    verts = [(0.0, 0.0, 1.0)]
    for i in range(1, n_lat):
        th = math.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * math.pi * j / n_lon
            verts.append((math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)))
    verts.append((0.0, 0.0, -1.0))
    faces = []
    ring = lambda i, j: 2 + (i - 1) * n_lon + (j % n_lon)  # noqa: E731 (1-based OBJ index)
    for j in range(n_lon):
        faces.append((1, ring(1, j), ring(1, j + 1)))
    for i in range(1, n_lat - 1):
        for j in range(n_lon):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)
            faces += [(a, d, c), (a, c, b)]
    last = len(verts)
    for j in range(n_lon):
        faces.append((last, ring(n_lat - 1, j + 1), ring(n_lat - 1, j)))
    lines = ["# unit sphere"] + [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
    lines += [f"f {a} {b} {c}" for a, b, c in faces]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
