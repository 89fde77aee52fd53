"""The Robot: an immutable record of arrays describing a fixed-base kinematic tree.

Conventions (the same for DH tables and URDF files):

- Bodies are numbered 0..n-1 in topological order; ``parent[i] < i``, and
  ``parent[i] == -1`` means body i hangs from the base. Each body carries exactly
  one joint (revolute, continuous or prismatic), so joint i moves body i. A serial
  chain has ``parent[i] == i - 1``. For URDF the order is depth first from the root,
  children in the order their joints are declared.
- Each body has a *body frame*: its joint frame after the joint's motion. The joint
  frame of body i is placed in its parent's body frame (or in the base frame) by the
  constant rotation ``R_parent_joint[i]`` and position ``p_parent_joint[i]``; the
  joint rotates about, or slides along, the unit vector ``axis[i]`` of that frame
  by ``q[i] + joint_offset[i]``.
- Inertial parameters are in the body frame: ``mass[i]`` (kg), ``com[i]`` (m, the
  centre of mass) and ``inertia_com[i]`` (kg m^2, about the centre of mass).
- ``T_body_link[i]`` is the constant pose of the file's own link frame in the body
  frame: for standard DH the link frame i sits after ``Tx(a_i) Rx(alpha_i)``; for
  modified DH and URDF it is the identity.
- ``frames`` maps every named frame (DH link frames ``link1``..``linkN``; every URDF
  link, fused ones included) to ``(body, T_body_frame)``, body -1 being the base.
  End-effector wrenches are given in one of these frames, by default ``ee_frame``.
- Drives and friction as in Corke's toolbox, on the motor side: motor inertia Jm
  (kg m^2), gear ratio G, viscous friction B (N m s/rad), Coulomb friction
  ``coulomb[i] = (Tc+, Tc-)`` (N m).
- ``gravity`` is a world-frame vector (m/s^2); ``base`` is the 4x4 pose of the base
  frame in the world.
- ``base_type`` is ``"fixed"`` (the root link welded to the world at ``base``) or
  ``"floating"`` (the root link is a free body, Pinocchio's free flyer): then
  q = (x, y, z, qx, qy, qz, qw, joint positions), nq = 7 + n: the root frame's position
  in the world and its orientation, a unit quaternion, scalar last; v = (v, w, joint
  rates), nv = 6 + n: the root frame's linear and angular velocity expressed in the root
  frame, and accelerations their time derivatives; forces u = (f, tau, joint forces), the
  root's in the root frame. ``root_mass``, ``root_com`` and ``root_inertia_com`` are the
  root link's inertial parameters (with the links fused into it), root frame; they act
  only with a floating base.
"""

from __future__ import annotations

import dataclasses
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

REVOLUTE = "revolute"
CONTINUOUS = "continuous"   # a revolute joint without limits: one angle, as in URDF
PRISMATIC = "prismatic"
JOINT_TYPES = (REVOLUTE, CONTINUOUS, PRISMATIC)

DEFAULT_GRAVITY = (0.0, 0.0, -9.81)

FIXED = "fixed"
FLOATING = "floating"
BASE_TYPES = (FIXED, FLOATING)

# Orthonormality budget for user-given rotations (with_base): rounding of a matrix
# typed with ~16 digits; anything larger is a wrong matrix, not rounding.
ROTATION_TOL = 1e-9

_ARRAY_SHAPES = {
    "R_parent_joint": (3, 3),
    "p_parent_joint": (3,),
    "axis": (3,),
    "joint_offset": (),
    "mass": (),
    "com": (3,),
    "inertia_com": (3, 3),
    "T_body_link": (4, 4),
    "motor_inertia": (),
    "gear_ratio": (),
    "viscous": (),
    "coulomb": (2,),
    "limits": (2,),
}


def _frozen(a, shape=None) -> np.ndarray:
    arr = np.array(a, dtype=float)
    if shape is not None and arr.size == 0 and 0 in shape:     # no joints (a single free body): empty lists
        arr = arr.reshape(shape)
    if shape is not None and arr.shape != shape:
        raise ValueError(f"expected shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


def check_rigid_transform(T, what: str = "T") -> np.ndarray:
    """Return T as a read-only 4x4 float array, or raise ValueError if it is not a
    rigid transform (orthonormal rotation with det +1, last row (0, 0, 0, 1))."""
    arr = np.asarray(T, dtype=float)
    if arr.shape != (4, 4):
        raise ValueError(f"{what} must be a 4x4 homogeneous transform, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite, got {arr.tolist()}")
    R = arr[:3, :3]
    if (np.abs(R.T @ R - np.eye(3)).max() > ROTATION_TOL
            or np.linalg.det(R) < 0
            or np.abs(arr[3] - (0, 0, 0, 1)).max() > 0):
        raise ValueError(f"{what} is not a rigid transform (rotation not orthonormal "
                         f"with det +1, or last row not (0, 0, 0, 1)): {arr.tolist()}")
    return _frozen(arr)


@dataclasses.dataclass(frozen=True, eq=False)
class Robot:
    """A fixed-base robot: n bodies, one joint each, in topological order.

    Built by a loader (``nedyn.load``) and never modified; ``with_base``,
    ``without_friction`` and ``rigid_body`` return new Robots. See the module
    docstring for the frames and units of every field.
    """

    name: str
    joint_names: tuple
    joint_types: tuple
    parent: tuple
    R_parent_joint: np.ndarray
    p_parent_joint: np.ndarray
    axis: np.ndarray
    joint_offset: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia_com: np.ndarray
    T_body_link: np.ndarray
    motor_inertia: np.ndarray
    gear_ratio: np.ndarray
    viscous: np.ndarray
    coulomb: np.ndarray
    limits: np.ndarray
    gravity: np.ndarray = DEFAULT_GRAVITY
    base: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(4))
    poses: Mapping[str, np.ndarray] = dataclasses.field(default_factory=dict)
    source: str = ""
    path: str | None = None
    description: Any = None  # the parsed file description (e.g. a DHTable), as read
    lint: tuple = ()         # warnings about the model that do not stop loading
    frames: Mapping[str, tuple] = dataclasses.field(default_factory=dict)
    ee_frame: str = ""       # default frame of an end-effector wrench
    mimic: Mapping[str, tuple] = dataclasses.field(default_factory=dict)  # joint -> (leader, multiplier, offset)
    base_type: str = FIXED   # or FLOATING: the root link is a free body (module docstring)
    root_mass: float = 0.0                                                   # kg
    root_com: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))       # m, root frame
    root_inertia_com: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((3, 3)))  # kg m^2
    root_poses: Mapping[str, np.ndarray] = dataclasses.field(default_factory=dict)   # pose -> a free root's (7,)
    srdf_poses: tuple = ()   # the names of the poses read from the robot's SRDF (nedyn.srdf)

    def __post_init__(self):
        n = len(self.joint_names)
        if n == 0 and self.base_type != FLOATING:      # a floating one is a single free body (a quadrotor)
            raise ValueError(f"robot {self.name!r} has no joints")
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen)
        set_("joint_names", tuple(str(s) for s in self.joint_names))
        set_("joint_types", tuple(self.joint_types))
        set_("parent", tuple(int(p) for p in self.parent))
        if len(set(self.joint_names)) != n:
            raise ValueError(f"robot {self.name!r}: joint names are not unique: {self.joint_names}")
        if len(self.joint_types) != n or len(self.parent) != n:
            raise ValueError(f"robot {self.name!r}: joint_types and parent must have {n} entries")
        for i, (t, p) in enumerate(zip(self.joint_types, self.parent)):
            if t not in JOINT_TYPES:
                raise ValueError(f"robot {self.name!r}: joint {i}: unknown type {t!r}")
            if not -1 <= p < i:
                raise ValueError(f"robot {self.name!r}: joint {i}: parent {p} is not in -1..{i - 1}")
        for key, shape in _ARRAY_SHAPES.items():
            set_(key, _frozen(getattr(self, key), (n,) + shape))
        axis_norm = np.linalg.norm(self.axis, axis=1)
        if np.abs(axis_norm - 1).max(initial=0.0) > 1e-12:
            raise ValueError(f"robot {self.name!r}: joint axes must be unit vectors, norms {axis_norm}")
        set_("gravity", _frozen(self.gravity, (3,)))
        set_("base", check_rigid_transform(self.base, "base"))
        set_("lint", tuple(str(m) for m in self.lint))
        frames = dict(self.frames) or {f"link{i + 1}": (i, self.T_body_link[i]) for i in range(n)}
        set_("frames", MappingProxyType({str(k): (int(b), _frozen(T, (4, 4))) for k, (b, T) in frames.items()}))
        for name, (b, _) in self.frames.items():
            if not -1 <= b < n:
                raise ValueError(f"robot {self.name!r}: frame {name!r} on body {b}, not in -1..{n - 1}")
        ee = self.ee_frame or next(k for k, (b, _) in self.frames.items() if b == n - 1)
        if ee not in self.frames:
            raise ValueError(f"robot {self.name!r}: ee_frame {ee!r} is not a frame")
        set_("ee_frame", ee)
        set_("mimic", MappingProxyType({str(k): (str(a), float(m), float(o)) for k, (a, m, o) in self.mimic.items()}))
        set_("poses", MappingProxyType({str(k): _frozen(v, (n,)) for k, v in self.poses.items()}))
        set_("root_poses", MappingProxyType({str(k): _frozen(v, (7,)) for k, v in self.root_poses.items()}))
        set_("srdf_poses", tuple(str(k) for k in self.srdf_poses))
        if self.base_type not in BASE_TYPES:
            raise ValueError(f"robot {self.name!r}: base_type must be one of {BASE_TYPES}, got {self.base_type!r}")
        set_("root_mass", float(self.root_mass))
        set_("root_com", _frozen(self.root_com, (3,)))
        set_("root_inertia_com", _frozen(self.root_inertia_com, (3, 3)))
        if not (np.isfinite(self.root_mass) and self.root_mass >= 0):
            raise ValueError(f"robot {self.name!r}: root_mass must be finite and >= 0, got {self.root_mass!r}")
        if self.base_type == FLOATING and np.abs(self.base - np.eye(4)).max() > 0:
            raise ValueError(f"robot {self.name!r}: a floating base has its pose in q, not a base pose")

    # -- derived properties -------------------------------------------------

    @property
    def n(self) -> int:
        """Number of joints (= bodies)."""
        return len(self.joint_names)

    @property
    def floating(self) -> bool:
        """True if the root link is a free body (``base_type == "floating"``)."""
        return self.base_type == FLOATING

    @property
    def nq(self) -> int:
        """Size of a configuration q: n, or 7 + n with a floating base."""
        return self.n + 7 if self.floating else self.n

    @property
    def nv(self) -> int:
        """Size of a velocity, acceleration or force: n, or 6 + n with a floating base."""
        return self.n + 6 if self.floating else self.n

    @property
    def dof_names(self) -> tuple:
        """A name per degree of freedom (velocity, acceleration or force coordinate), nv of
        them: a floating base's six ("base x" .. "base rz": along and about the root
        frame's axes), then the joints'."""
        base = ("base x", "base y", "base z", "base rx", "base ry", "base rz") if self.floating else ()
        return base + self.joint_names

    @property
    def is_prismatic(self) -> np.ndarray:
        """Boolean array, shape (n,): True for prismatic joints (De Luca's sigma)."""
        return np.array([t == PRISMATIC for t in self.joint_types], dtype=bool)     # bool for n = 0 too

    @property
    def base_link(self) -> str:
        """Name of the frame of the base (the URDF root link; 'base' for DH)."""
        return next((k for k, (b, _) in self.frames.items() if b == -1), "base")

    @property
    def gravity_base(self) -> np.ndarray:
        """Gravity expressed in the base frame, shape (3,), m/s^2."""
        return self.base[:3, :3].T @ self.gravity

    @property
    def reflected_motor_inertia(self) -> np.ndarray:
        """G^2 Jm per joint, shape (n,), kg m^2 (or kg for prismatic joints)."""
        return self.gear_ratio ** 2 * self.motor_inertia

    # -- variants -----------------------------------------------------------

    def with_base(self, T) -> "Robot":
        """The same robot mounted with base pose T (4x4, in the world).

        Replaces the base pose, as Corke's toolbox does when the base is attached. A
        floating robot has its base pose in q: ValueError.
        """
        if self.floating:
            raise ValueError(f"robot {self.name!r} has a floating base: its pose is part of q, not a base pose")
        return dataclasses.replace(self, base=check_rigid_transform(T, "base pose T"))

    def with_base_type(self, base_type: str) -> "Robot":
        """The same robot with a fixed (``"fixed"``) or free (``"floating"``) root link.
        A floating robot's base pose is the identity (the pose is in q)."""
        if base_type not in BASE_TYPES:
            raise ValueError(f"base must be one of {', '.join(map(repr, BASE_TYPES))}, got {base_type!r}")
        if base_type == self.base_type:
            return self
        if base_type == FLOATING and np.abs(self.base - np.eye(4)).max() > 0:
            raise ValueError(f"robot {self.name!r} is mounted at a base pose; a floating base has its pose in q")
        return dataclasses.replace(self, base_type=base_type)

    def with_gravity(self, g) -> "Robot":
        """The same robot under the world-frame gravity vector g (3,), m/s^2."""
        g = np.asarray(g, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ValueError(f"gravity must be a finite 3-vector, got {g!r}")
        return dataclasses.replace(self, gravity=g)

    def with_payload(self, mass: float, com=(0.0, 0.0, 0.0), inertia=None, frame: str | None = None) -> "Robot":
        """The same robot carrying a rigid payload fixed to a named frame (default the end
        effector): mass (kg), com (m) and inertia about it (kg m^2, None: a point mass)
        in the frame's axes, combined with the body that carries the frame
        (``nedyn.payload.with_payload``)."""
        from .payload import with_payload

        return with_payload(self, mass, com, inertia, frame)

    def without_friction(self) -> "Robot":
        """The same robot without viscous and Coulomb friction (motor inertia kept)."""
        return dataclasses.replace(self, viscous=np.zeros(self.n), coulomb=np.zeros((self.n, 2)))

    def rigid_body(self) -> "Robot":
        """The plain rigid-body model: no friction and no motor inertia."""
        return dataclasses.replace(self.without_friction(), motor_inertia=np.zeros(self.n))

    @property
    def joint_summary(self) -> str:
        """Counts of revolute, prismatic and continuous joints: '6R', '26R 2P 1C'."""
        counts = [(self.joint_types.count(t), letter)
                  for t, letter in ((REVOLUTE, "R"), (PRISMATIC, "P"), (CONTINUOUS, "C"))]
        return " ".join(f"{k}{letter}" for k, letter in counts if k)

    @property
    def is_chain(self) -> bool:
        """True for a serial chain (parent(i) = i - 1), False for a branching tree."""
        return self.parent == tuple(range(-1, self.n - 1))

    def __repr__(self) -> str:
        floating = ", floating base" if self.floating else ""
        shape = ("chain" if self.is_chain else "tree") if self.n else "no joints"
        return f"Robot({self.name!r}, {self.joint_summary + ', ' if self.n else ''}{shape}{floating})"
