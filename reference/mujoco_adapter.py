"""MuJoCo (``pip install mujoco``) as a reference engine.

Traps handled (each with a test in tests/engines/test_engine_traps.py that fails without it):

- native: ``MjModel.from_xml_string`` of the URDF with <visual> and <collision>
  stripped: collision meshes would have to exist on disk (``package://`` is not
  resolved), and a link without <inertial> would get mass from its geometry. URDF
  import gives a fixed base and fuses static bodies, as nedyn does.
- ``mj_inverse`` returns M qacc + bias - passive - constraint: URDF damping
  (dof_damping), joint-limit forces outside the range, URDF friction (frictionloss)
  and mimic equality constraints all enter it. The adapter disables constraints,
  dampers and springs, so answers are the rigid-body terms plus armature, compared
  with ``robot.without_friction()``. It disables actuation too: ``mj_forward`` adds an
  MJCF's actuator forces to u, and a position servo pushes at ctrl = 0 (kp (0 - q); dm_control's
  fish: forward dynamics off by 7e-10 in backward error without it).
- native MJCF: ``MjModel.from_xml_path`` of the file as written, its own gravity; nedyn
  reads MJCF through MuJoCo's compiler, so the records say that this build shares nedyn's
  reading (``Instance.shared_reading``) and witnesses its algorithms only. Joints are
  mapped by MuJoCo's ids, frames by the body and pose nedyn found them on. Fluid forces
  (``<option density viscosity>``) are passive forces: MuJoCo 4.0.1 skips them with springs
  and dampers both disabled (``MujocoEngine(damping=True)`` would let them in).
- ``mj_inverse`` includes armature (``mj_rne`` does not): the canonical build sets
  ``dof_armature`` to the reflected motor inertia G^2 Jm.
- ``mj_forward`` overwrites qacc: inverse dynamics sets qacc and calls only
  ``mj_inverse``; forward dynamics puts u in qfrc_applied and reads qacc.
- ``qfrc_bias`` after ``mj_forward`` is c + g (g with qvel = 0); M comes from
  ``mj_fullM``. MuJoCo exposes no Coriolis matrix.
- The compiler rejects inertias that break the triangle inequality and moving bodies
  without mass or inertia; ``balanceinertia`` would change the dynamics, so such
  robots are Unsupported, with the link and the reason.
- Joints are mapped by name; gravity is set from the robot (base frame).
- URDF import fuses links on fixed joints (fusestatic) and adds a fused link's inertia
  only when its mass is at least mjMINVAL (1e-15): a massless link with inertia loses it.
  Native reads the file so; ``MujocoEngine(fusestatic=False)`` is the ablation that keeps
  such links as bodies (``massless_fused_links`` names them).

- A floating base is a free joint on the root link's body (added with ``MjSpec`` to the
  file's own model in native mode, and in the canonical build). Its coordinates are not
  nedyn's: qpos has the quaternion scalar first (w, x, y, z); qvel has the root origin's
  linear velocity in the **world** frame and the angular velocity in the body frame, so
  qacc's linear part is the world-frame acceleration R (dv/dt + w x v) of nedyn's body
  twist v; and qfrc's linear part is a world-frame force. The adapter converts every
  input and answer both ways (T = diag(R, 1, 1): v_mujoco = T v, u = T^T qfrc,
  M = T^T M_mujoco T). MuJoCo's C by Kawasaki's formula is Unsupported there.

- The end effector's Jacobian and Jdot qd: mj_jac, and mj_jacDot qvel + mj_jac qacc
  (qacc: nedyn's zero acceleration in MuJoCo's coordinates), at the frame's origin on its
  link's body; a link fused into its parent is placed on the parent at nedyn's offset.
  MuJoCo's world is the robot's base frame (gravity is set there): the answers are
  rotated into nedyn's world axes (without it planar2r was off by 1.0).

canonical: the model built with ``mujoco.MjSpec`` from the Robot: one body per
joint at the joint placement, a hinge or slide about the joint axis, explicit
inertial (mass, centre of mass, full inertia), armature; joint offsets added to q.

Canonical, where MuJoCo's compiler refuses the robot's inertias (not those of real bodies:
Corke's Puma 560 has two; moving bodies without mass): its dynamics take any symmetric
positive semi-definite tensor, so the model is compiled with unit placeholders and the
robot's mass, centre of mass and inertia (principal moments and axes) are then written
into the compiled model; the records say so (a derived witness). ``MujocoEngine(raw_inertia=True)``
always builds that way.

``MujocoEngine(damping=True)`` keeps MuJoCo's damper on, so that its inverse dynamics
checks nedyn's viscous friction too (URDF damping; G^2 B in the canonical build):
answers are then compared with the robot without Coulomb friction.
"""

from __future__ import annotations

import re

import numpy as np
from lxml import etree

from nedyn.inertia_tensor import INERTIA_RTOL

from .base import Ablation, Engine, Instance, Unsupported
from .urdf_text import body_names, file_format, robot_urdf_path, stripped, to_text, urdf_refusal

_REASONS = [
    ("A + B >= C", "inertia breaks the triangle inequality"),
    ("positive eigenvalues", "inertia is not positive definite"),
    ("mass and inertia of moving bodies", "a moving body without mass or inertia"),
]


def explain(error: Exception, source: str) -> Unsupported:
    """MuJoCo's compiler error as a sentence naming the link."""
    text = str(error)
    element = re.search(r"Element name '([^']*)'", text)
    reason = next((mine for theirs, mine in _REASONS if theirs in text), text.splitlines()[0])
    where = f" link {element.group(1)!r}" if element and element.group(1) else ""
    return Unsupported(f"MuJoCo rejects{where} of {source}: {reason}")


class MujocoEngine(Engine):
    name = "mujoco"
    package = "mujoco"
    preload = ("mujoco",)
    requires = ("mujoco",)
    quantities = frozenset({"inverse_dynamics", "gravity", "coriolis", "mass_matrix", "momentum",
                            "forward_dynamics", "coriolis_matrix", "jacobian", "frame_acceleration_bias",
                            "cartesian_inertia"})
    derived = {"coriolis_matrix": "Kawasaki's formula over the engine's bias forces (it exposes no Coriolis matrix)",
               "jacobian": "mj_jac at the end-effector frame's origin on its link's body (a link fused into its "
                           "parent: at nedyn's offset on the parent)",
               "frame_acceleration_bias": "mj_jacDot qvel + mj_jac qacc at the frame's origin, qacc nedyn's zero "
                                          "acceleration in MuJoCo's coordinates",
               "cartesian_inertia": "(J M^-1 J^T)^-1 from mj_jac at the frame's origin and mj_fullM, inverted by "
                                    "numpy (MuJoCo has no operational-space inertia)"}
    budget = 1e-12
    budget_reason = "double precision and the same recursive algorithms (RNE, CRB)"
    compared_with = "without_friction"

    def __init__(self, damping: bool = False, raw_inertia: bool = False, fusestatic: bool = True):
        self.damping, self.raw_inertia, self.fusestatic = damping, raw_inertia, fusestatic
        if damping:
            self.compared_with = "viscous_only"

    def ablations(self, robot, mode):
        out = []
        if mode == "native" and file_format(robot) == "urdf":
            dropped = massless_fused_links(stripped(robot_urdf_path(robot, "MuJoCo")))
            if dropped:
                names = ", ".join(repr(name) for name in dropped)
                out.append(Ablation(f"MuJoCo's fusing of fixed links (compiler fusestatic) drops the inertia of "
                                    f"massless link{'s' if len(dropped) > 1 else ''} {names} (mass below 1e-15, "
                                    "inertia not zero; agrees with fusestatic off)",
                                    {"fusestatic": False}, mode, None, "engine"))
        return out

    def refusal(self, robot, mode):
        reason = urdf_refusal(robot, "MuJoCo", reads=("urdf", "mjcf")) if mode == "native" else None
        if reason is None and mode == "native" and file_format(robot) == "mjcf" and robot.description.free_welded:
            reason = (f"nedyn welded the free joint {robot.description.free_joint!r} of {robot.name!r} (base "
                      "'fixed'), and MuJoCo's model of the file floats it: use the canonical mode")
        return reason if reason is not None else super().refusal(robot, mode)

    def _open(self, robot, mode):
        import mujoco

        # compiler warnings (ignored <mimic>, equal limits) go to the instance, not to a
        # MUJOCO_LOG.TXT in the working directory
        warnings: list = []
        mujoco.set_mju_user_warning(warnings.append)
        mjcf = mode == "native" and file_format(robot) == "mjcf"
        try:
            if mjcf:                           # the file as written, read by MuJoCo itself
                model, note = mujoco.MjModel.from_xml_path(str(robot.path)), None
            elif mode == "native":
                root = stripped(robot_urdf_path(robot, "MuJoCo"))
                if not self.fusestatic:        # the ablation: keep fixed links as bodies of their own
                    root.insert(0, etree.fromstring('<mujoco><compiler fusestatic="false"/></mujoco>'))
                if robot.floating:             # the file's model, its root link's body given a free joint
                    spec = mujoco.MjSpec.from_string(to_text(root))
                    spec.worldbody.first_body().add_freejoint(name=FREE_JOINT)
                    model = spec.compile()
                else:
                    model = mujoco.MjModel.from_xml_string(to_text(root))
                note = None
            else:
                model, note = _canonical_model(mujoco, robot, self.raw_inertia)
        except ValueError as e:
            raise explain(e, robot.name) from None
        finally:
            mujoco.set_mju_user_warning(None)
        if not mjcf:                           # URDF has no gravity; an MJCF's own is the file's
            model.opt.gravity[:] = robot.gravity_base
        off = (mujoco.mjtDisableBit.mjDSBL_CONSTRAINT | mujoco.mjtDisableBit.mjDSBL_SPRING
               | mujoco.mjtDisableBit.mjDSBL_ACTUATION)
        if not self.damping:
            off |= mujoco.mjtDisableBit.mjDSBL_DAMPER
        model.opt.disableflags |= int(off)
        instance = MujocoInstance(self, robot, mode, mujoco, model)
        instance.warnings, instance.note = warnings, note
        if mjcf:
            instance.shared_reading = SHARED_MJCF_READING
        return instance


def _canonical_model(mujoco, robot, raw_inertia: bool) -> tuple:
    """(compiled model, note): built from the Robot; where the compiler refuses its inertias
    (or raw_inertia), compiled with placeholders and the inertias written in, which the note says."""
    if not raw_inertia:
        try:
            return _canonical_spec(mujoco, robot).compile(), None
        except ValueError as e:
            refused = explain(e, robot.name)
    else:
        refused = None
    model = _canonical_spec(mujoco, robot, placeholder=True).compile()
    _write_inertias(mujoco, model, robot)
    why = f", since its compiler refuses them ({refused})" if refused else ""
    return model, f"the robot's inertias written into MuJoCo's compiled model{why}"


# MuJoCo adds a fused body's inertia only when its mass is at least mjMINVAL
MJMINVAL = 1e-15
FREE_JOINT = "nedyn_free_root"      # the free joint the adapter gives a floating robot's root body
SHARED_MJCF_READING = ("nedyn reads MJCF through MuJoCo's compiler: MuJoCo's native model of an MJCF file witnesses "
                       "nedyn's algorithms, not its reading of the file")


def massless_fused_links(root) -> tuple:
    """Links of a stripped URDF on fixed joints whose mass is below mjMINVAL but whose
    inertia is not zero: MuJoCo's fusestatic drops their inertia (engines.md)."""
    fixed_children = {j.find("child").get("link") for j in root.findall("joint") if j.get("type") == "fixed"}
    out = []
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if link.get("name") not in fixed_children or inertial is None:
            continue
        mass = float(inertial.find("mass").get("value"))
        inertia = inertial.find("inertia")
        if mass < MJMINVAL and any(float(inertia.get(k, "0")) != 0 for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")):
            out.append(link.get("name"))
    return tuple(out)


def _quat(R: np.ndarray) -> np.ndarray:
    import mujoco
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def _inertial_parts(robot) -> list:
    """(body name, what it is, mass, com, inertia about com) of every moving body of the
    canonical build: the bodies of the joints, and a floating robot's root first."""
    parts = [(name, f"the body of joint {robot.joint_names[i]!r}", robot.mass[i], robot.com[i], robot.inertia_com[i])
             for i, name in enumerate(body_names(robot))]
    if robot.floating:
        parts.insert(0, (_root_body(robot), f"the root link {robot.base_link!r}", robot.root_mass, robot.root_com,
                         robot.root_inertia_com))
    return parts


def _root_body(robot) -> str:
    """The canonical build's name of a floating robot's root body: its root link's, unless
    that is "world", MuJoCo's name of the world body (the UR arms' URDFs root there)."""
    return robot.base_link if robot.base_link != "world" else "nedyn_root"


def _write_inertias(mujoco, model, robot) -> None:
    """The robot's inertial parameters, written into a compiled model."""
    for name, what, mass, com, inertia in _inertial_parts(robot):
        k = model.body(name).id
        moments, axes = np.linalg.eigh(inertia)
        if moments.min() < -INERTIA_RTOL * max(float(np.abs(moments).max()), np.finfo(float).tiny):
            raise Unsupported(f"MuJoCo cannot hold the inertia of {what} of "
                              f"{robot.name}: a principal moment is negative ({moments.tolist()})")
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]
        model.body_mass[k] = mass
        model.body_ipos[k] = com
        model.body_inertia[k] = np.maximum(moments, 0.0)   # eigh may give -1e-20 for a zero moment
        model.body_iquat[k] = _quat(axes)
    mujoco.mj_setConst(model, mujoco.MjData(model))


def _explicit_inertial(body, mass, com, inertia, placeholder: bool) -> None:
    body.explicitinertial = True
    body.mass = 1.0 if placeholder else float(mass)
    body.ipos = com
    I = np.eye(3) if placeholder else inertia
    body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]


def _canonical_spec(mujoco, robot, placeholder: bool = False):
    spec = mujoco.MjSpec()
    spec.modelname = robot.name
    bodies, names = [], body_names(robot)
    base = spec.worldbody
    if robot.floating:                  # the root link, a free body
        base = spec.worldbody.add_body(name=_root_body(robot))
        _explicit_inertial(base, robot.root_mass, robot.root_com, robot.root_inertia_com, placeholder)
        base.add_freejoint(name=FREE_JOINT)
    for i, name in enumerate(robot.joint_names):
        parent = base if robot.parent[i] < 0 else bodies[robot.parent[i]]
        body = parent.add_body(name=names[i], pos=robot.p_parent_joint[i], quat=_quat(robot.R_parent_joint[i]))
        _explicit_inertial(body, robot.mass[i], robot.com[i], robot.inertia_com[i], placeholder)
        kind = mujoco.mjtJoint.mjJNT_SLIDE if robot.joint_types[i] == "prismatic" else mujoco.mjtJoint.mjJNT_HINGE
        body.add_joint(name=name, type=kind, axis=robot.axis[i], armature=float(robot.reflected_motor_inertia[i]),
                       damping=float(robot.gear_ratio[i] ** 2 * robot.viscous[i]))
        bodies.append(body)
    return spec


class MujocoInstance(Instance):
    def __init__(self, engine, robot, mode, mujoco, model):
        super().__init__(engine, robot, mode)
        self.mj, self.model, self.data = mujoco, model, mujoco.MjData(model)
        self._mjcf = mjcf = mode == "native" and file_format(robot) == "mjcf"
        try:                            # an MJCF's joints by MuJoCo's ids (its joints may have no names)
            joints = ([model.joint(j) for j in robot.description.joint_ids] if mjcf
                      else [model.joint(name) for name in robot.joint_names])
        except KeyError as e:
            raise Unsupported(f"MuJoCo's model of {robot.name!r} has no joint {e}") from None
        if model.nv != robot.nv:
            raise Unsupported(f"MuJoCo's model of {robot.name!r} has {model.nv} degrees of freedom, "
                              f"nedyn {robot.nv}")
        self._qpos = np.array([model.jnt_qposadr[j.id] for j in joints], dtype=int)
        self._dof = np.array([model.jnt_dofadr[j.id] for j in joints], dtype=int)
        self._offset = np.asarray(robot.joint_offset) if mode == "canonical" else np.zeros(robot.n)
        self._free = None               # a floating root: (qpos address, dof address) of its free joint
        if robot.floating:
            free = model.joint(robot.description.free_joint if mjcf else FREE_JOINT)
            self._free = (int(model.jnt_qposadr[free.id]), int(model.jnt_dofadr[free.id]))
            self._dof = np.concatenate([np.arange(self._free[1], self._free[1] + 6), self._dof])

    # -- a floating root's coordinates: nedyn's body twist, MuJoCo's world-frame linear velocity

    def _rotation(self, q):
        """The root's rotation R (3, 3) of nedyn's q, or None for a fixed base."""
        if self._free is None:
            return None
        from nedyn.floating import rotation
        return rotation(np.asarray(q, dtype=float)[3:7])

    @staticmethod
    def _to_mujoco(R, x):
        """A velocity or acceleration-like vector of nedyn's (the base's linear part in the
        root frame) with the linear part in the world frame (T x), or a force's T^-T."""
        x = np.array(x, dtype=float)
        if R is not None:
            x[:3] = R @ x[:3]
        return x

    @staticmethod
    def _to_nedyn(R, x):
        """MuJoCo's generalised force (linear part in the world) as nedyn's (T^T x), or a
        world-frame velocity's T^-1."""
        x = np.array(x, dtype=float)
        if R is not None:
            x[:3] = R.T @ x[:3]
        return x

    def _run(self, step) -> None:
        """step(model, data), its warnings ("Inertia matrix is too close to singular") kept in
        self.warnings, not printed nor written to a MUJOCO_LOG.TXT in the working directory."""
        self.mj.set_mju_user_warning(self.warnings.append)
        try:
            step(self.model, self.data)
        finally:
            self.mj.set_mju_user_warning(None)

    def _set(self, q, qd=None):
        """MuJoCo's state of nedyn's (q, qd); returns R, the root's rotation (None if fixed)."""
        d, q = self.data, np.asarray(q, dtype=float)
        d.qpos[:] = self.model.qpos0
        R = self._rotation(q)
        if R is not None:               # position, then the quaternion scalar first
            a = self._free[0]
            d.qpos[a:a + 3], d.qpos[a + 3:a + 7] = q[0:3], (q[6], q[3], q[4], q[5])
            q = q[7:]
        d.qpos[self._qpos] = q + self._offset
        d.qvel[:] = 0.0
        if qd is not None:
            d.qvel[self._dof] = self._to_mujoco(R, qd)
        d.qfrc_applied[:] = 0.0
        return R

    def _inverse_dynamics(self, q, qd, qdd):
        R = self._set(q, qd)
        qacc = np.array(qdd, dtype=float)
        if R is not None:               # d/dt of the world-frame velocity R v: R (dv/dt + w x v)
            qacc[:3] = R @ (qacc[:3] + np.cross(qd[3:6], qd[:3]))
        self.data.qacc[:] = 0.0
        self.data.qacc[self._dof] = qacc
        self._run(self.mj.mj_inverse)      # not mj_forward: it would overwrite qacc
        return self._to_nedyn(R, self.data.qfrc_inverse[self._dof])

    def _bias(self, q, qd):
        if self._free is not None:      # MuJoCo's bias is for its coordinates: the inverse at zero acceleration
            return self._inverse_dynamics(q, np.zeros(self.robot.nv) if qd is None else qd, np.zeros(self.robot.nv))
        self._set(q, qd)
        self._run(self.mj.mj_forward)
        return self.data.qfrc_bias[self._dof].copy()

    def _gravity(self, q):
        return self._bias(q, None)

    def _mass_matrix(self, q):
        R = self._set(q)
        self._run(self.mj.mj_forward)
        M = np.zeros((self.model.nv, self.model.nv))
        self.mj.mj_fullM(self.model, self.data, M)
        M = M[np.ix_(self._dof, self._dof)]
        if R is not None:               # T^T M T, T = diag(R, 1, 1)
            M[:3, :] = R.T @ M[:3, :]
            M[:, :3] = M[:, :3] @ R
        return M

    def _forward_dynamics(self, q, qd, u):
        R = self._set(q, qd)
        self.data.qfrc_applied[self._dof] = self._to_mujoco(R, u)       # T^-T u: the force in the world frame
        self._run(self.mj.mj_forward)
        qdd = self._to_nedyn(R, self.data.qacc[self._dof])
        if R is not None:               # dv/dt = R^T a_world - w x v
            qdd[:3] -= np.cross(qd[3:6], qd[:3])
        return qdd

    # -- the end-effector frame: mj_jac and mj_jacDot at its origin, on the body carrying it

    def _frame_point(self) -> tuple:
        """(MuJoCo body id, world position) of the end-effector frame's origin after
        mj_forward: on the body of its link (a link fused into its parent sits on the
        parent at nedyn's offset, T_body_frame; the record's note says so)."""
        body, T_body_frame = self.robot.frames[self.robot.ee_frame]
        if self._mjcf:                  # the file's own body and the frame's pose on it
            index, T_body_frame = self.robot.description.frames_in_bodies[self.robot.ee_frame]
        else:
            name = _root_body(self.robot) if body < 0 else body_names(self.robot)[body]
            index = self.model.body(name).id
        point = self.data.xpos[index] + self.data.xmat[index].reshape(3, 3) @ T_body_frame[:3, 3]
        return index, point

    def _frame_jacobian(self, R, jacobian=None):
        """MuJoCo's world Jacobian (6, model.nv) of the frame's origin (mj_jac, or mj_jacDot)."""
        index, point = self._frame_point()
        linear, angular = np.zeros((3, self.model.nv)), np.zeros((3, self.model.nv))
        (jacobian or self.mj.mj_jac)(self.model, self.data, linear, angular, point, index)
        return np.vstack([linear, angular])

    def _in_nedyn_columns(self, R, J):
        """J (6, model.nv) on MuJoCo's qvel as nedyn's columns: J T, T = diag(R, 1, 1)."""
        J = J[:, self._dof]
        if R is not None:
            J[:, :3] = J[:, :3] @ R
        return J

    def _to_world(self, x):
        """Rows in MuJoCo's world, which is the robot's base frame (gravity is set there),
        in nedyn's world axes."""
        if self.robot.floating:
            return x
        return np.kron(np.eye(2), np.asarray(self.robot.base)[:3, :3]) @ x

    def _jacobian(self, q):
        R = self._set(q)
        self._run(self.mj.mj_forward)
        return self._to_world(self._in_nedyn_columns(R, self._frame_jacobian(R)))

    def _frame_acceleration_bias(self, q, qd):
        """J qacc + Jdot qvel in MuJoCo's coordinates at nedyn's zero acceleration: qacc is
        zero but for a floating root's linear part, d/dt (R v) = R (w x v)."""
        R = self._set(q, qd)
        self._run(self.mj.mj_forward)
        bias = self._frame_jacobian(R, self.mj.mj_jacDot) @ self.data.qvel
        if R is not None:
            qacc = np.zeros(self.model.nv)
            qacc[self._dof[:3]] = R @ np.cross(qd[3:6], qd[:3])
            bias += self._frame_jacobian(R) @ qacc
        return self._to_world(bias)

    def rk4(self, q0, qd0, u, timestep: float, steps: int) -> tuple:
        """MuJoCo's own RK4 integrator from (q0, qd0) under constant joint forces u:
        the state (q, qd) after steps steps of timestep seconds, nedyn's joint order
        (fixed bases: a floating one's state would need MuJoCo's coordinates converted back)."""
        if self._free is not None:
            raise Unsupported("MuJoCo's rk4 comparison is written for fixed bases")
        self.model.opt.integrator = self.mj.mjtIntegrator.mjINT_RK4
        self.model.opt.timestep = timestep
        self._set(q0, qd0)
        self.data.qfrc_applied[self._dof] = u
        self.data.time = 0.0
        for _ in range(steps):
            self._run(self.mj.mj_step)
        return self.data.qpos[self._qpos] - self._offset, self.data.qvel[self._dof].copy()
