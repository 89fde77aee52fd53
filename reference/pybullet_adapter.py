"""PyBullet (``pip install pybullet``) as a reference engine.

Traps handled (each with a test in tests/engines/test_engine_traps.py that fails without it):

- Every instance has its own physics client (``connect(DIRECT)`` ... ``disconnect``):
  the inverse-dynamics tree is cached per body, and a new body can reuse an old id
  and get the old model's tree; URDFs are also cached by file name. Each instance
  also writes its own file in a folder of its own (a shared client and file name
  fail the tests on stale trees and rewritten files).
- Loaded with ``useFixedBase=True, flags=URDF_USE_INERTIA_FROM_FILE``: without the
  flag the inertia is recomputed from the collision shape.
- Native: PyBullet reads the file as written, a stripped copy (no <visual>, no
  <collision>: any mesh it cannot find fails loadURDF). What it then does to the file is
  a finding, each undone by an ablation that names the links (``findings``,
  ``PybulletEngine.ablations``): a link without <inertial> gets 1 kg and unit inertia
  (``zero_inertials``); its inverse dynamics is rooted at the base's inertial frame with
  the world transform set to identity, so a rotated base inertial turns gravity
  (``base_inertial_at_origin``); an inertia that breaks the triangle inequality is silently
  set to zero ("Bad inertia tensor properties"; nedyn's reading with those inertias
  zeroed agrees). Canonical: those repairs are part of the build, and an inertia
  PyBullet would zero is Unsupported, naming the link.
- Gravity defaults to 0: set from the robot (base frame) before every call.
- ``calculateInverseDynamics`` takes one entry per non-fixed joint, as lists of
  Python floats, and ignores URDF damping and friction; PyBullet has no motor
  inertia: answers are compared with ``robot.rigid_body()``.
- Agreement is about 1e-10, not 1e-15: inertia tensors are diagonalised numerically.
- No forward-dynamics call for a given state and no Coriolis matrix: both are derived
  from its own answers (M^-1 (u - bias); Kawasaki's formula over its bias forces) and
  labelled as derived witnesses.

canonical: a URDF written from the Robot (``urdf_text.from_robot``), loaded the same
way; joint offsets are added to q.

A floating base (``useFixedBase=False``) is Unsupported, for what PyBullet 3.2.7 does with
it (measured in tests/engines/test_floating_engines.py): ``calculateInverseDynamics``
takes the base as q = (position, quaternion), converts the quaternion to roll, pitch,
yaw (``getEulerFromQuaternion``, R = Rz Ry Rx) and its inverse-dynamics tree composes them
as Rx Ry Rz, another rotation unless the base turns about one axis (gravity alone: equal
to nedyn's at the identity and at single-axis turns, and at nedyn's rotation Rx Ry Rz of
PyBullet's angles to 5e-16 elsewhere); its base velocities match neither body nor world
twists; with ``flags=1`` it returns NaN and corrupts the heap (the process aborts).
Repairing its input would check nedyn against nedyn's guess, so it answers for fixed bases
only (``FLOATING_REASON``).

``PybulletEngine(prediagonalise=True)`` writes every inertia in its principal axes
(computed in double precision): PyBullet's own diagonalisation then has nothing to do,
which tells whether a 1e-9 disagreement comes from it.
"""

from __future__ import annotations

import os
import tempfile
from typing import NamedTuple

import numpy as np
from lxml import etree

from nedyn.inertia_tensor import triangle_inequality_problem

from .base import Ablation, Engine, Instance, Unsupported
from .silence import silenced
from .urdf_text import file_format, from_robot, robot_urdf_path, stripped, to_text, urdf_refusal

_ZERO_INERTIAL = ('<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0"/>'
                  '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>')


FLOATING_REASON = ("PyBullet's inverse dynamics with a floating base composes the base orientation's roll, pitch "
                   "and yaw in the wrong order (Rx Ry Rz of the angles of R = Rz Ry Rx) and its base velocities are "
                   "neither body nor world twists: not a witness for floating bases")


class FileFindings(NamedTuple):
    """What PyBullet does to a URDF as written (engines.md), found in the file itself."""

    root: str                 # the base link
    no_inertial: tuple        # moving links without <inertial>: PyBullet gives each 1 kg and unit inertia
                              # (links rigidly on the fixed base are left out: they move nothing)
    base_inertial: str | None  # the base link, if its <inertial> is rotated: that frame roots the inverse
                               # dynamics with the world transform set to identity, which turns gravity
    bad_inertia: tuple        # moving links whose inertia breaks the triangle inequality: PyBullet zeroes it


def findings(root: etree._Element) -> FileFindings:
    """The links of a stripped URDF that PyBullet reads otherwise than nedyn."""
    links = {el.get("name"): el for el in root.findall("link")}
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    children = set(joints)
    moving = {}                  # link -> whether a movable joint lies between it and the base

    def moves(name, seen=()):
        if name not in moving:
            joint = joints.get(name)
            moving[name] = joint is not None and name not in seen and (
                joint.get("type") != "fixed" or moves(joint.find("parent").get("link"), seen + (name,)))
        return moving[name]

    no_inertial, base, bad, root = [], None, [], None
    for name, link in links.items():
        inertial = link.find("inertial")
        if name not in children:
            root = name
            origin = inertial.find("origin") if inertial is not None else None
            rotated = origin is not None and any(float(x) != 0 for x in origin.get("rpy", "0 0 0").split())
            base = name if rotated else None
        elif inertial is None:
            if moves(name):      # one rigidly on the fixed base moves nothing, whatever its mass
                no_inertial.append(name)
        elif moves(name) and triangle_inequality_problem(_tensor(inertial)):
            bad.append(name)
    return FileFindings(root, tuple(no_inertial), base, tuple(bad))


def _tensor(inertial: etree._Element) -> np.ndarray:
    inertia = inertial.find("inertia")
    return np.array([[float(inertia.get(_key(r, c))) for c in range(3)] for r in range(3)])


def prepared(root: etree._Element, source: str, *, zero_inertials: bool = False, base_inertial_at_origin: bool = False,
             prediagonalise: bool = False, refuse_bad_inertia: bool = False) -> str:
    """The URDF text PyBullet is to read: the stripped file as written, or with repairs,
    each of which undoes one thing PyBullet does to a file (the ablations):

    zero_inertials: an explicit zero <inertial> for every link without one (PyBullet
        gives it 1 kg and unit inertia);
    base_inertial_at_origin: the base link's <inertial> at the base frame (PyBullet roots
        its inverse dynamics at the base's inertial frame with the world transform set to
        identity, so a rotated base inertial turns gravity; a fixed base's inertia moves nothing);
    prediagonalise: each inertia in its principal axes, computed in double precision;
    refuse_bad_inertia: Unsupported for an inertia that breaks the triangle inequality
        (PyBullet sets it to zero: "Bad inertia tensor properties").
    """
    found = findings(root)
    for link in root.findall("link"):
        name, inertial = link.get("name"), link.find("inertial")
        if name == found.base_inertial and base_inertial_at_origin:
            link.remove(inertial)
            link.insert(0, etree.fromstring(_ZERO_INERTIAL))
        elif name in found.no_inertial and zero_inertials:
            link.insert(0, etree.fromstring(_ZERO_INERTIAL))
        elif inertial is not None and name != found.root:    # a rotated base inertial would turn gravity
            if name in found.bad_inertia and refuse_bad_inertia:
                raise Unsupported(f"PyBullet would set the inertia of link {name!r} of {source} to zero: "
                                  f"it {triangle_inequality_problem(_tensor(inertial))}")
            if prediagonalise and name not in found.bad_inertia:   # PyBullet zeroes those whatever their axes
                _principal_axes(inertial, _tensor(inertial))
    return to_text(root)


def _with_inertias_zeroed(path: str, links: tuple):
    """nedyn's reading of the URDF at path with the rotational inertia of links set to
    zero (their mass and centre of mass kept), as PyBullet reads it; rigid body."""
    import nedyn

    root = stripped(path)
    for link in root.findall("link"):
        if link.get("name") in links:
            inertia = link.find("inertial").find("inertia")
            for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                inertia.set(key, "0")
    with tempfile.TemporaryDirectory(prefix="nedyn-pybullet-") as folder:
        copy = os.path.join(folder, os.path.basename(path))
        with open(copy, "w") as f:
            f.write(to_text(root))
        return nedyn.load(copy).rigid_body()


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


def _names(links: tuple) -> str:
    """'link 'a'' or 'links 'a', 'b' and 'c''."""
    quoted = [repr(name) for name in links]
    if len(quoted) == 1:
        return f"link {quoted[0]}"
    return f"links {', '.join(quoted[:-1])} and {quoted[-1]}"


def _key(r: int, c: int) -> str:
    a, b = sorted((r, c))
    return "i" + "xyz"[a] + "xyz"[b]


class PybulletEngine(Engine):
    name = "pybullet"
    package = "pybullet"
    requires = ("pybullet",)
    quantities = frozenset({"inverse_dynamics", "gravity", "coriolis", "mass_matrix", "momentum", "coriolis_matrix",
                            "forward_dynamics"})
    derived = {"coriolis_matrix": "Kawasaki's formula over the engine's bias forces (it exposes no Coriolis matrix)",
               "forward_dynamics": "M^-1 (u - bias) from the engine's own mass matrix and bias forces (it has no "
                                   "forward-dynamics call for a given state: stepSimulation integrates)"}
    budget = 1e-9
    budget_reason = "PyBullet diagonalises inertia tensors numerically (about 1e-10 seen)"
    compared_with = "rigid_body"

    def __init__(self, prediagonalise: bool = False, zero_inertials: bool = False,
                 base_inertial_at_origin: bool = False):
        self.repairs = dict(prediagonalise=prediagonalise, zero_inertials=zero_inertials,
                            base_inertial_at_origin=base_inertial_at_origin)

    def ablations(self, robot, mode):
        """What PyBullet does to this file, link by link (each undone alone, then all of them
        together, with the numerical diagonalisation of the inertias too), then the
        diagonalisation alone."""
        diagonalises = Ablation("PyBullet diagonalises inertia tensors numerically (agrees with them given in "
                                "principal axes)", {"prediagonalise": True}, mode, None, "engine")
        if not (mode == "native" and file_format(robot) == "urdf"):
            return [diagonalises]
        path = robot_urdf_path(robot, "PyBullet")
        found = findings(stripped(path))
        zeroed = (lambda _: _with_inertias_zeroed(path, found.bad_inertia)) if found.bad_inertia else None
        faults = []          # (what PyBullet does, the repair that undoes it, the nedyn variant it needs)
        if found.no_inertial:
            faults.append((f"gives {_names(found.no_inertial)} (no <inertial>) 1 kg and unit inertia",
                           {"zero_inertials": True}, None))
        if found.base_inertial:
            faults.append((f"roots its inverse dynamics at the inertial frame of the base link "
                           f"{found.base_inertial!r}, which turns gravity", {"base_inertial_at_origin": True}, None))
        if found.bad_inertia:
            faults.append((f"sets the inertia of {_names(found.bad_inertia)} to zero (it breaks the triangle "
                           "inequality: 'Bad inertia tensor properties')", {}, zeroed))
        out = [Ablation(f"PyBullet {what} (agrees with that undone)", options, mode, compared, "engine")
               for what, options, compared in faults]
        if faults:
            every = {k: v for _, options, _ in faults for k, v in options.items()}
            out.append(Ablation("PyBullet " + "; ".join(what for what, _, _ in faults)
                                + "; and it diagonalises inertia tensors numerically (agrees with all of that undone)",
                                {**every, "prediagonalise": True}, mode, zeroed, "engine"))
        return out + [diagonalises]

    def refusal(self, robot, mode):
        if robot.floating:
            return FLOATING_REASON
        reason = urdf_refusal(robot, "PyBullet") if mode == "native" else None
        return reason if reason is not None else super().refusal(robot, mode)

    def _open(self, robot, mode):
        if mode == "native":      # the file as written: only visuals and collisions stripped
            text = prepared(stripped(robot_urdf_path(robot, "PyBullet")), robot.name, **self.repairs)
        else:                     # nedyn's Robot: explicit inertials, refused where PyBullet would zero one
            text = prepared(etree.fromstring(from_robot(robot)), robot.name, refuse_bad_inertia=True,
                            zero_inertials=True, base_inertial_at_origin=True,
                            prediagonalise=self.repairs["prediagonalise"])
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
            out.append(x.tolist())
        return out

    def _batched(self, quantity, method=None, **arrays):
        """State by state, with PyBullet's prints silenced once around the whole batch (per
        call, redirecting the descriptors cost more than PyBullet's own computation)."""
        with silenced():
            return super()._batched(quantity, method, **arrays)

    def _inverse_dynamics(self, q, qd, qdd):
        q_, qd_, qdd_ = self._lists(np.asarray(q) + self._offset, qd, qdd)
        u = self.p.calculateInverseDynamics(self.body, q_, qd_, qdd_, physicsClientId=self.client)
        return np.asarray(u)[self._index]

    def _gravity(self, q):
        return self._inverse_dynamics(q, np.zeros(self.robot.n), np.zeros(self.robot.n))

    def _bias(self, q, qd):
        return self._inverse_dynamics(q, qd, np.zeros(self.robot.n))

    def _mass_matrix(self, q):
        (q_,) = self._lists(np.asarray(q) + self._offset)
        M = np.asarray(self.p.calculateMassMatrix(self.body, q_, physicsClientId=self.client))
        return M[np.ix_(self._index, self._index)]

