"""Builder of a Robot from a URDF description: the kinematic tree, fixed joints fused.

- The root is the one link that is no joint's child; the robot's base is fixed to it,
  or, with base "floating", it is a free body (``Robot.base_type``).
- Bodies are the movable joints (revolute, continuous, prismatic) in depth-first order
  from the root, children in the order their joints are declared (the order MuJoCo
  and PyBullet use). Each body frame is its joint's child link frame.
- A fixed joint fuses its child link into the parent's body (chains of fixed joints
  too); links fused into a fixed root are attached to the world and carry no dynamics
  (their inertial parameters are kept, as the root's, for a floating base).
- A link without <inertial> has zero mass. <dynamics damping friction> become viscous
  and Coulomb friction with gear ratio 1. <mimic> joints stay independent joints and
  are recorded in ``Robot.mimic`` (a mimic of a missing joint gets a lint warning).
- Refused with ModelError: floating and planar joints, unknown joint types, missing
  parent or child links, a link with two parents, cycles, several roots, negative
  masses, zero axes, robots without a movable joint (the reader has already refused
  malformed and non-finite numbers).
- Loaded with a lint warning: inertias that break the triangle inequality or are
  indefinite (as Pinocchio loads them), a mass of 0 with a non-zero inertia, non-unit
  axes (normalised), moving links without <inertial>, revolute or prismatic joints
  without limits; and what the reader warned about (``URDFDescription.lint``).
"""

from __future__ import annotations

import numpy as np

from .errors import ModelError
from .inertia_tensor import combine, inertia_problem, rotate_inertia, triangle_inequality_problem
from .robot import BASE_TYPES, CONTINUOUS, FIXED, FLOATING, PRISMATIC, REVOLUTE, Robot
from .urdf import URDFDescription

MOVABLE = {"revolute": REVOLUTE, "continuous": CONTINUOUS, "prismatic": PRISMATIC}
REFUSED = {"floating": "a floating joint (nedyn models fixed-base trees only)",
           "planar": "a planar joint (not supported)"}
AXIS_UNIT_TOL = 1e-9   # a typed axis of ~10 digits is unit to this; more is a user error


class _Tree:
    """Topology of the links: parent joint of each link, child joints in file order."""

    def __init__(self, desc: URDFDescription):
        self.desc = desc
        self.links = {link.name: link for link in desc.links}
        self.parent_joint, self.children = {}, {name: [] for name in self.links}
        for j in desc.joints:
            for role, link in (("parent", j.parent), ("child", j.child)):
                if link not in self.links:
                    raise ModelError(f"{desc.where('joint', j.name)}: {role} link {link!r} does not exist")
            if j.child in self.parent_joint:
                raise ModelError(f"{desc.where('joint', j.name)}: link {j.child!r} is already the child "
                                 f"of joint {self.parent_joint[j.child].name!r} (a link has one parent)")
            self.parent_joint[j.child] = j
            self.children[j.parent].append(j)
        roots = [name for name in self.links if name not in self.parent_joint]
        if not self.links:
            raise ModelError(f"{desc.path}: robot {desc.name!r} has no <link>")
        if not roots:
            raise ModelError(f"{desc.path}: no root link: every link is a child, the joints form a cycle")
        if len(roots) > 1:
            raise ModelError(f"{desc.path}: {len(roots)} root links ({', '.join(map(repr, roots))}): "
                             "every link but one must be the child of a joint")
        self.root = roots[0]
        reached = self._depth_first_links()
        unreached = [name for name in self.links if name not in reached]
        if unreached:
            raise ModelError(f"{desc.path}: links {unreached} are not reachable from the root "
                             f"{self.root!r}: their joints form a cycle")

    def _depth_first_links(self) -> set:
        seen, stack = set(), [self.root]
        while stack:
            name = stack.pop()
            seen.add(name)
            stack.extend(j.child for j in reversed(self.children[name]))
        return seen


def _origin(T) -> np.ndarray:
    return np.eye(4) if T is None else np.asarray(T, dtype=float)


def _link_inertial(desc: URDFDescription, link, lint: list | None) -> tuple | None:
    """(mass, com, inertia about com) in the link frame, or None without <inertial>.
    Inertias that are not those of a real body are reported into lint (if given)."""
    if link.inertial is None:
        return None
    where = desc.where("link", link.name)
    mass = float(link.inertial.mass)
    if mass < 0:
        raise ModelError(f"{where}: <mass value> must be >= 0, got {mass:g}")
    I = np.asarray(link.inertial.inertia, dtype=float)
    T = _origin(link.inertial.origin)
    for problem in (inertia_problem(I), triangle_inequality_problem(I)) if lint is not None else ():
        if problem:
            lint.append(f"link {link.name!r}: inertia {problem}; loaded as written")
            break
    if lint is not None and mass == 0 and np.any(I != 0):
        lint.append(f"link {link.name!r}: mass 0 with a non-zero inertia, physically meaningless (MuJoCo drops "
                    "it); loaded as written")
    return mass, T[:3, 3], rotate_inertia(T[:3, :3], I)


def _joint_parameters(desc: URDFDescription, j, lint: list) -> dict:
    where = desc.where("joint", j.name)
    axis = np.asarray(j.axis, dtype=float)
    norm = float(np.linalg.norm(axis))
    if norm == 0:
        raise ModelError(f"{where}: <axis xyz> is the zero vector")
    if abs(norm - 1) > AXIS_UNIT_TOL:
        lint.append(f"joint {j.name!r}: axis {axis.tolist()} has norm {norm:.9g}; normalised")
    damping = friction = 0.0
    if j.dynamics is not None:
        damping = float(j.dynamics.damping or 0.0)
        friction = float(j.dynamics.friction or 0.0)
        if damping < 0 or friction < 0:
            raise ModelError(f"{where}: <dynamics> damping and friction must be >= 0, "
                             f"got {damping:g} and {friction:g}")
    limits = (-np.inf, np.inf)
    if j.type != "continuous":
        if j.limit is None or j.limit.lower is None or j.limit.upper is None:
            lint.append(f"joint {j.name!r}: {j.type} joint without <limit lower upper>; unbounded")
        else:
            limits = (float(j.limit.lower), float(j.limit.upper))
            if limits[0] > limits[1]:
                raise ModelError(f"{where}: <limit> lower {limits[0]:g} > upper {limits[1]:g}")
    return {"axis": axis / norm, "viscous": damping, "coulomb": (friction, -friction) if friction else (0.0, 0.0), "limits": limits}


def robot_from_urdf(desc: URDFDescription, source: str = "", base: str = FIXED) -> Robot:
    """Build the Robot of a URDF description (see the module docstring); base "floating"
    makes the root link a free body, whose inertial parameters (and those of the links
    fused into it) then carry dynamics, and are linted like a moving link's."""
    if base not in BASE_TYPES:
        raise ValueError(f"base must be one of {', '.join(map(repr, BASE_TYPES))}, got {base!r}")
    tree = _Tree(desc)
    lint: list = list(desc.lint)
    bodies: list = []          # per body: its joint, parent body, placement and inertial parts
    frames: dict = {}
    no_inertial: list = []     # moving links without <inertial>
    root_parts: list = []      # the inertial parts of the root link and the links fused into it
    # depth first from the root, children in declaration order: each entry is a link,
    # the joint that reaches it (None for the root), the body of that joint's parent
    # link, and the pose of the joint frame in that body's frame
    stack = [(tree.root, None, -1, np.eye(4))]
    while stack:
        link_name, joint, parent_body, T_parent_joint = stack.pop()
        if joint is None or joint.type == "fixed":
            body, T_body_link = parent_body, T_parent_joint
        else:
            body, T_body_link = len(bodies), np.eye(4)
            bodies.append({"joint": joint, "parent": parent_body, "placement": T_parent_joint,
                           "parts": [], **_joint_parameters(desc, joint, lint)})
        frames[link_name] = (body, T_body_link)
        # links fused into a fixed base are checked for errors but carry no dynamics: no lint
        moving = body >= 0 or base == FLOATING
        inertial = _link_inertial(desc, tree.links[link_name], lint if moving else None)
        if moving and inertial is None:
            no_inertial.append(link_name)
        if inertial is not None:
            m, c, I = inertial
            R = T_body_link[:3, :3]
            part = (m, R @ c + T_body_link[:3, 3], rotate_inertia(R, I))
            (bodies[body]["parts"] if body >= 0 else root_parts).append(part)
        for j in reversed(tree.children[link_name]):
            where = desc.where("joint", j.name)
            if j.type in REFUSED:
                raise ModelError(f"{where}: {REFUSED[j.type]}")
            if j.type != "fixed" and j.type not in MOVABLE:
                raise ModelError(f"{where}: unknown joint type {j.type!r} "
                                 "(revolute, continuous, prismatic, fixed)")
            stack.append((j.child, j, body, T_body_link @ _origin(j.origin)))
    if not bodies and base != FLOATING:
        raise ModelError(f"{desc.path}: robot {desc.name!r} has no movable joint (with a floating base it "
                         "loads as a single free body)")
    if no_inertial:
        lint.append("moving links without <inertial>, loaded with zero mass (PyBullet gives each 1 kg, "
                    f"MuJoCo a mass from its collision geometry): {', '.join(no_inertial)}")
    root = combine(root_parts) if root_parts else (0.0, np.zeros(3), np.zeros((3, 3)))
    return _make_robot(desc, bodies, frames, lint, source, base, root)


def _make_robot(desc, bodies, frames, lint, source, base, root) -> Robot:
    names = [b["joint"].name for b in bodies]
    mimic = {}
    for b in bodies:
        m = b["joint"].mimic
        if m is not None:
            if m.joint not in names:
                lint.append(f"joint {b['joint'].name!r}: <mimic joint={m.joint!r}> names no movable "
                            "joint of this robot; loaded as an independent joint like every mimic joint")
            mimic[b["joint"].name] = (m.joint, m.multiplier, m.offset)
    inertials = [combine(b["parts"]) for b in bodies]
    n = len(bodies)
    return Robot(
        name=desc.name,
        joint_names=names,
        joint_types=[MOVABLE[b["joint"].type] for b in bodies],
        parent=[b["parent"] for b in bodies],
        R_parent_joint=[b["placement"][:3, :3] for b in bodies],
        p_parent_joint=[b["placement"][:3, 3] for b in bodies],
        axis=[b["axis"] for b in bodies],
        joint_offset=np.zeros(n),
        mass=[m for m, _, _ in inertials],
        com=[c for _, c, _ in inertials],
        inertia_com=[I for _, _, I in inertials],
        T_body_link=np.tile(np.eye(4), (n, 1, 1)),
        motor_inertia=np.zeros(n),
        gear_ratio=np.ones(n),
        viscous=[b["viscous"] for b in bodies],
        coulomb=[b["coulomb"] for b in bodies],
        limits=[b["limits"] for b in bodies],
        source=source or desc.file or desc.path,
        path=desc.file or desc.path,
        description=desc,
        lint=tuple(lint),
        frames=frames,
        ee_frame=bodies[-1]["joint"].child if bodies else next(iter(frames)),   # no joint: the root link
        mimic=mimic,
        base_type=base,
        root_mass=root[0],
        root_com=root[1],
        root_inertia_com=root[2],
    )
