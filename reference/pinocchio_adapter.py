"""Pinocchio (``pip install pin``) as a reference engine.

Traps handled (each with a test in tests/engines/test_engine_traps.py that fails without it):

- ``buildModelFromUrdf`` gives a fixed base and fuses fixed joints, as nedyn does.
- A continuous joint has nq = 2, (cos q, sin q): the adapter builds q from angles.
- rnea, crba and aba include ``model.armature``: the canonical build sets it to the
  robot's reflected motor inertia G^2 Jm (zero from URDF). ``model.damping`` and
  ``model.friction`` are read from the URDF and used by none of them, so answers are
  compared with ``robot.without_friction()``.
- crba fills the upper triangle in C++: M is symmetrised from it.
- gravity is set from the robot (world gravity in the base frame), not left at
  Pinocchio's default; but for an MJCF file, whose gravity is part of what Pinocchio reads.
- native on an MJCF file: Pinocchio's own MJCF reader (``reference/pinocchio_mjcf.py``:
  its composite joints, its free flyer's placement, and the ways it reads MJCF otherwise
  than MuJoCo's compiler, each an ablation).
- ``<mimic>`` is ignored (buildModelFromUrdf without mimic=True): mimic joints stay
  independent, as in nedyn.
- A URDF without a robot name is refused by Pinocchio: Unsupported with its message.
- Sibling branches may come out in another order: joints are mapped by name.
- computeCoriolisMatrix gives the Christoffel-consistent C (C qd = c).
- A floating base is Pinocchio's free flyer (``JointModelFreeFlyer`` as the root joint),
  whose coordinates are nedyn's: (x, y, z, qx, qy, qz, qw) and the root's body twist
  (v, w), both in the root frame; it comes first in q and v in both.
- Frames: nedyn's are URDF links, Pinocchio's BODY frames of the same names (the canonical
  build adds nedyn's frames as BODY frames). Pinocchio's world is the robot's base frame
  (gravity is set there): Jacobians and accelerations are rotated into nedyn's world
  axes. Jdot qd is getFrameClassicalAcceleration (LOCAL_WORLD_ALIGNED) at zero
  acceleration, not getFrameJacobianTimeVariation(LOCAL_WORLD_ALIGNED) qd, which lacks
  the w x v term (Pinocchio issue 2141). computeFrameJacobian returns shape (6,) when
  nv = 1: reshaped. The Cartesian inertia is the inverse of computeDelassusMatrix for a 6D
  constraint at the frame, which comes in the frame's own axes even when the constraint
  is declared LOCAL_WORLD_ALIGNED: rotated into the world's.

canonical: a ``pinocchio.Model`` built joint by joint from the Robot (joint
placements, unaligned revolute/prismatic axes, body inertias at the centre of mass,
armature); joint offsets (DH) are added to q.
"""

from __future__ import annotations

import numpy as np

from nedyn.quantities import QUANTITIES

from .base import Engine, Instance, Unsupported
from . import pinocchio_mjcf
from .urdf_text import file_format, robot_urdf_path, urdf_refusal


class PinocchioEngine(Engine):
    name = "pinocchio"
    package = "pin"
    preload = ("pinocchio",)
    requires = ("pinocchio",)
    quantities = frozenset(QUANTITIES)          # every one
    budget = 1e-12
    budget_reason = "double precision and the same recursive algorithms (RNEA, CRBA, ABA)"
    compared_with = "without_friction"
    derived = {"cartesian_inertia": "the inverse (numpy) of Pinocchio's Delassus matrix J M^-1 J^T of a 6D constraint "
                                    "at the frame (computeDelassusMatrix)"}

    def __init__(self, kawasaki_coriolis: bool = False):
        #: the ablation of computeCoriolisMatrix: C by Kawasaki's formula over Pinocchio's own
        #: bias forces instead (``pinocchio_mjcf``: composite joints)
        self.kawasaki_coriolis = kawasaki_coriolis

    def ablations(self, robot, mode):
        if mode == "native" and file_format(robot) == "mjcf":
            return pinocchio_mjcf.ablations(robot)
        return []

    def refusal(self, robot, mode):
        reason = urdf_refusal(robot, "Pinocchio", reads=("urdf", "mjcf")) if mode == "native" else None
        if reason is None and mode == "native" and file_format(robot) == "mjcf" and robot.description.free_welded:
            reason = (f"nedyn welded the free joint {robot.description.free_joint!r} of {robot.name!r} (base "
                      "'fixed'), and Pinocchio's model of the file floats it: use the canonical mode")
        return reason if reason is not None else super().refusal(robot, mode)

    def _open(self, robot, mode):
        import pinocchio as pin

        if mode == "native" and file_format(robot) == "mjcf":      # its own MJCF reader, its own gravity
            return pinocchio_mjcf.instance(self, pin, robot)
        if mode == "native":
            path = robot_urdf_path(robot, "Pinocchio")
            try:
                model = (pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer()) if robot.floating
                         else pin.buildModelFromUrdf(path))
            except Exception as e:   # Pinocchio raises ValueError/RuntimeError with its reason
                raise Unsupported(f"Pinocchio refuses {path}: {e}") from None
        else:
            model = _canonical_model(pin, robot)
        model.gravity.linear = np.asarray(robot.gravity_base, dtype=float)
        return PinocchioInstance(self, robot, mode, pin, model)


def _canonical_model(pin, robot):
    model = pin.Model()
    model.name = robot.name
    ids = []
    root = 0
    if robot.floating:
        root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
        try:
            inertia = pin.Inertia(float(robot.root_mass), np.array(robot.root_com), np.array(robot.root_inertia_com))
        except RuntimeError as e:
            raise Unsupported(f"Pinocchio rejects the root link of {robot.name}: {e}") from None
        model.appendBodyToJoint(root, inertia, pin.SE3.Identity())
    for i, name in enumerate(robot.joint_names):
        parent = root if robot.parent[i] < 0 else ids[robot.parent[i]]
        x, y, z = robot.axis[i]
        joint = (pin.JointModelPrismaticUnaligned(x, y, z) if robot.joint_types[i] == "prismatic"
                 else pin.JointModelRevoluteUnaligned(x, y, z))
        placement = pin.SE3(np.array(robot.R_parent_joint[i]), np.array(robot.p_parent_joint[i]))
        jid = model.addJoint(parent, joint, placement, name)
        try:
            inertia = pin.Inertia(float(robot.mass[i]), np.array(robot.com[i]), np.array(robot.inertia_com[i]))
        except RuntimeError as e:        # "The 3d inertia should be positive."
            raise Unsupported(f"Pinocchio rejects the body of joint {name!r} of {robot.name}: {e}") from None
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        ids.append(jid)
    for name, (body, T_body_frame) in robot.frames.items():     # nedyn's frames, as BODY frames
        parent = root if body < 0 else ids[body]
        placement = pin.SE3(np.array(T_body_frame[:3, :3]), np.array(T_body_frame[:3, 3]))
        model.addFrame(pin.Frame(name, parent, placement, pin.FrameType.BODY))
    model.armature = np.concatenate([np.zeros(robot.nv - robot.n), robot.reflected_motor_inertia])
    return model


class PinocchioInstance(Instance):
    def __init__(self, engine, robot, mode, pin, model, columns=None):
        """columns: (v index per dof, (q index, nq) per joint), when the joints are not
        Pinocchio's of the same names (an MJCF file's composite joints). A free flyer with a
        joint placement other than the identity (an MJCF file's) takes its q relative to it:
        nedyn's root pose is composed with the placement's inverse (``_config``)."""
        super().__init__(engine, robot, mode)
        placement = model.jointPlacements[1] if robot.floating else None
        self._root_placement_inverse = (placement.inverse() if placement is not None
                                        and not placement.isIdentity() else None)
        self.pin, self.model, self.data = pin, model, model.createData()
        self._base = robot.nv - robot.n          # 6 with a floating base (the free flyer comes first), else 0
        if columns is None:
            missing = [s for s in robot.joint_names if not model.existJointName(s)]
            if missing or model.nv != robot.nv:
                raise Unsupported(f"Pinocchio's model of {robot.name!r} has other joints "
                                  f"(nv = {model.nv}, missing {missing})")
            joints = [model.joints[model.getJointId(s)] for s in robot.joint_names]
            columns = list(range(self._base)) + [j.idx_v for j in joints], [(j.idx_q, j.nq) for j in joints]
        self._v, self._q = np.array(columns[0], dtype=int), list(columns[1])
        self._offset = np.asarray(robot.joint_offset) if mode == "canonical" else np.zeros(robot.n)
        # Pinocchio's world is the robot's base frame (gravity is set there): its frame
        # answers are turned into nedyn's world axes
        R_base = np.eye(3) if robot.floating else np.asarray(robot.base)[:3, :3]
        self._to_world = np.kron(np.eye(2), R_base)

    def _config(self, q):
        qp = np.zeros(self.model.nq)
        q = np.asarray(q)
        if self._base:
            qp[:7], q = q[:7], q[7:]
            if self._root_placement_inverse is not None:     # the root pose relative to the placement
                pose = self.pin.XYZQUATToSE3(qp[:7])
                qp[:7] = self.pin.SE3ToXYZQUAT(self._root_placement_inverse * pose)
        for (index, nq), angle in zip(self._q, q + self._offset):
            if nq == 2:      # continuous joint: (cos, sin)
                qp[index:index + 2] = np.cos(angle), np.sin(angle)
            else:
                qp[index] = angle
        return qp

    def _velocity(self, x):
        v = np.zeros(self.model.nv)
        v[self._v] = x
        return v

    def _inverse_dynamics(self, q, qd, qdd):
        return self.pin.rnea(self.model, self.data, self._config(q), self._velocity(qd),
                             self._velocity(qdd))[self._v]

    def _gravity(self, q):
        return self.pin.computeGeneralizedGravity(self.model, self.data, self._config(q))[self._v]

    def _bias(self, q, qd):
        return self.pin.nonLinearEffects(self.model, self.data, self._config(q), self._velocity(qd))[self._v]

    def _mass_matrix(self, q):
        M = self.pin.crba(self.model, self.data, self._config(q))
        M = np.triu(M) + np.triu(M, 1).T            # C++ fills the upper triangle
        return M[np.ix_(self._v, self._v)]

    def _forward_dynamics(self, q, qd, u):
        return self.pin.aba(self.model, self.data, self._config(q), self._velocity(qd),
                            self._velocity(u))[self._v]

    def _coriolis_matrix(self, q, qd):
        if self.engine.kawasaki_coriolis:
            return super()._coriolis_matrix(q, qd)
        C = self.pin.computeCoriolisMatrix(self.model, self.data, self._config(q), self._velocity(qd))
        return C[np.ix_(self._v, self._v)]

    # frames: nedyn's frame names are URDF link names, Pinocchio's BODY frames

    def frame_id(self, name: str):
        """Pinocchio's id of its BODY frame called name (a URDF link), or None."""
        body = self.pin.FrameType.BODY
        return self.model.getFrameId(name, body) if self.model.existFrame(name, body) else None

    def _frame_placement(self, q, qd, name: str) -> int:
        frame = self.frame_id(name)
        if frame is None:
            raise Unsupported(f"Pinocchio's model of {self.robot.name!r} has no frame {name!r}")
        velocity = self._velocity(qd)
        self.pin.forwardKinematics(self.model, self.data, self._config(q), velocity, 0.0 * velocity)
        self.pin.updateFramePlacements(self.model, self.data)
        return frame

    def frame_pose(self, q, name: str):
        """The frame's world pose (4, 4), one state."""
        frame = self._frame_placement(q, np.zeros(self.robot.nv), name)
        return self.data.oMf[frame].homogeneous.copy()

    def frame_jacobian(self, q, name: str, expressed: str = "world"):
        """computeFrameJacobian (6, nv), nedyn's columns: LOCAL_WORLD_ALIGNED for
        "world", LOCAL for "frame"."""
        frame = self._frame_placement(q, np.zeros(self.robot.nv), name)
        reference = self.pin.LOCAL_WORLD_ALIGNED if expressed == "world" else self.pin.LOCAL
        J = self.pin.computeFrameJacobian(self.model, self.data, self._config(q), frame, reference)
        return np.asarray(J).reshape(6, self.model.nv)[:, self._v]           # (6,) when nv = 1

    def _jacobian(self, q):
        return self._to_world @ self.frame_jacobian(q, self.robot.ee_frame)

    def _frame_acceleration_bias(self, q, qd):
        return self._to_world @ self.frame_classical_acceleration(q, qd, self.robot.ee_frame)

    def _cartesian_inertia(self, q):
        return self.cartesian_inertia_of(q, self.robot.ee_frame)

    def cartesian_inertia_of(self, q, name: str):
        """The frame's Cartesian inertia, world axes (6, 6): the inverse of Pinocchio's
        Delassus matrix J M^-1 J^T (computeDelassusMatrix) of a 6D constraint at the frame,
        which it gives in the frame's own axes (LOCAL, whatever the constraint's reference
        frame), turned into the world's; nan where it is singular."""
        frame = self._frame_placement(q, np.zeros(self.robot.nv), name)
        models, datas = self._constraint(name, frame)
        D = self.pin.computeDelassusMatrix(self.model, self.data, self._config(q), models, datas, 0.0)
        X = self._to_world @ np.kron(np.eye(2), self.data.oMf[frame].rotation)
        try:
            return X @ np.linalg.inv(D) @ X.T
        except np.linalg.LinAlgError:
            return np.full((6, 6), np.nan)

    def _constraint(self, name: str, frame: int) -> tuple:
        """(models, datas) of a 6D rigid constraint at the frame, built once per frame."""
        cache = self.__dict__.setdefault("_constraints", {})
        if name not in cache:
            pin, placed = self.pin, self.model.frames[frame]
            constraint = pin.RigidConstraintModel(pin.ContactType.CONTACT_6D, self.model, placed.parentJoint,
                                                  placed.placement, pin.LOCAL)
            models, datas = pin.StdVec_RigidConstraintModel(), pin.StdVec_RigidConstraintData()
            models.append(constraint)
            datas.append(constraint.createData())
            try:
                pin.initConstraintDynamics(self.model, self.data, models, datas)
            except TypeError:           # Pinocchio 3 takes no datas (Boost.Python's ArgumentError)
                pin.initConstraintDynamics(self.model, self.data, models)
            cache[name] = models, datas
        return cache[name]

    def frame_classical_acceleration(self, q, qd, name: str):
        """getFrameClassicalAcceleration in LOCAL_WORLD_ALIGNED at zero acceleration (6,):
        Jdot qd. (getFrameJacobianTimeVariation(LOCAL_WORLD_ALIGNED) qd is not: it lacks
        w x v, Pinocchio issue 2141.)"""
        frame = self._frame_placement(q, qd, name)
        return self.pin.getFrameClassicalAcceleration(self.model, self.data, frame,
                                                      self.pin.LOCAL_WORLD_ALIGNED).vector.copy()
