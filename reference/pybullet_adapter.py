"""PyBullet (``pip install pybullet``) as a reference engine.

Traps handled (each with a test in tests/engines/test_engine_traps.py that fails without it):

- Every instance has its own physics client (``connect(DIRECT)`` ... ``disconnect``):
  the inverse-dynamics tree is cached per body, and a new body can reuse an old id
  and get the old model's tree; URDFs are also cached by file name. Each instance
  also writes its own file in a folder of its own (a shared client and file name
  fail the tests on stale trees and rewritten files).
- Loaded with ``useFixedBase=True, flags=URDF_USE_INERTIA_FROM_FILE``: without the
  flag the inertia is recomputed from the collision shape.
- The file PyBullet reads is a stripped copy (no <visual>, no <collision>: any mesh
  it cannot find fails loadURDF), in which every link without <inertial> gets an
  explicit zero one (PyBullet would give it 1 kg and unit inertia) and the base
  link's <inertial> is put at the base frame (PyBullet roots its inverse dynamics at
  the base's inertial frame with the world transform set to identity, so a rotated
  base inertial turns gravity; the fixed base's own inertia moves nothing).
- An inertia that breaks the triangle inequality would silently be set to zero
  ("Bad inertia tensor properties"): such robots are Unsupported, naming the link.
- Gravity defaults to 0: set from the robot (base frame) before every call.
- ``calculateInverseDynamics`` takes one entry per non-fixed joint, as lists of
  Python floats, and ignores URDF damping and friction; PyBullet has no motor
  inertia: answers are compared with ``robot.rigid_body()``.
- Agreement is about 1e-10, not 1e-15: inertia tensors are diagonalised numerically.
- No forward-dynamics call and no Coriolis matrix: Unsupported.

canonical: a URDF written from the Robot (``urdf_text.from_robot``), loaded the same
way; joint offsets are added to q.

``PybulletEngine(prediagonalise=True)`` writes every inertia in its principal axes
(computed in double precision): PyBullet's own diagonalisation then has nothing to do,
which tells whether a 1e-9 disagreement comes from it.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np
from lxml import etree

from nedyn.inertia_tensor import triangle_inequality_problem

from .base import Ablation, Engine, Instance, Unsupported
from .silence import silenced
from .urdf_text import from_robot, robot_urdf_path, stripped, to_text

_ZERO_INERTIAL = ('<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0"/>'
                  '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>')


def prepared(root: etree._Element, source: str, prediagonalise: bool = False) -> str:
    """The URDF text PyBullet is to read (see the module docstring). prediagonalise:
    write each inertia in its principal axes (computed here, in double precision)."""
    links = {el.get("name"): el for el in root.findall("link")}
    children = {j.find("child").get("link") for j in root.findall("joint")}
    for name, link in links.items():
        inertial = link.find("inertial")
        if name not in children:                 # the base: its inertial at the base frame
            if inertial is not None:
                link.remove(inertial)
            link.insert(0, etree.fromstring(_ZERO_INERTIAL))
        elif inertial is None:
            link.insert(0, etree.fromstring(_ZERO_INERTIAL))
        else:
            inertia = inertial.find("inertia")
            I = np.array([[float(inertia.get(_key(r, c))) for c in range(3)] for r in range(3)])
            problem = triangle_inequality_problem(I)
            if problem:
                raise Unsupported(f"PyBullet would set the inertia of link {name!r} of {source} to zero: "
                                  f"it {problem}")
            if prediagonalise:
                _principal_axes(inertial, I)
    return to_text(root)


def _principal_axes(inertial: etree._Element, I: np.ndarray) -> None:
    """Rewrite an <inertial> with its tensor diagonal, the rotation moved into its origin rpy."""
    from .urdf_text import rpy

    origin = inertial.find("origin")
    if origin is None:
        origin = etree.SubElement(inertial, "origin")
    angles = [float(x) for x in origin.get("rpy", "0 0 0").split()]
    c, s_ = np.cos(angles), np.sin(angles)
    Rx = np.array([[1, 0, 0], [0, c[0], -s_[0]], [0, s_[0], c[0]]])
    Ry = np.array([[c[1], 0, s_[1]], [0, 1, 0], [-s_[1], 0, c[1]]])
    Rz = np.array([[c[2], -s_[2], 0], [s_[2], c[2], 0], [0, 0, 1]])
    moments, axes = np.linalg.eigh(I)
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    origin.set("rpy", " ".join(repr(float(a)) for a in rpy(Rz @ Ry @ Rx @ axes)))
    inertia = inertial.find("inertia")
    for key, value in (("ixx", moments[0]), ("iyy", moments[1]), ("izz", moments[2]),
                       ("ixy", 0.0), ("ixz", 0.0), ("iyz", 0.0)):
        inertia.set(key, repr(float(value)))


def _key(r: int, c: int) -> str:
    a, b = sorted((r, c))
    return "i" + "xyz"[a] + "xyz"[b]


class PybulletEngine(Engine):
    name = "pybullet"
    package = "pybullet"
    requires = ("pybullet",)
    quantities = frozenset({"inverse_dynamics", "gravity", "coriolis", "mass_matrix", "momentum"})
    budget = 1e-9
    budget_reason = "PyBullet diagonalises inertia tensors numerically (about 1e-10 seen)"
    compared_with = "rigid_body"

    def __init__(self, prediagonalise: bool = False):
        self.prediagonalise = prediagonalise

    def ablations(self, mode):
        return [Ablation("PyBullet diagonalises inertia tensors numerically (agrees with them given in "
                         "principal axes)", {"prediagonalise": True}, mode, None, "engine")]

    def _open(self, robot, mode):
        if mode == "native":
            root = stripped(robot_urdf_path(robot, "PyBullet"))
        else:
            root = etree.fromstring(from_robot(robot))
        text = prepared(root, robot.name, self.prediagonalise)
        return PybulletInstance(self, robot, mode, text)




class PybulletInstance(Instance):
    def __init__(self, engine, robot, mode, urdf_text: str):
        super().__init__(engine, robot, mode)
        with silenced():
            import pybullet

            self.p = pybullet
            self.client = pybullet.connect(pybullet.DIRECT)     # a fresh client per instance
        self._dir = tempfile.TemporaryDirectory(prefix="nedyn-pybullet-")
        path = os.path.join(self._dir.name, f"{robot.name}.urdf")     # a file of its own
        with open(path, "w") as f:
            f.write(urdf_text)
        try:
            with silenced():
                self.body = pybullet.loadURDF(path, useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                                              physicsClientId=self.client)
        except pybullet.error as e:
            self.close()
            raise Unsupported(f"PyBullet cannot load {robot.name!r}: {e}") from None
        movable = []
        for k in range(pybullet.getNumJoints(self.body, physicsClientId=self.client)):
            info = pybullet.getJointInfo(self.body, k, physicsClientId=self.client)
            if info[2] != pybullet.JOINT_FIXED:
                movable.append(info[1].decode())
        if sorted(movable) != sorted(robot.joint_names):
            self.close()
            raise Unsupported(f"PyBullet's model of {robot.name!r} has other joints: {movable}")
        self._index = np.array([movable.index(name) for name in robot.joint_names])
        self._offset = np.asarray(robot.joint_offset) if mode == "canonical" else np.zeros(robot.n)
        g = robot.gravity_base
        pybullet.setGravity(float(g[0]), float(g[1]), float(g[2]), physicsClientId=self.client)

    def close(self):
        if getattr(self, "client", None) is not None:
            self.p.disconnect(physicsClientId=self.client)
            self.client = None
            self._dir.cleanup()

    def _lists(self, *arrays):
        """nedyn-order arrays as PyBullet-order lists of Python floats."""
        out = []
        for a in arrays:
            x = np.zeros(self.robot.n)
            x[self._index] = a
            out.append([float(v) for v in x])
        return out

    def _inverse_dynamics(self, q, qd, qdd):
        q_, qd_, qdd_ = self._lists(np.asarray(q) + self._offset, qd, qdd)
        with silenced():
            u = self.p.calculateInverseDynamics(self.body, q_, qd_, qdd_, physicsClientId=self.client)
        return np.asarray(u)[self._index]

    def _gravity(self, q):
        return self._inverse_dynamics(q, np.zeros(self.robot.n), np.zeros(self.robot.n))

    def _bias(self, q, qd):
        return self._inverse_dynamics(q, qd, np.zeros(self.robot.n))

    def _mass_matrix(self, q):
        (q_,) = self._lists(np.asarray(q) + self._offset)
        with silenced():
            M = np.asarray(self.p.calculateMassMatrix(self.body, q_, physicsClientId=self.client))
        return M[np.ix_(self._index, self._index)]

    def unsupported_reason(self, quantity):
        if quantity == "forward_dynamics":
            return ("PyBullet has no forward-dynamics call for a given state "
                    "(stepSimulation integrates; it does not return qdd)")
        return super().unsupported_reason(quantity)
