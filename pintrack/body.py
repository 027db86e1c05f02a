"""The body: a Pinocchio model with a free-flyer root, its ellipsoid parts and its spherical joint groups.

A :class:`Body` is loaded once from a URDF and shared; nothing in pintrack mutates it. Per-frame state (the
pose q and the scale) lives elsewhere, and each user of the body makes its own ``pin.Data``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from pintrack.errors import BodyError, NameNotFoundError
from pintrack.geometry import ellipsoid_from_geometry

CONTINUOUS_LIMIT = 4 * np.pi  # [rad] the limits a continuous joint is given (q holds plain angles)
_UNSUPPORTED = {"prismatic", "planar", "floating"}


def default_body_path() -> Path:
    """Path of the default body, models/human28.urdf."""
    return Path(__file__).resolve().parent.parent / "models" / "human28.urdf"


@dataclass(frozen=True)
class Part:
    """One body part: an ellipsoid rigidly attached to a Pinocchio joint frame.

    Attributes:
        name: the URDF link name.
        joint_id: index of the Pinocchio joint whose frame carries the part.
        centre: (3,) float64 ellipsoid centre in the joint frame [m].
        rotation: (3, 3) float64 ellipsoid axes (columns) in the joint frame.
        semi_axes: (3,) float64 semi-axes [m].
        side: "left", "right" or "centre", from the link name (used for colours only).
    """

    name: str
    joint_id: int
    centre: NDArray[np.float64]
    rotation: NDArray[np.float64]
    semi_axes: NDArray[np.float64]
    side: str

    def normals(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Outward unit normals of the ellipsoid's level surface through each point.

        Args:
            points: (N, 3) joint-frame points [m], on or near the surface.

        Returns:
            (N, 3) float64 joint-frame unit normals (the gradient of the ellipsoid's quadric, normalised).
        """
        n = ((points - self.centre) @ self.rotation / self.semi_axes**2) @ self.rotation.T
        return np.asarray(n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12), dtype=np.float64)


@dataclass(frozen=True)
class JointGroup:
    """An anatomical joint: revolutes whose axes meet in one point, linked by geometry-free links.

    A group of three mutually orthogonal axes is a spherical joint; its rotation ``R_rel`` (the last
    joint's frame in the frame of the joint before the group) factors as
    ``E(b1, q1) E(b2, q2) E(b3, q3) P`` with fixed unit axes ``b_k`` (see :mod:`pintrack.reparam`).

    Attributes:
        name: the common prefix of the joint names (e.g. "left_shoulder").
        joint_ids: Pinocchio joint indices, parent first.
        q_index: indices of the group's angles in q.
        axes: (3, k) float64 the axes b_k in the parent joint's frame.
        offset: (3, 3) float64 the constant factor P.
        spherical: True for three mutually orthogonal axes (re-parametrised while tracking).
    """

    name: str
    joint_ids: tuple[int, ...]
    q_index: tuple[int, ...]
    axes: NDArray[np.float64]
    offset: NDArray[np.float64]
    spherical: bool


@dataclass(frozen=True)
class Chain:
    """A run of joints from a branching of the kinematic tree to the next branching or to its end.

    On the default body the four limbs; on a body with a spine, also the spine up to the shoulders and the
    neck. A chain's angles can be taken from one pose into another as a unit.

    Attributes:
        name: the name of its first joint.
        q_index: indices of its revolute angles in q.
        parts: indices of the parts its joints carry.
    """

    name: str
    q_index: tuple[int, ...]
    parts: tuple[int, ...]


class Body:
    """A trackable body loaded from a URDF (never mutated after loading).

    Attributes:
        model: the Pinocchio model (free-flyer root, nq = 7 + number of revolutes).
        parts: the ellipsoid parts, in URDF link order.
        groups: the anatomical joint groups covering every revolute.
        chains: the kinematic tree cut at its branchings (see :class:`Chain`).
        moved_by: (P, nv) bool, read-only: whether velocity parameter j moves part k (the free flyer's six
            move every part; a revolute moves the parts below it).
        joint_names: (nq - 7,) the revolute joint names in q order.
        lower: (nq - 7,) float64 lower joint limits [rad].
        upper: (nq - 7,) float64 upper joint limits [rad].
        path: the URDF file.
    """

    def __init__(self, path: str | Path) -> None:
        """Load a body; see :meth:`from_urdf`."""
        self.path = Path(path)
        self.model, self._urdf_root = _load_model(self.path)
        self.joint_names: tuple[str, ...] = tuple(self.model.names[j] for j in range(2, self.model.njoints))
        nq = self.model.nq
        self.lower = np.asarray(self.model.lowerPositionLimit[7:nq], dtype=np.float64).copy()
        self.upper = np.asarray(self.model.upperPositionLimit[7:nq], dtype=np.float64).copy()
        self.parts: tuple[Part, ...] = _load_parts(self.model, self.path)
        self.groups: tuple[JointGroup, ...] = _find_groups(self.model, self.parts)
        self.moved_by = _moved_by(self.model, self.parts)
        self.chains: tuple[Chain, ...] = _find_chains(self.model, self.parts)
        self.link_names = tuple(f.name for f in self.model.frames if f.type == pin.FrameType.BODY)
        # the parts' constants stacked once: part_poses runs at every solver step
        self._part_joints = [p.joint_id for p in self.parts]
        self._part_centres = np.array([p.centre for p in self.parts]).reshape(-1, 3)
        self._part_rotations = np.array([p.rotation for p in self.parts]).reshape(-1, 3, 3)

    @classmethod
    def from_urdf(cls, path: str | Path | None = None) -> Body:
        """Load a URDF body (the default body when ``path`` is None).

        Raises:
            BodyError: the file is missing or malformed, has unsupported joints or no geometry.
        """
        return cls(default_body_path() if path is None else path)

    @property
    def nq(self) -> int:
        """Length of q."""
        return int(self.model.nq)

    @property
    def root_link(self) -> str:
        """Name of the root link (the torso on the default body)."""
        return self.link_names[0]

    def part_index(self, name: str) -> int:
        """Index of a part by link name.

        Raises:
            NameNotFoundError: no part has that name.
        """
        for i, p in enumerate(self.parts):
            if p.name == name:
                return i
        raise NameNotFoundError("link", name, [p.name for p in self.parts])

    def joint_index(self, name: str) -> int:
        """Index in q[7:] of a revolute joint by name.

        Raises:
            NameNotFoundError: no revolute joint has that name.
        """
        if name not in self.joint_names:
            raise NameNotFoundError("joint", name, self.joint_names)
        return self.joint_names.index(name)

    def neutral(self) -> NDArray[np.float64]:
        """(nq,) float64 q of the body at the origin, identity orientation, joint angles clipped to 0."""
        q = np.zeros(self.nq)
        q[6] = 1.0
        q[7:] = np.clip(0.0, self.lower, self.upper)
        return q

    def clip(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """A copy of q with joint angles clipped to the limits and the quaternion normalised."""
        out = np.array(q, dtype=np.float64)
        quat = out[3:7] / np.max(np.abs(out[3:7]))  # scaled first: a huge component would overflow the norm
        out[3:7] = quat / np.linalg.norm(quat)
        out[7:] = np.clip(out[7:], self.lower, self.upper)
        return out

    def joint_placements(self, q: NDArray[np.float64], data: pin.Data | None = None) -> list[pin.SE3]:
        """World (camera-frame) placement of every Pinocchio joint frame at q."""
        data = self.model.createData() if data is None else data
        pin.forwardKinematics(self.model, data, q)
        return [data.oMi[j] for j in range(self.model.njoints)]

    def part_poses(
        self, q: NDArray[np.float64], data: pin.Data | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Camera-frame centre and axes of every part's ellipsoid at q.

        Returns:
            centres: (P, 3) float64 ellipsoid centres [m]; rotations: (P, 3, 3) float64 axes (columns).
        """
        data = self.model.createData() if data is None else data
        pin.forwardKinematics(self.model, data, q)
        frames = self.part_frames(data)
        rot = frames[:, :3, :3]
        return self.centres_in(frames), np.matmul(rot, self._part_rotations)

    def part_centres(self, data: pin.Data) -> NDArray[np.float64]:
        """(P, 3) float64 camera-frame ellipsoid centres [m] of every part, as ``data``'s joint placements put them."""
        return self.centres_in(self.part_frames(data))

    def centres_in(self, frames: NDArray[np.float64]) -> NDArray[np.float64]:
        """(P, 3) float64 camera-frame ellipsoid centres [m] of the part frames (P, 4, 4) of :meth:`part_frames`."""
        return np.einsum("kij,kj->ki", frames[:, :3, :3], self._part_centres) + frames[:, :3, 3]

    def part_frames(self, data: pin.Data) -> NDArray[np.float64]:
        """(P, 4, 4) float64 camera-frame placement of every part's joint frame, as ``data`` holds them [m]."""
        oMi = data.oMi
        return np.array([oMi[j].homogeneous for j in self._part_joints]).reshape(-1, 4, 4)

    def joint_centres(self, q: NDArray[np.float64], data: pin.Data | None = None) -> NDArray[np.float64]:
        """(G, 3) float64 camera-frame centre of every joint group [m] (the scoring points with part centres)."""
        oMi = self.joint_placements(q, data)
        return np.array([oMi[g.joint_ids[0]].translation for g in self.groups])


def _moved_by(model: pin.Model, parts: tuple[Part, ...]) -> NDArray[np.bool_]:
    moved = np.zeros((len(parts), model.nv), dtype=bool)
    moved[:, :6] = True
    for k, part in enumerate(parts):
        for j in model.supports[part.joint_id]:
            if j >= 2:  # 0 is the universe, 1 the free flyer
                moved[k, model.idx_vs[j]] = True
    moved.setflags(write=False)
    return moved


def _find_chains(model: pin.Model, parts: tuple[Part, ...]) -> tuple[Chain, ...]:
    children: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(2, model.njoints):
        children[model.parents[j]].append(j)
    chains = []
    for j in range(2, model.njoints):
        if model.parents[j] != 1 and len(children[model.parents[j]]) < 2:
            continue  # not the start of a chain: it follows its only sibling-less parent
        run = [j]
        while len(children[run[-1]]) == 1:
            run.append(children[run[-1]][0])
        carried = tuple(k for k, p in enumerate(parts) if p.joint_id in run)
        if carried:
            chains.append(Chain(str(model.names[j]), tuple(int(model.idx_qs[i]) for i in run), carried))
    return tuple(chains)


def _load_model(path: Path) -> tuple[pin.Model, ET.Element]:
    if path.is_dir():
        raise BodyError(f"body URDF {str(path)!r} is a folder, not a .urdf file")
    if not path.is_file():
        raise BodyError(f"body URDF {str(path)!r} not found")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise BodyError(f"body URDF {str(path)!r} is not valid XML: {exc}") from None
    if root.tag != "robot":
        raise BodyError(f"body URDF {str(path)!r} has no <robot> element")
    continuous = False
    for joint in root.findall("joint"):
        kind = joint.get("type", "")
        if kind in _UNSUPPORTED:
            raise BodyError(
                f"joint {joint.get('name')!r} is {kind}: only revolute, continuous and fixed joints are tracked"
            )
        if kind == "continuous":
            # Pinocchio gives a continuous joint two coordinates (cos, sin); q holds plain angles, so it
            # becomes a revolute with limits wide enough never to bind
            continuous = True
            joint.set("type", "revolute")
            limit = joint.find("limit")
            if limit is None:
                limit = ET.SubElement(joint, "limit", effort="0", velocity="0")
            limit.set("lower", str(-CONTINUOUS_LIMIT))
            limit.set("upper", str(CONTINUOUS_LIMIT))
    try:
        if continuous:
            model = pin.buildModelFromXML(ET.tostring(root, encoding="unicode"), pin.JointModelFreeFlyer())
        else:
            model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    except Exception as exc:  # Pinocchio raises bare RuntimeError/ValueError on malformed URDFs
        raise BodyError(f"body URDF {str(path)!r} cannot be loaded: {str(exc).splitlines()[0]}") from None
    if model.nq != model.nv + 1:
        raise BodyError(f"body URDF {str(path)!r} has joints that are not plain revolutes")
    return model, root


def _side(name: str) -> str:
    low = name.lower()
    if low.startswith(("left", "l_")) or "left" in low:
        return "left"
    if low.startswith(("right", "r_")) or "right" in low:
        return "right"
    return "centre"


def _load_parts(model: pin.Model, path: Path) -> tuple[Part, ...]:
    import yourdfpy

    try:
        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                                  build_collision_scene_graph=False, load_collision_meshes=False)
    except Exception as exc:
        raise BodyError(f"body URDF {str(path)!r} cannot be parsed: {str(exc).splitlines()[0]}") from None
    parts: list[Part] = []
    for link in urdf.robot.links:
        geoms = link.collisions if link.collisions else link.visuals
        if not geoms:
            continue
        if not model.existFrame(link.name):
            continue
        frame = model.frames[model.getFrameId(link.name)]
        jMl = frame.placement.homogeneous
        for g in geoms:
            if g.geometry is None:
                continue
            origin = np.eye(4) if g.origin is None else np.asarray(g.origin, dtype=np.float64)
            ell = ellipsoid_from_geometry(g.geometry, origin, path.parent)
            if ell is None:
                continue
            same = sum(p.name.split("#")[0] == link.name for p in parts)
            name = link.name if same == 0 else f"{link.name}#{same}"
            parts.append(
                Part(
                    name=name,
                    joint_id=int(frame.parentJoint),
                    centre=jMl[:3, :3] @ ell.centre + jMl[:3, 3],
                    rotation=jMl[:3, :3] @ ell.rotation,
                    semi_axes=ell.semi_axes,
                    side=_side(link.name),
                )
            )
    if not parts:
        raise BodyError(f"body URDF {str(path)!r} has no link with collision or visual geometry")
    return tuple(parts)


def _joint_axes(model: pin.Model) -> dict[int, NDArray[np.float64]]:
    """Each revolute's unit axis in its own joint frame, read off Pinocchio's LOCAL Jacobian."""
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    axes = {}
    for j in range(2, model.njoints):
        jac = pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL)
        w = jac[3:, model.idx_vs[j]]
        axes[j] = w / np.linalg.norm(w)
    return axes


def _common_prefix(names: list[str]) -> str:
    if len(names) == 1:
        return names[0].rsplit("_", 1)[0] if "_" in names[0] else names[0]
    pre = names[0]
    for n in names[1:]:
        while not n.startswith(pre):
            pre = pre[:-1]
    if not pre.endswith("_") and "_" in pre:  # "jL5S1_rotx", "jL5S1_roty" -> "jL5S1", not "jL5S1_rot"
        pre = pre.rsplit("_", 1)[0]
    return pre.rstrip("_") or names[0]


def _find_groups(model: pin.Model, parts: tuple[Part, ...]) -> tuple[JointGroup, ...]:
    carrying = {p.joint_id for p in parts}
    axes = _joint_axes(model)
    chains: list[list[int]] = []
    group_of: dict[int, int] = {}
    for j in range(2, model.njoints):
        parent = model.parents[j]
        offset = np.linalg.norm(model.jointPlacements[j].translation)
        if parent >= 2 and parent not in carrying and offset < 1e-9 and len(chains[group_of[parent]]) < 3:
            chains[group_of[parent]].append(j)
            group_of[j] = group_of[parent]
        else:
            group_of[j] = len(chains)
            chains.append([j])
    groups = []
    for chain in chains:
        rots, bs = np.eye(3), []
        for j in chain:
            rots = rots @ model.jointPlacements[j].rotation
            bs.append(rots @ axes[j])
        b = np.array(bs).T
        spherical = len(chain) == 3 and np.allclose(b.T @ b, np.eye(3), atol=1e-6)
        groups.append(
            JointGroup(
                name=_common_prefix([model.names[j] for j in chain]),
                joint_ids=tuple(chain),
                q_index=tuple(int(model.idx_qs[j]) for j in chain),
                axes=b,
                offset=rots,
                spherical=bool(spherical),
            )
        )
    return tuple(groups)
