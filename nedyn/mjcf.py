"""Reader of MJCF (MuJoCo's XML) through MuJoCo's own compiler (``pip install nedyn[mjcf]``).

nedyn parses no MJCF: ``mujoco.MjSpec`` reads the file and compiles it, so default
classes, inertias from geoms (``inertiafromgeom``), ``<include>``, frames given as
euler, axisangle, xyaxes or zaxis, ``angle="degree"`` and joint ranges are the
compiler's business; nedyn builds the Robot from the compiled ``MjModel``:

- Bodies in MuJoCo's order (depth first, as in the file). A body's pose in its parent is
  ``body_pos``, ``body_quat``; its inertia is ``body_mass`` at ``body_ipos`` with the
  principal moments ``body_inertia`` about the axes ``body_iquat``.
- A hinge or slide joint moves its body about (along) ``jnt_axis`` through the point
  ``jnt_pos``, both in the body frame, by q - qpos0 (``ref``): nedyn's joint frame is at
  ``jnt_pos`` with the body's axes, its ``joint_offset`` is -qpos0, and the MuJoCo body
  frame sits at -jnt_pos in nedyn's body frame (``T_body_link``, ``frames``).
- Several joints on one body act in their order, each about its own anchor in the frame
  the previous ones moved: each gets a nedyn body of its own, massless but the last, which
  carries the MuJoCo body's inertia (the same chain of transforms as ``mj_kinematics``).
- A body without joints is welded to its parent and fused into it (its inertia added);
  bodies welded to the world (the floor, mocap bodies, targets) carry no dynamics.
- A free joint on a body of the world is the floating base (``base_type`` "floating"):
  q = (its position, its orientation as a quaternion x, y, z, w; MuJoCo stores w first),
  velocities as nedyn's (the body twist in the body frame; MuJoCo's linear velocity is
  in the world frame). ``base="fixed"`` welds that body at its pose in the file instead.
- A hinge with a range (``limited``, or the compiler's ``autolimits``) is revolute,
  without one continuous; a slide is prismatic, its limits infinite without a range.
- ``armature`` is motor inertia with gear ratio 1 (M gains it on the diagonal, as
  in ``mj_fullM``); ``damping`` is viscous friction with gear ratio 1 (MuJoCo's passive
  force -damping qvel, which the actuator must add: u gains +damping qd). Gravity is
  ``opt.gravity`` (zero when the file disables gravity).
- Not modelled, each said in the lint with its values: joint stiffness (springs),
  ``frictionloss`` (MuJoCo's dry friction is a constraint, not Coulomb's law),
  ``gravcomp``, fluid forces (``<option density viscosity>``), tendons with stiffness,
  damping or armature, and equality constraints.
- Refused with ModelError, naming the joint or body: ball joints (nedyn has no spherical
  joint), a free joint not on a body of the world, several free joints, a free joint
  beside other moving bodies of the world, and models without a joint. An MJCF that
  MuJoCo's compiler rejects is refused with its message in one line.

Unnamed joints and bodies are called ``joint<id>`` and ``body<id>`` (MuJoCo's ids).
Sites are frames too (``frames``), on the body that carries them.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from .errors import ModelError
from .floating import rotation
from .inertia_tensor import combine, rotate_inertia
from .robot import CONTINUOUS, FIXED, FLOATING, PRISMATIC, REVOLUTE, Robot

# MuJoCo's joint types (mjtJoint)
_FREE, _BALL, _SLIDE = 0, 1, 2          # and 3, a hinge


@dataclasses.dataclass(frozen=True)
class MJCFDescription:
    """What nedyn read of an MJCF file, for the engines that read it themselves: which
    MuJoCo joint each nedyn joint is, and the free joint (and whether it was welded)."""

    path: str
    joint_ids: tuple            # MuJoCo joint id of each nedyn joint
    joint_bodies: tuple         # the MuJoCo body of each nedyn joint (several joints may share one)
    free_joint: str | None      # the name of the file's free joint, if it has one
    free_welded: bool           # True when base="fixed" welded the free joint's body
    #: frame name -> (MuJoCo body id, the frame's pose in that body's frame): where MuJoCo has it
    frames_in_bodies: dict = dataclasses.field(default_factory=dict)


def _mujoco():
    try:
        import mujoco
    except ImportError:
        raise ModelError("reading MJCF needs MuJoCo's compiler: pip install 'nedyn[mjcf]' (the mujoco "
                         "package)") from None
    return mujoco


def read_spec(path: str):
    """MuJoCo's MjSpec of the file (its includes and default classes resolved), or
    ModelError with the parser's message in one line."""
    mujoco = _mujoco()
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as e:
        raise ModelError(f"{path}: MuJoCo's compiler rejects it: {_one_line(str(e))}") from None


def compile_spec(spec, path: str):
    """(MjModel, the compiler's warnings as lint) of a spec, or ModelError with the
    compiler's message in one line."""
    mujoco = _mujoco()
    told: list = []
    mujoco.set_mju_user_warning(told.append)      # not to a MUJOCO_LOG.TXT in the working directory
    try:
        with warnings.catch_warnings(record=True) as caught:   # the compiler's warnings, for the lint
            warnings.simplefilter("always")
            model = spec.compile()
    except ValueError as e:
        raise ModelError(f"{path}: MuJoCo's compiler rejects it: {_one_line(str(e))}") from None
    finally:
        mujoco.set_mju_user_warning(None)
    said = [_one_line(str(w.message)) for w in caught] + [_one_line(t) for t in told]
    return model, [f"MuJoCo's compiler warns: {text}" for text in dict.fromkeys(said)]


def _one_line(text: str) -> str:
    return "; ".join(line.strip() for line in text.splitlines() if line.strip())


def _pose(pos, quat) -> np.ndarray:
    """The 4x4 transform of a MuJoCo position and unit quaternion (w, x, y, z; nedyn's
    quaternions are scalar last)."""
    w, x, y, z = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rotation(np.array([x, y, z, w])), pos
    return T


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _body_inertia(model, b: int) -> tuple:
    """(mass, com, inertia about the com) of MuJoCo body b, in its body frame."""
    R = _pose(np.zeros(3), model.body_iquat[b])[:3, :3]
    return float(model.body_mass[b]), np.array(model.body_ipos[b]), rotate_inertia(R, np.diag(model.body_inertia[b]))


def read_mjcf(path, source: str = "", base: str | None = None) -> Robot:
    """The Robot of an MJCF file (the module docstring says how it is read). base: None
    (as the file says: floating if it has a free joint), "fixed" (a free joint's body
    welded at its pose in the file) or "floating" (the file must have a free joint)."""
    return robot_from_spec(read_spec(str(path)), str(path), source, base)


def robot_from_spec(spec, path: str, source: str = "", base: str | None = None) -> Robot:
    """The Robot of an MjSpec read from the file path (``read_mjcf``; the harness edits
    specs to test what an engine's reading of the file changes)."""
    mujoco = _mujoco()
    model, warned = compile_spec(spec, path)
    names = _Names(mujoco, model)
    free_joint = _free_joint(model, path, names, base)
    floating = free_joint is not None and base != FIXED
    tree = _Tree(model, names, int(model.jnt_bodyid[free_joint]) if free_joint is not None else None, floating)
    if not tree.bodies and not floating:
        raise ModelError(f"{path}: model {spec.modelname or '(unnamed)'!r} has no hinge or slide joint")
    lint = warned + _unmodelled(mujoco, model, names, [b["joint"] for b in tree.bodies])
    if free_joint is not None and not floating:
        lint.insert(0, f"free joint {names.joint(free_joint)!r} welded: body {names.body(tree.free_body)!r} fixed at "
                       "its pose in the file (base 'fixed')")
    bodies, n = tree.bodies, len(tree.bodies)
    inertials = [combine(b["parts"]) for b in bodies]
    root = combine(tree.root_parts) if tree.root_parts else (0.0, np.zeros(3), np.zeros((3, 3)))
    gravity = np.zeros(3) if model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY else model.opt.gravity
    description = MJCFDescription(
        path=path, joint_ids=tuple(b["joint"] for b in bodies),
        joint_bodies=tuple(names.body(int(model.jnt_bodyid[b["joint"]])) for b in bodies),
        free_joint=names.joint(free_joint) if free_joint is not None else None,
        free_welded=free_joint is not None and not floating, frames_in_bodies=tree.in_bodies)
    return Robot(
        name=spec.modelname or path.rsplit("/", 1)[-1].rsplit(".", 1)[0],
        joint_names=[b["name"] for b in bodies],
        joint_types=[b["type"] for b in bodies],
        parent=[b["parent"] for b in bodies],
        R_parent_joint=[b["placement"][:3, :3] for b in bodies] or np.zeros((0, 3, 3)),
        p_parent_joint=[b["placement"][:3, 3] for b in bodies] or np.zeros((0, 3)),
        axis=[b["axis"] for b in bodies] or np.zeros((0, 3)),
        joint_offset=[b["offset"] for b in bodies],
        mass=[m for m, _, _ in inertials],
        com=[c for _, c, _ in inertials] or np.zeros((0, 3)),
        inertia_com=[I for _, _, I in inertials] or np.zeros((0, 3, 3)),
        T_body_link=tree.body_links(),
        motor_inertia=[b["armature"] for b in bodies],
        gear_ratio=np.ones(n),
        viscous=[b["damping"] for b in bodies],
        coulomb=np.zeros((n, 2)),
        limits=[b["limits"] for b in bodies] or np.zeros((0, 2)),
        gravity=np.array(gravity, dtype=float),
        base=tree.base_pose,
        source=source or path,
        path=path,
        description=description,
        lint=tuple(lint),
        frames=tree.frames,
        ee_frame=_end_effector(bodies, tree.frames, tree.body_frames),
        base_type=FLOATING if floating else FIXED,
        root_mass=root[0],
        root_com=root[1],
        root_inertia_com=root[2],
    )


class _Names:
    """The names of a compiled model's joints, bodies, sites and tendons; an unnamed one is
    ``joint<id>``, ``body<id>``, ... (MuJoCo's ids)."""

    def __init__(self, mujoco, model):
        self.mujoco, self.model = mujoco, model

    def _of(self, kind, index: int, fallback: str) -> str:
        return self.mujoco.mj_id2name(self.model, kind, index) or f"{fallback}{index}"

    def joint(self, j: int) -> str:
        return self._of(self.mujoco.mjtObj.mjOBJ_JOINT, j, "joint")

    def body(self, b: int) -> str:
        return self._of(self.mujoco.mjtObj.mjOBJ_BODY, b, "body")

    def site(self, k: int) -> str:
        return self._of(self.mujoco.mjtObj.mjOBJ_SITE, k, "site")

    def tendon(self, t: int) -> str:
        return self._of(self.mujoco.mjtObj.mjOBJ_TENDON, t, "tendon")


def _free_joint(model, path: str, names: _Names, base: str | None) -> int | None:
    """The file's free joint (None), after the refusals: ball joints, several free joints,
    a free joint beside other moving bodies of the world, base "floating" without one."""
    types = [int(t) for t in model.jnt_type]
    for j, t in enumerate(types):
        if t == _BALL:
            raise ModelError(f"{path}: joint {names.joint(j)!r} of body {names.body(model.jnt_bodyid[j])!r} is a ball "
                             "joint (nedyn has no spherical joint)")
    free = [j for j, t in enumerate(types) if t == _FREE]
    if len(free) > 1:
        raise ModelError(f"{path}: {len(free)} free joints ({', '.join(repr(names.joint(j)) for j in free)}): nedyn's "
                         "floating base is one free root body")
    if not free:
        if base == FLOATING:
            raise ModelError(f"{path}: base 'floating' asks for the file's free joint, and it has none (add "
                             "<freejoint/> to the root body)")
        return None
    j, fb = free[0], int(model.jnt_bodyid[free[0]])
    if model.body_parentid[fb] != 0 or model.body_jntnum[fb] != 1:     # MuJoCo's compiler refuses both, too
        raise ModelError(f"{path}: free joint {names.joint(j)!r} of body {names.body(fb)!r}: nedyn's floating base is "
                         "a body of the world with the free joint as its only joint")
    others = [b for b in range(1, model.nbody)
              if model.body_parentid[b] == 0 and b != fb and model.body_dofnum[_subtree(model, b)].sum() > 0]
    if others:
        raise ModelError(f"{path}: free joint {names.joint(j)!r} of body {names.body(fb)!r} beside other moving "
                         f"bodies of the world ({', '.join(repr(names.body(b)) for b in others)}): nedyn's floating "
                         "base is the one root of the tree")
    return j


class _Tree:
    """nedyn's bodies of a compiled model, walked in MuJoCo's body order (module docstring):

    - ``bodies``: per nedyn body, its MuJoCo joint, name, type, parent, placement, axis,
      offset, limits, armature, damping and inertial parts (its body frame);
    - ``frames``: every MuJoCo body and site as a nedyn frame (the base's first), and
      ``in_bodies`` the same frames as MuJoCo has them: (MuJoCo body id, pose in its frame);
    - ``root_parts``: the inertial parts of a floating root; ``base_pose``: a welded free
      body's pose in the world (else the identity)."""

    def __init__(self, model, names: _Names, free_body: int | None, floating: bool):
        self.model, self.names, self.free_body, self.floating = model, names, free_body, floating
        welded = free_body is not None and not floating
        self.base_pose = _pose(model.body_pos[free_body], model.body_quat[free_body]) if welded else np.eye(4)
        self.bodies, self.root_parts, self.frames, self.body_frames, self.in_bodies = [], [], {}, [], {}
        #: MuJoCo body -> (nedyn body, the pose of the MuJoCo body's frame in that body's frame)
        self.carrier = {0: (-1, np.linalg.inv(self.base_pose))}
        for b in range(1, model.nbody):
            self._body(b)
        self._sites()
        base = free_body if free_body is not None else 0        # the base frame first: Robot.base_link
        name = names.body(base)
        self.frames = {name: self.frames.pop(name, self.carrier[base]), **self.frames}

    def _welded_to_root(self, b: int) -> bool:
        return self.floating and _welded_to(self.model, b, self.free_body)

    def _body(self, b: int) -> None:
        model = self.model
        parent_body, T = self.carrier[int(model.body_parentid[b])]
        T = np.eye(4) if b == self.free_body else T @ _pose(model.body_pos[b], model.body_quat[b])
        anchor = None
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            if model.jnt_type[j] == _FREE:
                continue
            if anchor is not None:              # the next joint acts in the frame the previous one moved
                parent_body, T = len(self.bodies) - 1, _translation(-anchor)
            anchor = np.array(model.jnt_pos[j])
            self.bodies.append(self._joint(j, parent_body, T @ _translation(anchor)))
        self.carrier[b] = (len(self.bodies) - 1, _translation(-anchor)) if anchor is not None else (parent_body, T)
        k, T_k = self.carrier[b]
        if k >= 0 or not self.floating or self._welded_to_root(b):     # a floating robot's frames are its own
            self.frames[self.names.body(b)] = (k, T_k)
            self.body_frames.append((self.names.body(b), b))
            self.in_bodies[self.names.body(b)] = (b, np.eye(4))
        mass, com, inertia = _body_inertia(model, b)
        R = T_k[:3, :3]
        part = (mass, R @ com + T_k[:3, 3], rotate_inertia(R, inertia))
        if k >= 0:
            self.bodies[k]["parts"].append(part)
        elif self._welded_to_root(b):
            self.root_parts.append(part)

    def _joint(self, j: int, parent: int, placement: np.ndarray) -> dict:
        model = self.model
        limited, dof = bool(model.jnt_limited[j]), int(model.jnt_dofadr[j])
        kind = PRISMATIC if model.jnt_type[j] == _SLIDE else (REVOLUTE if limited else CONTINUOUS)
        return {"joint": j, "name": self.names.joint(j), "parent": parent, "placement": placement, "type": kind,
                "axis": np.array(model.jnt_axis[j]), "offset": -float(model.qpos0[model.jnt_qposadr[j]]),
                "limits": tuple(model.jnt_range[j]) if limited else (-np.inf, np.inf),
                "armature": float(model.dof_armature[dof]), "damping": float(model.dof_damping[dof]), "parts": []}

    def _sites(self) -> None:
        model = self.model
        for k in range(model.nsite):
            b = int(model.site_bodyid[k])
            body, T_body = self.carrier[b]
            name = self.names.site(k)
            if name not in self.frames and (body >= 0 or not self.floating or self._welded_to_root(b)):
                T_site = _pose(model.site_pos[k], model.site_quat[k])
                self.frames[name] = (body, T_body @ T_site)
                self.in_bodies[name] = (b, T_site)

    def body_links(self) -> np.ndarray:
        """T_body_link (n, 4, 4): the MuJoCo body's frame in the nedyn body of its last joint."""
        out = np.tile(np.eye(4), (len(self.bodies), 1, 1))
        for name, b in self.body_frames:
            k, T_k = self.frames[name]
            if k >= 0 and self.bodies[k]["joint"] == self.model.body_jntadr[b] + self.model.body_jntnum[b] - 1:
                out[k] = T_k
        return out


def _end_effector(bodies: list, frames: dict, body_frames: list) -> str:
    """The end-effector frame: the MuJoCo body farthest from the base in joints (the first
    of those), carried by its last joint's body; a single free body: the root."""
    def depth(k):
        return 0 if k < 0 else 1 + depth(bodies[k]["parent"])

    return max(body_frames, key=lambda item: depth(frames[item[0]][0]))[0]


def _welded_to(model, b: int, free_body: int) -> bool:
    """Whether MuJoCo body b is the free body or welded to it through bodies without joints."""
    while b > 0:
        if b == free_body:
            return True
        if model.body_jntnum[b] > 0:
            return False
        b = int(model.body_parentid[b])
    return False


def _subtree(model, root: int) -> np.ndarray:
    """The ids of the MuJoCo bodies of root's subtree, root included."""
    ids = [root]
    for b in range(root + 1, model.nbody):
        if model.body_parentid[b] in ids:
            ids.append(b)
    return np.array(ids, dtype=int)


def _unmodelled(mujoco, model, names: _Names, joints: list) -> list:
    """The lint of what the file has and nedyn does not model, with the values."""
    lint = []

    def listed(pairs):
        return ", ".join(f"{name} {value:g}" for name, value in pairs)

    dofs = {int(model.jnt_dofadr[j]): j for j in joints}
    for label, values, unit, why in (
            ("stiffness", [(names.joint(j), model.jnt_stiffness[j]) for j in joints], "N m/rad or N/m",
             "joint springs are not modelled: nedyn's u has no spring force"),
            ("frictionloss", [(names.joint(j), model.dof_frictionloss[d]) for d, j in dofs.items()], "N m or N",
             "MuJoCo's dry friction is a constraint, not Coulomb's law: not modelled")):
        nonzero = [(name, float(v)) for name, v in values if v != 0]
        if nonzero:
            lint.append(f"joint {label} ({unit}) {listed(nonzero)}: {why}")
    gravcomp = [(names.body(b), float(model.body_gravcomp[b])) for b in range(1, model.nbody) if model.body_gravcomp[b]]
    if gravcomp:
        lint.append(f"body gravcomp {listed(gravcomp)}: MuJoCo's gravity compensation is not modelled")
    for key, label in (("tendon_stiffness", "stiffness"), ("tendon_damping", "damping"),
                       ("tendon_armature", "armature")):
        values = getattr(model, key, None)
        nonzero = [(names.tendon(t), float(values[t])) for t in range(model.ntendon)
                   if values is not None and values[t] != 0]
        if nonzero:
            lint.append(f"tendon {label} {listed(nonzero)}: tendons are not modelled")
    if model.opt.density or model.opt.viscosity:
        lint.append(f"fluid density {model.opt.density:g} kg/m^3, viscosity {model.opt.viscosity:g} Pa s: MuJoCo's "
                    "fluid forces are not modelled")
    if model.neq:
        lint.append(f"{model.neq} equality constraint{'s' if model.neq > 1 else ''}: constraints are not modelled "
                    "(the joints stay independent)")
    return lint
