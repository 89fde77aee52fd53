"""Published figures as a reference engine.

Figures live as data in ``reference/published/<model>.toml``, each a state, the
printed vector (digits as printed) and its source. They are matched to a robot by
its name, so any copy of ``models/puma560.toml`` is checked against Corke's
numbers. A figure holds for one gravity in the base frame (``gravity_base``,
default (0, 0, -9.81)): gravity off, or the base mounted upside down, are other
figures; it answers only for a robot with that gravity. At any other state the engine raises
Unsupported, naming the states that do have figures.
"""

from __future__ import annotations

import tomllib
from importlib import resources

import numpy as np

from .base import DYNAMICS, PARSING, Engine, Instance, Unsupported

# A figure matches a state or a robot setting to this: the states are typed with 16
# digits (pi/4 as 0.7853981633974483).
MATCH = 1e-12


def figures(model: str) -> list:
    """The published figures of a model (empty when none are stored)."""
    entry = resources.files("reference") / "published" / f"{model}.toml"
    if not entry.is_file():
        return []
    doc = tomllib.loads(entry.read_text())
    return doc["figures"]


class PublishedEngine(Engine):
    name = "published"
    modes = ("native",)
    witnesses = {"native": frozenset({PARSING, DYNAMICS})}     # figures printed by others
    decisive = True          # a figure nedyn misses is nedyn's failure, whatever else agrees
    own_states = True        # answers only at the printed states
    quantities = frozenset({"inverse_dynamics", "gravity"})
    budget = 5e-7
    budget_reason = ("figures are printed with 7 significant digits: half a unit in the 7th digit, "
                     "relative to max(1, |u|)")
    compared_with = "robot"

    @property
    def version(self) -> str:
        return "stored figures"

    def refusal(self, robot, mode):
        if robot.floating:
            return "the published figures are of robots with their base fixed"
        if not figures(robot.name):
            return f"no published figures are stored for {robot.name!r}"
        return super().refusal(robot, mode)

    def _open(self, robot, mode):
        return PublishedInstance(self, robot, mode, figures(robot.name))


class PublishedInstance(Instance):
    def __init__(self, engine, robot, mode, found):
        super().__init__(engine, robot, mode)
        self.figures = [f for f in found if self._applies(f)]

    def _applies(self, figure) -> bool:
        """Whether the robot has the gravity (in its base frame) the figure was printed for."""
        gravity = np.asarray(figure.get("gravity_base", (0.0, 0.0, -9.81)))
        return np.abs(self.robot.gravity_base - gravity).max() <= MATCH

    def states(self, quantity: str) -> list:
        """The states with a figure of quantity: dicts of q (and qd, qdd) arrays."""
        keys = ("q", "qd", "qdd") if quantity == "inverse_dynamics" else ("q",)
        return [{k: np.array(f[k], dtype=float) for k in keys}
                for f in self.figures if f["quantity"] == quantity]

    def states_for(self, quantity: str, sampled):
        """The printed states of quantity (velocities and accelerations zero where the
        figure has none); Unsupported when none is stored."""
        found = self.states(quantity) if quantity in self.engine.quantities else []
        if not found:
            raise Unsupported(f"no published figure of {quantity.replace('_', ' ')} for {self.robot.name!r}")
        n, zeros = self.robot.n, np.zeros(self.robot.n)
        return type(sampled)(tuple(f"published figure #{k}" for k in range(len(found))),
                             np.array([f["q"] for f in found]), np.array([f.get("qd", zeros) for f in found]),
                             np.array([f.get("qdd", zeros) for f in found]), np.zeros((len(found), n)))

    def _lookup(self, quantity: str, **state):
        for f in self.figures:
            if f["quantity"] == quantity and all(
                    np.abs(np.asarray(f[k]) - v).max() <= MATCH for k, v in state.items()):
                return np.array([float(x) for x in f["value"]])
        where = "; ".join(f"q = {s['q'].tolist()}" for s in self.states(quantity)) or "none"
        raise Unsupported(f"no published figure of {quantity.replace('_', ' ')} for {self.robot.name!r} "
                          f"at this state (figures at: {where})")

    def _inverse_dynamics(self, q, qd, qdd):
        return self._lookup("inverse_dynamics", q=q, qd=qd, qdd=qdd)

    def _gravity(self, q):
        return self._lookup("gravity", q=q)
