"""DH tables: the plain description of a serial chain, and its builder into a Robot.

Conventions (De Luca/Siciliano/Corke for standard DH, Craig for modified DH):

- standard: ^{i-1}T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i); link frame i sits
  at the distal end of link i, on joint axis i+1.
- modified: ^{i-1}T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i); link frame i
  sits on joint axis i. The row of joint i holds alpha_{i-1} and a_{i-1}.

The joint variable is theta_i = q_i + offset_i (revolute) or d_i = q_i + offset_i
(prismatic). Centre of mass and inertia (about the centre of mass) are in link
frame i, as in the toolbox.
"""

from __future__ import annotations

import dataclasses
from types import MappingProxyType
from typing import Mapping

import numpy as np

from .inertia_tensor import rotate_inertia, triangle_inequality_problem
from .robot import DEFAULT_GRAVITY, Robot

STANDARD = "standard"
MODIFIED = "modified"
CONVENTIONS = (STANDARD, MODIFIED)


@dataclasses.dataclass(frozen=True)
class DHJoint:
    """One row of a DH table with the dynamic parameters of its link.

    The joint angle is theta + q + offset for a revolute joint, the joint length
    d + q + offset for a prismatic one (files keep the variable's key at 0).

    Lengths in m, angles in rad, mass in kg, com in m (link frame i), inertia in
    kg m^2 about the centre of mass (link frame i); motor-side drive parameters
    as in Corke's toolbox: motor_inertia Jm (kg m^2), gear_ratio G, viscous B
    (N m s/rad), coulomb (Tc+, Tc-) (N m); limits (lower, upper) or None.
    """

    type: str
    a: float
    alpha: float
    d: float = 0.0
    theta: float = 0.0
    offset: float = 0.0
    mass: float = 0.0
    com: tuple = (0.0, 0.0, 0.0)
    inertia: tuple = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    motor_inertia: float = 0.0
    gear_ratio: float = 1.0
    viscous: float = 0.0
    coulomb: tuple = (0.0, 0.0)
    limits: tuple | None = None
    name: str = ""


@dataclasses.dataclass(frozen=True)
class DHTable:
    """A serial robot as a DH table, in the conventions of its file."""

    name: str
    convention: str
    joints: tuple
    gravity: tuple = DEFAULT_GRAVITY
    base: tuple = tuple(map(tuple, np.eye(4)))
    source: str = ""
    poses: Mapping = dataclasses.field(default_factory=lambda: MappingProxyType({}))
    path: str | None = None

    def joint_names(self) -> tuple:
        """The joints' names, q1..qn where the file gives none."""
        return tuple(j.name or f"q{i + 1}" for i, j in enumerate(self.joints))


def rotx(t: float) -> np.ndarray:
    """4x4 rotation about x by t rad."""
    c, s = np.cos(t), np.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rotz(t: float) -> np.ndarray:
    """4x4 rotation about z by t rad."""
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def transl(x: float, y: float, z: float) -> np.ndarray:
    """4x4 translation."""
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _split(convention: str, j: DHJoint) -> tuple:
    """The constant transforms around joint j's motion: ^{i-1}T_i = before Motion(q) after,
    with Motion a rotation about, or translation along, z by q + offset.

    Rz(theta) and Tz(d) commute, so the constant theta and d of either joint type
    go before the motion.
    """
    const_along_z = rotz(j.theta) @ transl(0, 0, j.d)
    if convention == STANDARD:
        return const_along_z, transl(j.a, 0, 0) @ rotx(j.alpha)
    return rotx(j.alpha) @ transl(j.a, 0, 0) @ const_along_z, np.eye(4)


def robot_from_dh(table: DHTable) -> Robot:
    """Build the Robot of a DH table.

    Body i's frame is the frame reached just after joint i's motion; for standard DH
    that is link frame i-1 moved by joint i, so link i's inertial parameters are
    carried from link frame i into it through Tx(a_i) Rx(alpha_i).
    """
    n = len(table.joints)
    R_parent_joint, p_parent_joint = np.empty((n, 3, 3)), np.empty((n, 3))
    com, inertia_com, T_body_link = np.empty((n, 3)), np.empty((n, 3, 3)), np.empty((n, 4, 4))
    lint = []
    after_parent = np.eye(4)
    names = table.joint_names()
    for i, j in enumerate(table.joints):
        before, after = _split(table.convention, j)
        placement = after_parent @ before
        R_parent_joint[i], p_parent_joint[i] = placement[:3, :3], placement[:3, 3]
        R_link = after[:3, :3]
        com[i] = R_link @ np.asarray(j.com, dtype=float) + after[:3, 3]
        I_link = np.asarray(j.inertia, dtype=float)
        inertia_com[i] = rotate_inertia(R_link, I_link)
        T_body_link[i] = after
        after_parent = after
        problem = triangle_inequality_problem(I_link)
        if problem:
            lint.append(f"link of joint {i + 1} ({names[i]!r}): inertia {problem}")
    coulomb = np.array([j.coulomb for j in table.joints], dtype=float)
    limits = np.array([j.limits if j.limits is not None else (-np.inf, np.inf)
                       for j in table.joints], dtype=float)
    return Robot(
        name=table.name,
        joint_names=names,
        joint_types=tuple(j.type for j in table.joints),
        parent=tuple(range(-1, n - 1)),
        R_parent_joint=R_parent_joint,
        p_parent_joint=p_parent_joint,
        axis=np.tile([0.0, 0.0, 1.0], (n, 1)),
        joint_offset=[j.offset for j in table.joints],
        mass=[j.mass for j in table.joints],
        com=com,
        inertia_com=inertia_com,
        T_body_link=T_body_link,
        motor_inertia=[j.motor_inertia for j in table.joints],
        gear_ratio=[j.gear_ratio for j in table.joints],
        viscous=[j.viscous for j in table.joints],
        coulomb=coulomb,
        limits=limits,
        gravity=table.gravity,
        base=table.base,
        poses=dict(table.poses),
        source=table.source,
        path=table.path,
        description=table,
        lint=tuple(lint),
        frames={"base": (-1, np.eye(4)), **{f"link{i + 1}": (i, T_body_link[i]) for i in range(n)}},
    )

