"""Exports of a tracking result: CSV (joint angles in degrees), JSON, and BVH built from the URDF.

BVH layout: one BVH joint per anatomical joint group, whose frame is the Pinocchio frame of the group's last
revolute, re-expressed by a constant change of basis so that the rest pose (all channels zero) stands upright
in the usual Y-up, facing +Z convention (the body's left is +X, up +Y, forward +Z). Offsets are the URDF's
joint placements; links fixed to a joint (the head) become joints with constant zero rotation; each leaf
gets an End Site at the far end of its part. World coordinates: the camera frame turned Y up (x right, y up,
z towards the viewer) [m]. Channels are ZXY Euler angles in degrees, which Blender's BVH importer reads.
"""

from __future__ import annotations

import csv
import io as _io
import json
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from pintrack.body import Body
from pintrack.errors import NameNotFoundError, ResultError
from pintrack.pose import quat_xyzw_to_matrix

FORMATS = ("bvh", "csv", "json")
CAMERA_TO_YUP = np.diag([1.0, -1.0, -1.0])
BVH_TO_BODY = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # columns: BVH X, Y, Z in body axes
_ROOT = "root"


def _times(result: dict[str, NDArray[Any]], fps: float) -> NDArray[np.float64]:
    if "time_s" in result and len(result["time_s"]) == len(result["q"]):
        return np.asarray(result["time_s"], dtype=np.float64)
    return np.arange(len(result["q"])) / fps


def csv_columns(body: Body) -> list[str]:
    """Column names of the CSV export: time, root position and quaternion, scale, then one per joint angle."""
    return (["time_s", "root_x_m", "root_y_m", "root_z_m", "root_qx", "root_qy", "root_qz", "root_qw",
             "scale_px_per_m"] + [f"{name}_deg" for name in body.joint_names])


def to_csv(body: Body, result: dict[str, NDArray[Any]], fps: float = 30.0) -> str:
    """The result as CSV text: one row per frame, joint angles in degrees (17 significant digits)."""
    q = np.asarray(result["q"], dtype=np.float64)
    table = np.column_stack([_times(result, fps), q[:, :7], result["scale"], np.degrees(q[:, 7:])])
    buf = _io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(csv_columns(body))
    for row in table:
        writer.writerow([repr(float(v)) for v in row])
    return buf.getvalue()


def read_csv(path: str | Path) -> tuple[list[str], NDArray[np.float64]]:
    """Read a CSV export back: its column names and (T, C) float64 values (angles in degrees)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ResultError(f"CSV {str(path)!r} is empty")
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]], dtype=np.float64)


def to_json(body: Body, result: dict[str, NDArray[Any]], fps: float = 30.0) -> str:
    """The result as JSON: joint names, fps, times, q (radians, as in the .npz) and scale per frame."""
    doc = {
        "joint_names": list(body.joint_names),
        "fps": fps,
        "time_s": _times(result, fps).tolist(),
        "q": np.asarray(result["q"], dtype=np.float64).tolist(),
        "scale": np.asarray(result["scale"], dtype=np.float64).tolist(),
    }
    return json.dumps(doc)


@dataclass(frozen=True)
class _Node:
    name: str
    parent: int  # index into the node list, -1 for the root
    joint: int  # Pinocchio joint whose frame the node follows (the group's last revolute)
    offset: NDArray[np.float64]  # in the parent's BVH frame [m]
    fixed: NDArray[np.float64] | None  # (3, 3) constant rotation of a fixed link in its joint's frame
    end: NDArray[np.float64] | None  # End Site offset in this node's BVH frame [m]


def _nodes(body: Body) -> list[_Node]:
    model = body.model
    nodes = [_Node(_ROOT, -1, 1, np.zeros(3), None, None)]
    node_of_joint = {1: 0}
    for g in body.groups:  # groups come in Pinocchio's (parents first) order
        parent = node_of_joint[model.parents[g.joint_ids[0]]]
        offset = BVH_TO_BODY.T @ model.jointPlacements[g.joint_ids[0]].translation
        node_of_joint[g.joint_ids[-1]] = len(nodes)
        nodes.append(_Node(g.name, parent, g.joint_ids[-1], offset, None, None))
    has_child = {n.parent for n in nodes}
    out: list[_Node] = []
    for i, n in enumerate(nodes):
        tip = None
        parts = [p for p in body.parts if p.joint_id == n.joint]
        own = [p for p in parts if _link_placement(body, p.name).isIdentity()]
        if i not in has_child and own:
            tip = BVH_TO_BODY.T @ _far_end(own[0].centre, own[0].rotation, own[0].semi_axes)
        elif i not in has_child:
            tip = np.array([0.0, -0.05, 0.0])
        out.append(_Node(n.name, n.parent, n.joint, n.offset, None, tip))
    for p in body.parts:  # links fixed to a joint frame (the head on the torso)
        placement = _link_placement(body, p.name)
        if placement.isIdentity():
            continue
        parent = next(i for i, n in enumerate(out) if n.joint == p.joint_id and n.fixed is None)
        tip = _far_end(placement.inverse().act(p.centre), placement.rotation.T @ p.rotation, p.semi_axes)
        out.append(_Node(p.name.split("#")[0], parent, p.joint_id, BVH_TO_BODY.T @ placement.translation,
                         BVH_TO_BODY.T @ placement.rotation @ BVH_TO_BODY, BVH_TO_BODY.T @ tip))
    return out


def _far_end(centre: NDArray[np.float64], rotation: NDArray[np.float64], semi_axes: NDArray[np.float64]
             ) -> NDArray[np.float64]:
    """(3,) the end of an ellipsoid's longest axis away from its frame's origin (a limb's tip) [m]."""
    axis = rotation[:, int(np.argmax(semi_axes))] * float(np.max(semi_axes))
    return centre + (axis if centre @ axis >= 0 else -axis)


def _link_placement(body: Body, part_name: str) -> pin.SE3:
    link = part_name.split("#")[0]
    return body.model.frames[body.model.getFrameId(link)].placement


def to_bvh(body: Body, result: dict[str, NDArray[Any]], fps: float = 30.0) -> str:
    """The result as BVH text (see the module docstring for the conventions)."""
    nodes = _nodes(body)
    children: dict[int, list[int]] = {i: [] for i in range(len(nodes))}
    for i, n in enumerate(nodes):
        if n.parent >= 0:
            children[n.parent].append(i)
    lines = ["HIERARCHY"]

    def emit(i: int, depth: int) -> None:
        n, pad = nodes[i], "\t" * depth
        lines.append(f"{pad}{'ROOT' if i == 0 else 'JOINT'} {n.name}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}\tOFFSET {' '.join(f'{v:.6f}' for v in n.offset)}")
        chans = "Xposition Yposition Zposition Zrotation Xrotation Yrotation" if i == 0 else \
            "Zrotation Xrotation Yrotation"
        lines.append(f"{pad}\tCHANNELS {6 if i == 0 else 3} {chans}")
        for c in children[i]:
            emit(c, depth + 1)
        if n.end is not None and not children[i]:
            lines.extend([f"{pad}\tEnd Site", f"{pad}\t{{",
                          f"{pad}\t\tOFFSET {' '.join(f'{v:.6f}' for v in n.end)}", f"{pad}\t}}"])
        lines.append(f"{pad}}}")

    emit(0, 0)
    q = np.asarray(result["q"], dtype=np.float64)
    lines += ["MOTION", f"Frames: {len(q)}", f"Frame Time: {1.0 / fps:.8f}"]
    data = body.model.createData()
    for qt in q:
        pin.forwardKinematics(body.model, data, qt)
        row: list[float] = list(CAMERA_TO_YUP @ qt[:3])
        for i, n in enumerate(nodes):
            if i == 0:
                rot = CAMERA_TO_YUP @ quat_xyzw_to_matrix(qt[3:7]) @ BVH_TO_BODY
            elif n.fixed is not None:
                rot = n.fixed
            else:
                parent_joint = nodes[n.parent].joint
                rel = data.oMi[parent_joint].rotation.T @ data.oMi[n.joint].rotation
                rot = BVH_TO_BODY.T @ rel @ BVH_TO_BODY
            with warnings.catch_warnings():
                # at a gimbal lock scipy sets the third angle to zero; the rotation is still reproduced
                warnings.simplefilter("ignore", UserWarning)
                row += list(Rotation.from_matrix(rot).as_euler("ZXY", degrees=True))
        lines.append(" ".join(f"{v:.6f}" for v in row))
    return "\n".join(lines) + "\n"


def bvh_joint_nodes(body: Body) -> dict[str, int]:
    """BVH joint name -> the Pinocchio joint whose origin it sits at (for checking an export)."""
    return {n.name: n.joint for n in _nodes(body) if n.fixed is None}


def export(body: Body, result: dict[str, NDArray[Any]], fmt: str, fps: float = 30.0) -> str:
    """The result in one of :data:`FORMATS`.

    Raises:
        NameNotFoundError: an unknown format.
    """
    writers = {"bvh": to_bvh, "csv": to_csv, "json": to_json}
    if fmt not in writers:
        raise NameNotFoundError("format", fmt, FORMATS)
    return writers[fmt](body, result, fps)
