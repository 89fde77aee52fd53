"""robotics-toolbox-python (``pip install roboticstoolbox-python``) as a reference engine.

The toolbox is the independent reading of a DH table: the adapter reads the robot's
DH file itself (tomllib, not nedyn's reader) and builds a ``DHRobot`` of
``RevoluteDH``/``PrismaticDH`` links (``RevoluteMDH``/``PrismaticMDH`` for modified
DH), so a DH-convention bug in nedyn shows up here and nowhere else: the URDF
engines can only be fed nedyn's own interpretation. A robot built in code from a
DHTable (no file) is read from that table instead, which is then no independent
reading.

Traps handled (each with a test in tests/engines/test_engine_traps.py that fails without it):

- ``rne`` includes the motor inertia G^2 Jm and friction G^2 B qd + |G| Tc (Tc[0]
  for qd > 0), exactly as nedyn: answers are compared with the robot itself. A robot
  nedyn has stripped (``without_friction``, ``rigid_body``) is stripped here alike.
- ``inertia`` includes G^2 Jm; ``coriolis`` is the Christoffel C with friction off;
  ``accel`` includes friction. The bias c + g comes from the robot without friction.
- The base pose and the world gravity are the robot's (the toolbox turns gravity
  into the base frame as nedyn does).
- Its URDF robots ignore link rotational inertia: URDF robots are Unsupported.
"""

from __future__ import annotations

import numpy as np

from nedyn.quantities import QUANTITIES

from .base import DYNAMICS, DYNAMICS_QUANTITIES, PARSING, Ablation, Engine, Instance, Unsupported
from .dh_text import dh_rows, has_dh_table


def _link(rtb, convention: str, row: dict):
    prismatic = row["type"] == "prismatic"
    cls = {("standard", False): rtb.RevoluteDH, ("standard", True): rtb.PrismaticDH,
           ("modified", False): rtb.RevoluteMDH, ("modified", True): rtb.PrismaticMDH}[convention, prismatic]
    constant = {"theta": row.get("theta", 0.0)} if prismatic else {"d": row.get("d", 0.0)}
    limits = row.get("limits")
    return cls(a=row["a"], alpha=row["alpha"], offset=row.get("offset", 0.0), m=row["mass"],
               r=list(row["com"]), I=np.array(row["inertia"], dtype=float),
               Jm=row.get("motor_inertia", 0.0), G=row.get("gear_ratio", 1.0), B=row.get("viscous", 0.0),
               Tc=list(row.get("coulomb", (0.0, 0.0))), qlim=list(limits) if limits else None, **constant)


def toolbox_robot(robot):
    """The toolbox's ``DHRobot`` of the robot's DH rows (its file, read here with tomllib),
    with the robot's base pose and world gravity; motor inertia off where nedyn's robot
    has none (``rigid_body``). A robot from ``DHRobot.nofriction()`` keeps a stale
    ``ee_links`` (a copy of the last link that is not in its ``links``), so its
    ``payload()`` changes nothing: this one is built from its links, as a user builds it."""
    convention, rows, _ = dh_rows(robot)
    import roboticstoolbox as rtb
    from spatialmath import SE3

    links = [_link(rtb, convention, row) for row in rows]
    if not np.any(robot.motor_inertia):
        for link in links:
            link.Jm = 0.0
    model = rtb.DHRobot(links, name=robot.name)
    model.base = SE3(np.array(robot.base), check=False)
    model.gravity = np.array(robot.gravity, dtype=float)
    return model


class RtbEngine(Engine):
    name = "rtb"
    package = "roboticstoolbox-python"
    preload = ("roboticstoolbox", "spatialmath")
    requires = ("roboticstoolbox", "spatialmath")
    modes = ("native",)
    witnesses = {"native": frozenset({PARSING, DYNAMICS})}     # it reads the DH file itself
    quantities = frozenset(QUANTITIES)          # every one
    budget = 1e-12
    budget_reason = "double precision and the same recursion (Corke's rne) on the same numbers"
    compared_with = "robot"

    def __init__(self, python: bool = False):
        self.python = python        # rne_python (pure Python) instead of the C rne (_frne_c)

    def ablations(self, robot, mode):
        """The C rne's known fault (engines.md): a prismatic first joint makes it add the
        base-frame gravity into a variable later joints reuse."""
        if self.python or robot.joint_types[0] != "prismatic":
            return []
        g = ", ".join(f"{x:.3g}" for x in robot.gravity_base)
        return [Ablation(f"the toolbox's C rne is wrong when joint 1 ({robot.joint_names[0]!r}) is prismatic: it "
                         f"adds the base-frame gravity ({g}) into a variable later joints reuse (its Python path "
                         "rne_python agrees)", {"python": True}, mode, None, "engine")]

    def refusal(self, robot, mode):
        if robot.floating:
            return "robotics-toolbox-python's DHRobot has a fixed base: no floating-base dynamics"
        if not has_dh_table(robot):
            return "robotics-toolbox-python is used for DH robots only: its URDF robots ignore link rotational inertia"
        return super().refusal(robot, mode)

    def _open(self, robot, mode):
        model = toolbox_robot(robot)
        if not (np.any(robot.viscous) or np.any(robot.coulomb)):       # nedyn stripped it: so here
            base, gravity = model.base, model.gravity
            model = model.nofriction(coulomb=True, viscous=True)
            model.base, model.gravity = base, gravity
        rigid = model.nofriction(coulomb=True, viscous=True)
        rigid.base, rigid.gravity = model.base, model.gravity
        return (RtbPythonInstance if self.python else RtbInstance)(self, robot, mode, model, rigid)


class RtbPythonEngine(RtbEngine):
    """The toolbox's other path: rne_python, and what is built on it (gravity, bias, accel),
    a second witness with the same reading of the DH file; where the two paths disagree,
    that is a toolbox finding."""

    name = "rtb_python"
    budget_reason = "double precision and the same recursion (Corke's rne_python) on the same numbers"
    # jacob0 and jacob0_dot have one path in the toolbox: the rtb engine answers them, once
    quantities = DYNAMICS_QUANTITIES

    def __init__(self, python: bool = True):
        super().__init__(python=True)


class RtbInstance(Instance):
    """The toolbox's default path: its C rne (``_frne_c``), behind rne, gravload and accel."""

    def __init__(self, engine, robot, mode, model, without_friction):
        super().__init__(engine, robot, mode)
        if model.n != robot.n:
            raise Unsupported(f"the toolbox reads {model.n} joints in {robot.path}, nedyn {robot.n}")
        self.model, self.without_friction = model, without_friction

    def _rne(self, model, q, qd, qdd):
        return np.asarray(model.rne(q, qd, qdd), dtype=float)

    def _inverse_dynamics(self, q, qd, qdd):
        return self._rne(self.model, q, qd, qdd)

    def _gravity(self, q):
        return np.asarray(self.model.gravload(q), dtype=float)

    def _bias(self, q, qd):
        return self._rne(self.without_friction, q, qd, np.zeros(self.robot.n))

    def _mass_matrix(self, q):
        return np.asarray(self.model.inertia(q), dtype=float)

    def _forward_dynamics(self, q, qd, u):
        return np.asarray(self.model.accel(q, qd, u), dtype=float)

    def _coriolis_matrix(self, q, qd):
        return np.asarray(self.model.coriolis(q, qd), dtype=float)

    def _jacobian(self, q):
        """jacob0: the last link's frame (nedyn's end effector of a DH robot), base and world axes."""
        return np.asarray(self.model.jacob0(q), dtype=float).reshape(6, self.robot.n)

    def _cartesian_inertia(self, q):
        """inertia_x(q, representation=None): J^-T M J^-1 with jacob0 and M with G^2 Jm;
        nan where J is singular."""
        if self.robot.n != 6:
            raise Unsupported(f"the toolbox's inertia_x is J^-T M J^-1, defined for six joints ({self.robot.name!r} "
                              f"has {self.robot.n}); the pseudo-inverse it falls back on, pinv(J)^T M pinv(J), is "
                              "not (J M^-1 J^T)^-1")
        try:
            return np.asarray(self.model.inertia_x(q, representation=None), dtype=float)
        except np.linalg.LinAlgError:
            return np.full((6, 6), np.nan)

    def _frame_acceleration_bias(self, q, qd):
        J_dot = np.asarray(self.model.jacob0_dot(q, qd), dtype=float).reshape(6, self.robot.n)
        return J_dot @ np.asarray(qd, dtype=float)


class RtbPythonInstance(RtbInstance):
    """rne_python for everything: M column by column (NE_0(q, 0, e_i), motor inertia
    included), gravity, bias and accel from it; the Christoffel C is the toolbox's own."""

    def _rne(self, model, q, qd, qdd):
        return np.asarray(model.rne_python(q, qd, qdd), dtype=float)

    def _c(self, q, qd):
        """c(q, qd) from rne_python: no gravity, no friction, no acceleration."""
        zero = np.zeros(self.robot.n)
        return np.asarray(self.without_friction.rne_python(q, qd, zero, gravity=[0.0, 0.0, 0.0]), dtype=float)

    def _mass_matrix(self, q):
        n, zero = self.robot.n, np.zeros(self.robot.n)
        return np.column_stack([np.asarray(self.without_friction.rne_python(q, zero, e, gravity=[0.0, 0.0, 0.0]),
                                           dtype=float) for e in np.eye(n)])

    def _coriolis_matrix(self, q, qd):
        """The Christoffel C by Kawasaki's formula over rne_python (the toolbox's own coriolis
        is built on its C path): column i = 1/2 (c(qd + e_i) - c(qd) - c(e_i))."""
        c_qd = self._c(q, qd)
        return np.column_stack([0.5 * (self._c(q, qd + e) - c_qd - self._c(q, e)) for e in np.eye(self.robot.n)])

    def _gravity(self, q):
        zero = np.zeros(self.robot.n)
        return np.asarray(self.without_friction.rne_python(q, zero, zero), dtype=float)

    def _forward_dynamics(self, q, qd, u):
        return np.linalg.solve(self._mass_matrix(q), u - self._rne(self.model, q, qd, np.zeros(self.robot.n)))
