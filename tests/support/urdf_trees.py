"""Random kinematic trees as URDF text, and their independent Lagrangian model.

A tree is drawn as links 0..L-1, link 0 the root, each other link hanging from an
earlier one by a revolute, continuous, prismatic or fixed joint with a random origin
(xyz, rpy) and axis; links may have no <inertial> (massless) and inertials have
random origins with rpy. Declaration order in the text is shuffled.
"""

from dataclasses import dataclass

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

import lagrange
from strategies import finite, inertias

JOINT_TYPES = ["revolute", "continuous", "prismatic", "fixed"]


@dataclass
class TreeJoint:
    name: str
    type: str
    parent: int
    child: int
    xyz: tuple
    rpy: tuple
    axis: tuple
    damping: float
    friction: float


@dataclass
class TreeLink:
    name: str
    mass: float | None      # None: no <inertial>
    xyz: tuple
    rpy: tuple
    inertia: np.ndarray


@dataclass
class Tree:
    links: list
    joints: list            # joints[k] reaches links[k + 1]
    link_order: list        # declaration order in the text
    joint_order: list


def _vec(draw, lo, hi):
    return tuple(draw(st.lists(st.floats(lo, hi, **finite), min_size=3, max_size=3)))


@st.composite
def trees(draw, max_links=7) -> Tree:
    count = draw(st.integers(2, max_links))
    links = []
    for k in range(count):
        massless = draw(st.booleans()) and draw(st.booleans())   # one in four
        links.append(TreeLink(f"link{k}", None if massless else draw(st.floats(0.1, 5.0, **finite)),
                              _vec(draw, -0.3, 0.3), _vec(draw, -np.pi, np.pi), draw(inertias())))
    joints = []
    for k in range(1, count):
        axis = np.array(draw(st.sampled_from([(0.0, 0.0, 1.0), (1.0, 0.0, 0.0), None])) or _vec(draw, -1, 1))
        assume(np.linalg.norm(axis) > 0.1)
        joints.append(TreeJoint(
            f"joint{k}", draw(st.sampled_from(JOINT_TYPES)), draw(st.integers(0, k - 1)), k,
            _vec(draw, -0.5, 0.5), _vec(draw, -np.pi, np.pi), tuple(axis / np.linalg.norm(axis)),
            draw(st.sampled_from([0.0, 0.3])), draw(st.sampled_from([0.0, 0.2]))))
    assume(any(j.type != "fixed" for j in joints))
    return Tree(links, joints, draw(st.permutations(range(count))), draw(st.permutations(range(count - 1))))


def _f(x) -> str:
    """Numbers written with every digit (repr of a float round-trips exactly)."""
    return " ".join(repr(float(v)) for v in np.atleast_1d(x))


def to_urdf(tree: Tree, name="random_tree") -> str:
    parts = [f'<robot name="{name}">']
    for k in tree.link_order:
        link = tree.links[k]
        if link.mass is None:
            parts.append(f'  <link name="{link.name}"/>')
            continue
        I = link.inertia
        parts.append(
            f'  <link name="{link.name}"><inertial><origin xyz="{_f(link.xyz)}" rpy="{_f(link.rpy)}"/>'
            f'<mass value="{_f(link.mass)}"/><inertia ixx="{_f(I[0, 0])}" ixy="{_f(I[0, 1])}" ixz="{_f(I[0, 2])}" '
            f'iyy="{_f(I[1, 1])}" iyz="{_f(I[1, 2])}" izz="{_f(I[2, 2])}"/></inertial></link>')
    for k in tree.joint_order:
        j = tree.joints[k]
        limit = '<limit lower="-3" upper="3" effort="10" velocity="1"/>' if j.type in ("revolute", "prismatic") else ""
        parts.append(
            f'  <joint name="{j.name}" type="{j.type}"><parent link="{tree.links[j.parent].name}"/>'
            f'<child link="{tree.links[j.child].name}"/><origin xyz="{_f(j.xyz)}" rpy="{_f(j.rpy)}"/>'
            f'<axis xyz="{_f(j.axis)}"/>{limit}<dynamics damping="{_f(j.damping)}" friction="{_f(j.friction)}"/></joint>')
    parts.append("</robot>")
    return "\n".join(parts)


def rpy_matrix(rpy) -> np.ndarray:
    """URDF rpy: fixed-axis roll about x, pitch about y, yaw about z: Rz Ry Rx."""
    r, p, y = rpy
    Rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    Ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    Rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _pose(xyz, rpy) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rpy_matrix(rpy), xyz
    return T


def _motion(joint: TreeJoint, q) -> np.ndarray:
    """4x4 motion of a joint by q (any shape, real or complex): shape q.shape + (4, 4).

    The rotation is built from the unit quaternion (cos q/2, sin q/2 u), not from nedyn's
    Rodrigues formula, so that the two are independent."""
    u = np.array(joint.axis)
    q = np.asarray(q)
    T = np.zeros(q.shape + (4, 4), dtype=np.result_type(q, float))
    T[..., 3, 3] = 1
    if joint.type == "prismatic":
        T[..., :3, :3] = np.eye(3)
        T[..., :3, 3] = q[..., None] * u
        return T
    w, (x, y, z) = np.cos(q / 2), [np.sin(q / 2) * k for k in u]
    T[..., :3, :3] = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)
    return T


def tree_model(tree: Tree, joint_names) -> lagrange.Model:
    """The Lagrangian model of the tree, straight from its description; q in the order
    of joint_names (nedyn's)."""
    index = {name: k for k, name in enumerate(joint_names)}

    def frames(q):
        q = np.asarray(q)
        world = [np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4)).astype(np.result_type(q, float))]
        for j in tree.joints:    # parents come first: joints[k] reaches links[k + 1]
            T = world[j.parent] @ _pose(j.xyz, j.rpy)
            if j.type != "fixed":
                T = T @ _motion(j, q[..., index[j.name]])
            world.append(T)
        return np.stack(world, axis=-3)

    mass = np.array([link.mass or 0.0 for link in tree.links])
    com = np.array([link.xyz for link in tree.links])
    inertia = np.array([rpy_matrix(l.rpy) @ l.inertia @ rpy_matrix(l.rpy).T if l.mass is not None
                        else np.zeros((3, 3)) for l in tree.links])
    return lagrange.Model(frames, mass, com, inertia, np.zeros(len(joint_names)), np.array([0, 0, -9.81]))
