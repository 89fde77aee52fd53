"""The quantities of the dynamic model, by the one name each has everywhere.

Every quantity nedyn computes and the harness compares is one row here: its name (used
by ``nedyn eval``, in the JSON records, in the report and as the method a reference
engine answers it with), the nedyn function that computes it, the state arrays it takes
and a one-line description. Function names and quantity names differ where the
lecture's name of the function is kept (``nedyn.ne`` computes ``inverse_dynamics``,
``nedyn.inertia`` the ``mass_matrix``, ``nedyn.accel`` the ``forward_dynamics``); the
README maps both to Pinocchio's and the toolbox's names.

    >>> from nedyn.quantities import QUANTITIES
    >>> QUANTITIES["mass_matrix"].evaluate(robot, q=q)     # nedyn.inertia(robot, q)
"""

from __future__ import annotations

import dataclasses
from types import MappingProxyType
from typing import Callable

from . import dynamics, factorisation, frames, operational, simulation

#: the state arrays a quantity can take, each shape (..., n): positions, velocities,
#: accelerations and joint forces
INPUTS = ("q", "qd", "qdd", "u")


@dataclasses.dataclass(frozen=True)
class Quantity:
    """One term of the dynamic model."""

    name: str                # the one name: CLI, JSON, report, engine method
    function: Callable       # nedyn's: function(robot, *inputs)
    inputs: tuple            # names from INPUTS, in the function's order
    description: str         # one line, for the CLI and the report
    #: what the entries of one state's value are: "dofs" (nv), "dof pairs" (nv, nv),
    #: "twist" (6: linear, angular), "twist by dofs" (6, nv) or "twist pairs" (6, 6)
    entries: str = "dofs"
    #: the quantity whose inverse this is (forward dynamics inverts the inverse dynamics,
    #: the Cartesian inertia ``nedyn.inverse_cartesian_inertia``): an answer is then judged
    #: against nedyn's value of that one (``reference.check.inverses``), and where it is
    #: singular there is no answer to judge
    inverse_of: str | None = None

    @property
    def matrix(self) -> bool:
        """(..., nv, nv) rather than (..., nv)."""
        return self.entries == "dof pairs"

    @property
    def function_name(self) -> str:
        """The name of the public nedyn function, ``nedyn.<function_name>``."""
        return getattr(self.function, "public_name", self.function.__name__)

    @property
    def call(self) -> str:
        """How a user calls it: ``nedyn.inertia``, ``nedyn.coriolis_matrix(..., method="christoffel")``."""
        return f"nedyn.{self.function_name}" + getattr(self.function, "public_call", "")

    def evaluate(self, robot, **states):
        """nedyn's value at the states (arrays named as in ``inputs``; others are ignored)."""
        return self.function(robot, *(states[k] for k in self.inputs))


def _christoffel(robot, q, qd):
    return factorisation.coriolis_matrix(robot, q, qd, method="christoffel")


_christoffel.public_name, _christoffel.public_call = "coriolis_matrix", '(..., method="christoffel")'

_TABLE = (
    Quantity("inverse_dynamics", dynamics.ne, ("q", "qd", "qdd"),
             "complete inverse dynamics u = M qdd + c + g + F(qd)"),
    Quantity("gravity", dynamics.gravity, ("q",), "gravity term g(q)"),
    Quantity("coriolis", dynamics.coriolis, ("q", "qd"), "Coriolis and centrifugal term c(q, qd)"),
    Quantity("mass_matrix", dynamics.inertia, ("q",), "inertia matrix M(q)", entries="dof pairs"),
    Quantity("momentum", dynamics.momentum, ("q", "qd"), "generalised momentum p = M(q) qd"),
    Quantity("forward_dynamics", simulation.accel, ("q", "qd", "u"), "forward dynamics qdd = M^-1 (u - n(q, qd))",
             inverse_of="inverse_dynamics"),
    Quantity("coriolis_matrix", _christoffel, ("q", "qd"),
             "the Christoffel Coriolis matrix C(q, qd), C qd = c (Kawasaki's formula)", entries="dof pairs"),
    Quantity("jacobian", frames.jacobian, ("q",),
             "geometric Jacobian J(q) of a frame (default the end effector), rows (v, w), world axes",
             entries="twist by dofs"),
    Quantity("frame_acceleration_bias", frames.frame_acceleration_bias, ("q", "qd"),
             "Jdot qd of a frame (default the end effector), world axes: its classical acceleration at qdd = 0",
             entries="twist"),
    Quantity("cartesian_inertia", operational.cartesian_inertia, ("q",),
             "the Cartesian inertia (J M^-1 J^T)^-1 of a frame (default the end effector), world axes, 6 x 6",
             entries="twist pairs", inverse_of="inverse_cartesian_inertia"),
)

#: name -> Quantity, in the order above
QUANTITIES = MappingProxyType({q.name: q for q in _TABLE})


#: the rest of a named frame's kinematics (``nedyn.frames``, ``nedyn.operational``), for
#: ``nedyn eval``; the harness compares the table above
FRAME_QUANTITIES = MappingProxyType({q.name: q for q in (
    Quantity("jacobian_dot", frames.jacobian_dot, ("q", "qd"), "the Jacobian's time derivative Jdot(q, qd)"),
    Quantity("frame_pose", frames.frame_pose, ("q",), "the frame's pose in the world, 4 x 4"),
    Quantity("frame_velocity", frames.frame_velocity, ("q", "qd"), "the frame's velocity J qd: (v, w)"),
)})
#: the quantities that take frame=NAME (default the end effector)
FRAMED = frozenset({"jacobian", "frame_acceleration_bias", "cartesian_inertia", *FRAME_QUANTITIES})
#: those that also take expressed="world" | "frame"
EXPRESSED = frozenset({"jacobian", "jacobian_dot", "frame_velocity"})


def by_name(name: str) -> Quantity:
    """The quantity called name (either table), or by its nedyn function's name (``ne``,
    ``inertia``, ``accel``)."""
    for table in (QUANTITIES, FRAME_QUANTITIES):
        if name in table:
            return table[name]
    for q in _TABLE:
        if q.function_name == name:
            return q
    raise ValueError(f"unknown quantity {name!r} (quantities: {', '.join([*QUANTITIES, *FRAME_QUANTITIES])})")
