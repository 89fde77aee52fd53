"""The common interface of the reference engines.

An Engine declares, as class attributes, everything the harness needs to know of it:
its name, the package whose version it reports, the modules to import before the
harness forks, its loading modes and what each of them independently witnesses, the
quantities it answers (names of ``nedyn.quantities``), an error budget with its reason,
the nedyn variant its answers are compared with, and the ablations that can explain a
disagreement. ``load(robot, mode)`` returns an Instance.

An Instance answers for arrays shaped (..., n) in nedyn's joint order and coordinates,
one method per quantity, named as the quantity, and says which variant of the nedyn
robot its answers are to be compared with (``compared_robot``): engines that model no
friction are compared with ``robot.without_friction()``, those that model no motor
inertia either with ``robot.rigid_body()``.

Subclasses implement one state at a time (``_inverse_dynamics(q, qd, qdd)``, ``_bias(q,
qd)`` for c + g, ..., arrays of shape (n,)); the base class checks and broadcasts the
inputs with nedyn's own rules and loops over the samples. ``coriolis`` is the engine's
bias less its gravity, ``momentum`` its M qd, unless an adapter says otherwise.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from nedyn import states as state_arrays
from nedyn.quantities import FRAMED, QUANTITIES

#: the quantities of a frame's kinematics (the end effector's), and the joint-space dynamics
FRAME_KINEMATICS = FRAMED & frozenset(QUANTITIES)
DYNAMICS_QUANTITIES = frozenset(QUANTITIES) - FRAME_KINEMATICS

#: what a loading mode can witness independently of nedyn: its reading of the file
#: ("parsing": the engine read the file itself) and its algorithms ("dynamics")
PARSING, DYNAMICS = "parsing", "dynamics"


class Unsupported(Exception):
    """The engine cannot answer this question; the message says why, for a user."""


class Ablation(NamedTuple):
    """A suspected cause of a disagreement, tested by rebuilding the engine with one
    convention changed: if the disagreement vanishes, this is its cause."""

    cause: str               # the sentence the record carries
    options: dict            # keyword arguments of the engine class
    mode: str | None         # the mode to rebuild in (None: the same mode)
    #: compare with this nedyn variant instead: a name (``Engine.compared_with``), or a
    #: function robot -> Robot (nedyn's reading of the file as the engine changed it)
    variant: object
    explains: str            # "engine" (a convention of the engine) or "reading" (the readings differ)
    #: the quantities it can explain (None: any): a cause in one algorithm of the engine
    #: must not excuse a disagreement elsewhere that the same rebuild happens to remove
    quantities: frozenset | None = None


class Engine:
    """A reference engine: subclasses set the class attributes and ``_open``."""

    name = ""
    #: the distribution whose version is reported, or None (stored figures)
    package: str | None = None
    #: modules the engine needs: one that cannot be imported is a broken installation
    requires: tuple = ()
    #: modules imported before the harness forks its engine processes
    preload: tuple = ()
    modes = ("native", "canonical")
    #: mode -> what it independently witnesses (PARSING, DYNAMICS): a canonical build is
    #: made from nedyn's Robot, so it shares nedyn's reading of the file
    witnesses = {"native": frozenset({PARSING, DYNAMICS}), "canonical": frozenset({DYNAMICS})}
    quantities = frozenset()
    budget = 1e-12
    budget_reason = ""
    #: which nedyn variant the engine's answers correspond to: "robot",
    #: "without_friction", "viscous_only" (Coulomb friction removed) or "rigid_body"
    compared_with = "without_friction"
    #: a disagreement with this engine fails nedyn whatever else agrees (published figures)
    decisive = False
    #: the engine answers at states of its own (``Instance.states_for``), not the sampled ones
    own_states = False
    #: quantities the engine does not expose but the adapter derives from what it does
    #: (quantity -> how), labelled so in each record's evidence
    derived: dict = {}

    @property
    def version(self) -> str:
        """The installed version of the engine's package."""
        import importlib.metadata
        return importlib.metadata.version(self.package)

    @classmethod
    def import_problem(cls) -> str | None:
        """Why the engine's modules cannot be imported ("ModuleNotFoundError: ..."), or None."""
        import importlib

        from .silence import silenced

        for module in cls.requires:
            try:
                with silenced():            # PyBullet prints its build time on import
                    importlib.import_module(module)
            except Exception as e:          # a broken installation raises anything: OSError, ImportError, ...
                return f"{type(e).__name__}: {e}"
        return None

    def ablations(self, robot, mode: str) -> list:
        """This engine's own suspected causes (Ablation) for a disagreement on robot in mode,
        found from the robot and its file (naming the links or joints), most specific first."""
        return []

    def refusal(self, robot, mode: str) -> str | None:
        """Why the engine cannot represent robot in mode, when the robot alone says so (a
        floating base it has no joint for, a URDF where it reads DH tables), else None.
        Decided without the engine's state or files: the harness asks it in its main
        process and forks no engine process for a refusal. Subclasses extend it; refusals
        that need the engine's own reading of the file stay in ``_open``."""
        if mode not in self.modes:
            return f"{self.name} has no {mode!r} mode (modes: {', '.join(self.modes)})"
        return None

    def load(self, robot, mode: str = "native") -> "Instance":
        """Load a nedyn Robot into the engine. Raises Unsupported with the reason
        when the engine cannot represent it in that mode (``refusal``, then ``_open``)."""
        reason = self.refusal(robot, mode)
        if reason is not None:
            raise Unsupported(reason)
        return self._open(robot, mode)

    def _open(self, robot, mode: str) -> "Instance":
        raise NotImplementedError


_VARIANTS = {
    "robot": lambda robot: robot,
    "without_friction": lambda robot: robot.without_friction(),
    "viscous_only": lambda robot: dataclasses.replace(robot, coulomb=np.zeros((robot.n, 2))),
    "rigid_body": lambda robot: robot.rigid_body(),
}


def variant(robot, name):
    """The nedyn variant of robot called name (see ``Engine.compared_with``), or made by
    name when it is a function robot -> Robot."""
    return name(robot) if callable(name) else _VARIANTS[name](robot)


class Instance:
    """A robot loaded into an engine. Use as a context manager, or call close()."""

    def __init__(self, engine: Engine, robot, mode: str):
        self.engine, self.robot, self.mode = engine, robot, mode
        self.compared_robot = variant(robot, engine.compared_with)
        #: how this build differs from the engine's own way, if it does (a derived witness)
        self.note = None
        #: why this build shares nedyn's reading of the file, if it does: its records then
        #: witness nedyn's algorithms only (``reference.check.verdict.witnesses_parsing``)
        self.shared_reading = None

    # -- lifetime ------------------------------------------------------------

    def close(self) -> None:
        """Release the engine's resources (idempotent)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- the questions -------------------------------------------------------

    def answer(self, quantity: str, states):
        """The engine's value of a quantity at the states (anything with the arrays the
        quantity takes as attributes: q, qd, qdd, u, each (k, n))."""
        return getattr(self, quantity)(*(getattr(states, k) for k in QUANTITIES[quantity].inputs))

    def states_for(self, quantity: str, sampled):
        """The states to ask the quantity at: the sampled ones (engines with ``own_states``
        return theirs, or raise Unsupported when they have none)."""
        return sampled

    def inverse_dynamics(self, q, qd, qdd):
        """u = M qdd + c + g (+ whatever the engine models), shape (..., n)."""
        return self._batched("inverse_dynamics", q=q, qd=qd, qdd=qdd)

    def gravity(self, q):
        """g(q), shape (..., n)."""
        return self._batched("gravity", q=q)

    def bias(self, q, qd):
        """c(q, qd) + g(q), shape (..., n): what engines compute (nonLinearEffects, qfrc_bias)."""
        return self._batched("coriolis", q=q, qd=qd, method="_bias")

    def coriolis(self, q, qd):
        """c(q, qd): the engine's bias less its gravity, shape (..., n)."""
        return self.bias(q, qd) - self.gravity(q)

    def mass_matrix(self, q):
        """M(q), shape (..., n, n)."""
        return self._batched("mass_matrix", q=q)

    def momentum(self, q, qd):
        """p = M(q) qd, shape (..., n)."""
        return self._batched("momentum", q=q, qd=qd)

    def forward_dynamics(self, q, qd, u):
        """qdd for joint forces u, shape (..., n)."""
        return self._batched("forward_dynamics", q=q, qd=qd, u=u)

    def coriolis_matrix(self, q, qd):
        """The Christoffel Coriolis matrix C(q, qd), C qd = c, shape (..., n, n)."""
        return self._batched("coriolis_matrix", q=q, qd=qd)

    def jacobian(self, q):
        """The end-effector frame's geometric Jacobian (``robot.ee_frame``), rows (v, w),
        world axes, shape (..., 6, nv)."""
        return self._batched("jacobian", q=q)

    def frame_acceleration_bias(self, q, qd):
        """Jdot qd of the end-effector frame, world axes (its classical acceleration at
        qdd = 0), shape (..., 6)."""
        return self._batched("frame_acceleration_bias", q=q, qd=qd)

    def cartesian_inertia(self, q):
        """The end-effector frame's Cartesian inertia (J M^-1 J^T)^-1, world axes, shape
        (..., 6, 6); nan where the engine's J M^-1 J^T is singular."""
        return self._batched("cartesian_inertia", q=q)

    def _batched(self, quantity: str, method: str | None = None, **arrays):
        """Check the quantity is answered, broadcast the arrays and ask state by state."""
        if quantity not in self.engine.quantities:
            raise Unsupported(self.unsupported_reason(quantity))
        lead, flat = state_arrays.broadcast(self.robot, **arrays)
        one = getattr(self, method or f"_{quantity}")
        out = np.array([one(*sample) for sample in zip(*flat)], dtype=float)
        return out.reshape(lead + out.shape[1:])

    def unsupported_reason(self, quantity: str) -> str:
        """Why the engine does not answer quantity (adapters say more where they can)."""
        if quantity == "coriolis_matrix":
            return f"{self.engine.name} has no Christoffel Coriolis matrix"
        if quantity in FRAME_KINEMATICS:
            return (f"the {self.engine.name} adapter answers the joint-space dynamics only, no frame kinematics "
                    "(Jacobian, Jdot qd, Cartesian inertia)")
        return f"{self.engine.name} has no {quantity.replace('_', ' ')}"

    # defaults derived from other answers of the same engine
    def _momentum(self, q, qd):
        return self._mass_matrix(q) @ qd

    def _forward_dynamics(self, q, qd, u):
        """qdd = M^-1 (u - bias) from the engine's own mass matrix and bias forces (a witness
        derived from them: ``Engine.derived``); nan where the engine's M is singular (an
        answer that is not finite, at the states where nedyn's M is not)."""
        try:
            return np.linalg.solve(self._mass_matrix(q), u - self._bias(q, qd))
        except np.linalg.LinAlgError:
            return np.full(self.robot.nv, np.nan)

    def _cartesian_inertia(self, q):
        """(J M^-1 J^T)^-1 from the engine's own Jacobian and mass matrix, inverted by numpy
        (a witness derived from them: ``Engine.derived``); nan where the engine's M or
        J M^-1 J^T is singular."""
        J = self._jacobian(q)
        try:
            return np.linalg.inv(J @ np.linalg.solve(self._mass_matrix(q), J.T))
        except np.linalg.LinAlgError:
            return np.full((6, 6), np.nan)

    def _coriolis_matrix(self, q, qd):
        """The Christoffel C by Kawasaki's formula over the engine's own c = bias - gravity:
        column i = 1/2 (c(qd + e_i) - c(qd) - c(e_i)) (a witness derived from the engine's
        bias forces: ``Engine.derived``). Not with a floating base: its velocity is a body
        twist, not the rate of coordinates, and the polarisation gives no C with Mdot - 2C skew."""
        if self.robot.floating:
            raise Unsupported(f"{self.engine.name} exposes no Coriolis matrix, and Kawasaki's polarisation of its "
                              "bias forces is no Christoffel matrix with a floating base (a body twist is not the "
                              "rate of coordinates)")
        gravity = self._gravity(q)

        def c(v):
            return self._bias(q, v) - gravity

        c_qd = c(qd)
        return np.column_stack([0.5 * (c(qd + e) - c_qd - c(e)) for e in np.eye(self.robot.nv)])
