"""A record: the outcome of one comparison of a quantity of one model between nedyn and
one engine in one mode, over the sampled states, and the errors it carries."""

from __future__ import annotations

import dataclasses

import numpy as np

from nedyn.frames import TWIST

#: the evidence key of a quantity the model does not define (no witness can answer it)
UNDEFINED = "undefined"


@dataclasses.dataclass
class Record:
    """The outcome of one comparison (see the README for the fields)."""

    model: str
    engine: str
    mode: str
    quantity: str
    max_abs_err: float | None = None
    max_rel_err: float | None = None
    worst_state: str | None = None
    worst_joint: str | None = None
    status: str = "agree"
    cause: str | None = None
    evidence: dict | None = None
    budget: float | None = None
    compared_with: str | None = None
    error_by_joint: list | None = None      # worst scaled error of each joint, over the states
    error_by_state: list | None = None      # worst scaled error of each state, over the joints
    #: what the engine says nedyn is off by (kept for the verdict, not written to the JSON)
    deviation: "Deviation | None" = dataclasses.field(default=None, repr=False, compare=False)

    @property
    def key(self) -> str:
        return f"{self.model}/{self.engine}/{self.mode}/{self.quantity}"

    @property
    def disagrees(self) -> bool:
        """Past the budget, or not a number: a NaN error is never an agreement."""
        return self.max_rel_err is not None and not self.max_rel_err <= self.budget


@dataclasses.dataclass(frozen=True)
class Deviation:
    """An engine's answer less nedyn's, state by state: what the engine says nedyn is off by.
    Two witnesses that say nedyn is off by the same amount agree with each other, even when
    they are compared with different nedyn variants (friction modelled or not).

    labels (k,) the states; diff (k, m) the engine's answer less nedyn's (for forward
    dynamics: the engine's qdd put through nedyn's equations of motion, less u), in the
    quantity's units; scale (k,) what errors are relative to at each state."""

    labels: tuple
    diff: np.ndarray
    scale: np.ndarray

    def distance(self, other: "Deviation") -> float | None:
        """The worst scaled difference between the two engines' answers, over the states
        both answered; None when they share no state (a published figure's own states)."""
        mine = {label: k for k, label in enumerate(self.labels)}
        common = [(mine[label], j) for j, label in enumerate(other.labels) if label in mine]
        if not common or self.diff.shape[1:] != other.diff.shape[1:]:
            return None
        a, b = (np.array(k) for k in zip(*common))
        scale = np.maximum(self.scale[a], other.scale[b])
        return float((np.abs(self.diff[a] - other.diff[b]).max(axis=1) / scale).max())


def entry_name(flat: int, names, entries: str) -> str:
    """The name of entry flat of one state's value, its entries being ``Quantity.entries``
    over the coordinates names: "q2", "q2, q3", "vz", "vz, wx" or "vz, q2"."""
    n = len(names)
    if entries == "dofs":
        return names[flat]
    if entries == "dof pairs":
        return f"{names[flat // n]}, {names[flat % n]}"
    if entries == "twist":
        return TWIST[flat]
    if entries == "twist pairs":
        return f"{TWIST[flat // 6]}, {TWIST[flat % 6]}"
    return f"{TWIST[flat // n]}, {names[flat % n]}"         # "twist by dofs"


def by_dof(scaled: np.ndarray, n: int, entries: str):
    """Each coordinate's worst scaled error (its row and column for a matrix), or None when
    the entries are not per coordinate (a twist, a 6 x 6 Cartesian matrix)."""
    if entries == "dofs":
        return scaled
    if entries == "dof pairs":
        square = scaled.reshape(n, n)
        return np.maximum(square.max(axis=0), square.max(axis=1))
    if entries == "twist by dofs":
        return scaled.reshape(6, n).max(axis=0)
    return None


def not_finite(record: "Record", who: str, values, s, joint_names, entries: str = "dofs") -> "Record":
    """The record of a comparison in which nedyn's answer (who = "nedyn") or the engine's
    (who = "engine") is not finite: never an agreement, and nothing to diagnose."""
    finite = np.isfinite(np.asarray(values).reshape(len(s.labels), -1))
    bad = np.flatnonzero(~finite.all(axis=1))
    states = [s.labels[k] for k in bad]
    column = int(np.flatnonzero(~finite[bad[0]])[0])
    joint = entry_name(column, joint_names, entries)
    side = "nedyn's" if who == "nedyn" else f"{record.engine}'s"
    return dataclasses.replace(record, max_rel_err=float("nan"), max_abs_err=float("nan"), worst_state=states[0],
                               worst_joint=joint,
                               cause=f"{side} answer is not finite (nan or inf) at {len(states)} of "
                                     f"{len(s.labels)} states, first at {states[0]}",
                               evidence={"not finite": who, "explains": "engine" if who == "engine" else "nedyn"})


def errors(answer: np.ndarray, reference: np.ndarray, s, joint_names, entries: str = "dofs") -> dict:
    """Worst absolute and scaled errors |answer - reference| / max(1, |reference|) over the
    states s, and where they occur (entries: ``Quantity.entries``)."""
    diff = np.abs(answer - reference).reshape(len(s.labels), -1)
    scale = np.maximum(1.0, np.abs(reference).reshape(len(s.labels), -1).max(axis=1))
    rel = diff.max(axis=1) / scale
    k = int(np.argmax(rel))
    flat = int(np.argmax(diff[k]))
    joint = entry_name(flat, joint_names, entries)
    by_joint = by_dof((diff / scale[:, None]).max(axis=0), len(joint_names), entries)
    return {"max_abs_err": float(diff.max()), "max_rel_err": float(rel.max()),
            "worst_state": s.labels[k], "worst_joint": joint,
            "error_by_joint": None if by_joint is None else [float(x) for x in by_joint],
            "error_by_state": [float(x) for x in rel],
            "deviation": Deviation(tuple(s.labels), (answer - reference).reshape(len(s.labels), -1), scale)}
