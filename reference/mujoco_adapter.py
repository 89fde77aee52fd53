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
  with ``robot.without_friction()``.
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
from .urdf_text import body_names, robot_urdf_path, stripped, to_text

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
                            "forward_dynamics",
                            "coriolis_matrix"})
    derived = {"coriolis_matrix": "Kawasaki's formula over the engine's bias forces (it exposes no Coriolis matrix)"}
    budget = 1e-12
    budget_reason = "double precision and the same recursive algorithms (RNE, CRB)"
    compared_with = "without_friction"

    def __init__(self, damping: bool = False, raw_inertia: bool = False, fusestatic: bool = True):
        self.damping, self.raw_inertia, self.fusestatic = damping, raw_inertia, fusestatic
        if damping:
            self.compared_with = "viscous_only"

    def ablations(self, robot, mode):
        out = []
        if mode == "native" and robot.path and str(robot.path).lower().endswith(".urdf"):
            dropped = massless_fused_links(stripped(str(robot.path)))
            if dropped:
                names = ", ".join(repr(name) for name in dropped)
                out.append(Ablation(f"MuJoCo's fusing of fixed links (compiler fusestatic) drops the inertia of "
                                    f"massless link{'s' if len(dropped) > 1 else ''} {names} (mass below 1e-15, "
                                    "inertia not zero; agrees with fusestatic off)",
                                    {"fusestatic": False}, mode, None, "engine"))
        return out

    def _open(self, robot, mode):
        import mujoco

        # compiler warnings (ignored <mimic>, equal limits) go to the instance, not to a
        # MUJOCO_LOG.TXT in the working directory
        warnings: list = []
        mujoco.set_mju_user_warning(warnings.append)
        try:
            if mode == "native":
                root = stripped(robot_urdf_path(robot, "MuJoCo"))
                if not self.fusestatic:        # the ablation: keep fixed links as bodies of their own
                    root.insert(0, etree.fromstring('<mujoco><compiler fusestatic="false"/></mujoco>'))
                model = mujoco.MjModel.from_xml_string(to_text(root))
                note = None
            else:
                model, note = _canonical_model(mujoco, robot, self.raw_inertia)
        except ValueError as e:
            raise explain(e, robot.name) from None
        finally:
            mujoco.set_mju_user_warning(None)
        model.opt.gravity[:] = robot.gravity_base
        off = mujoco.mjtDisableBit.mjDSBL_CONSTRAINT | mujoco.mjtDisableBit.mjDSBL_SPRING
        if not self.damping:
            off |= mujoco.mjtDisableBit.mjDSBL_DAMPER
        model.opt.disableflags |= int(off)
        instance = MujocoInstance(self, robot, mode, mujoco, model)
        instance.warnings, instance.note = warnings, note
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


def _write_inertias(mujoco, model, robot) -> None:
    """The robot's inertial parameters, written into a compiled model."""
    for i, name in enumerate(body_names(robot)):
        k = model.body(name).id
        moments, axes = np.linalg.eigh(robot.inertia_com[i])
        if moments.min() < -INERTIA_RTOL * max(float(np.abs(moments).max()), np.finfo(float).tiny):
            raise Unsupported(f"MuJoCo cannot hold the inertia of the body of joint {robot.joint_names[i]!r} of "
                              f"{robot.name}: a principal moment is negative ({moments.tolist()})")
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]
        model.body_mass[k] = robot.mass[i]
        model.body_ipos[k] = robot.com[i]
        model.body_inertia[k] = np.maximum(moments, 0.0)   # eigh may give -1e-20 for a zero moment
        model.body_iquat[k] = _quat(axes)
    mujoco.mj_setConst(model, mujoco.MjData(model))


def _canonical_spec(mujoco, robot, placeholder: bool = False):
    spec = mujoco.MjSpec()
    spec.modelname = robot.name
    bodies, names = [], body_names(robot)
    for i, name in enumerate(robot.joint_names):
        parent = spec.worldbody if robot.parent[i] < 0 else bodies[robot.parent[i]]
        body = parent.add_body(name=names[i], pos=robot.p_parent_joint[i], quat=_quat(robot.R_parent_joint[i]))
        body.explicitinertial = True
        body.mass = 1.0 if placeholder else float(robot.mass[i])
        body.ipos = robot.com[i]
        I = np.eye(3) if placeholder else robot.inertia_com[i]
        body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        kind = mujoco.mjtJoint.mjJNT_SLIDE if robot.joint_types[i] == "prismatic" else mujoco.mjtJoint.mjJNT_HINGE
        body.add_joint(name=name, type=kind, axis=robot.axis[i], armature=float(robot.reflected_motor_inertia[i]),
                       damping=float(robot.gear_ratio[i] ** 2 * robot.viscous[i]))
        bodies.append(body)
    return spec


class MujocoInstance(Instance):
    def __init__(self, engine, robot, mode, mujoco, model):
        super().__init__(engine, robot, mode)
        self.mj, self.model, self.data = mujoco, model, mujoco.MjData(model)
        try:
            joints = [model.joint(name) for name in robot.joint_names]
        except KeyError as e:
            raise Unsupported(f"MuJoCo's model of {robot.name!r} has no joint {e}") from None
        if model.nv != robot.n:
            raise Unsupported(f"MuJoCo's model of {robot.name!r} has {model.nv} degrees of freedom, "
                              f"nedyn {robot.n}")
        self._qpos = np.array([model.jnt_qposadr[j.id] for j in joints])
        self._dof = np.array([model.jnt_dofadr[j.id] for j in joints])
        self._offset = np.asarray(robot.joint_offset) if mode == "canonical" else np.zeros(robot.n)

    def _run(self, step) -> None:
        """step(model, data), its warnings ("Inertia matrix is too close to singular") kept in
        self.warnings, not printed nor written to a MUJOCO_LOG.TXT in the working directory."""
        self.mj.set_mju_user_warning(self.warnings.append)
        try:
            step(self.model, self.data)
        finally:
            self.mj.set_mju_user_warning(None)

    def _set(self, q, qd=None):
        d = self.data
        d.qpos[:] = self.model.qpos0
        d.qpos[self._qpos] = np.asarray(q) + self._offset
        d.qvel[:] = 0.0
        if qd is not None:
            d.qvel[self._dof] = qd
        d.qfrc_applied[:] = 0.0

    def _inverse_dynamics(self, q, qd, qdd):
        self._set(q, qd)
        self.data.qacc[:] = 0.0
        self.data.qacc[self._dof] = qdd
        self._run(self.mj.mj_inverse)      # not mj_forward: it would overwrite qacc
        return self.data.qfrc_inverse[self._dof].copy()

    def _bias(self, q, qd):
        self._set(q, qd)
        self._run(self.mj.mj_forward)
        return self.data.qfrc_bias[self._dof].copy()

    def _gravity(self, q):
        return self._bias(q, None)

    def _mass_matrix(self, q):
        self._set(q)
        self._run(self.mj.mj_forward)
        M = np.zeros((self.model.nv, self.model.nv))
        self.mj.mj_fullM(self.model, self.data, M)
        return M[np.ix_(self._dof, self._dof)]

    def _forward_dynamics(self, q, qd, u):
        self._set(q, qd)
        self.data.qfrc_applied[self._dof] = u
        self._run(self.mj.mj_forward)
        return self.data.qacc[self._dof].copy()

    def rk4(self, q0, qd0, u, timestep: float, steps: int) -> tuple:
        """MuJoCo's own RK4 integrator from (q0, qd0) under constant joint forces u:
        the state (q, qd) after steps steps of timestep seconds, nedyn's joint order."""
        self.model.opt.integrator = self.mj.mjtIntegrator.mjINT_RK4
        self.model.opt.timestep = timestep
        self._set(q0, qd0)
        self.data.qfrc_applied[self._dof] = u
        self.data.time = 0.0
        for _ in range(steps):
            self._run(self.mj.mj_step)
        return self.data.qpos[self._qpos] - self._offset, self.data.qvel[self._dof].copy()
