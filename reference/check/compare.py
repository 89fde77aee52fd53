"""One comparison, one record: a quantity of one model asked of nedyn and of one engine
in one mode, over the sampled states. The quantities are the table of
``nedyn.quantities``: its names, nedyn's functions and their inputs."""

from __future__ import annotations

import dataclasses

import numpy as np

import nedyn
from nedyn.frames import TWIST
from nedyn.quantities import QUANTITIES

from ..base import Unsupported

#: the evidence key of a quantity the model does not define (no witness can answer it)
UNDEFINED = "undefined"
# nedyn's own identities, checked without an engine (engine "nedyn", mode "identity")
IDENTITY_ENGINE, IDENTITY_MODE = "nedyn", "identity"
SELF_CHECKS = ("S_qd_equals_c", "Mdot_minus_2S_skew", "JT_w_equals_ne_wrench", "J_qd_equals_pose_rate",
               "Jdot_equals_J_rate")
#: the complex step of the frame identities
_STEP = 1e-20
# both are rounding of double-precision sums, as for the double-precision engines
IDENTITY_BUDGET = 1e-12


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
    over the coordinates names: "q2", "q2, q3", "vz" or "vz, q2"."""
    n = len(names)
    if entries == "dofs":
        return names[flat]
    if entries == "dof pairs":
        return f"{names[flat // n]}, {names[flat % n]}"
    if entries == "twist":
        return TWIST[flat]
    return f"{TWIST[flat // n]}, {names[flat % n]}"         # "twist by dofs"


def by_dof(scaled: np.ndarray, n: int, entries: str):
    """Each coordinate's worst scaled error (its row and column for a matrix), or None when
    the entries are not per coordinate (a twist)."""
    if entries == "dofs":
        return scaled
    if entries == "dof pairs":
        square = scaled.reshape(n, n)
        return np.maximum(square.max(axis=0), square.max(axis=1))
    if entries == "twist by dofs":
        return scaled.reshape(6, n).max(axis=0)
    return None


def _not_finite(record: "Record", who: str, values, s, joint_names, entries: str = "dofs") -> "Record":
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


def backward_errors(robot, qdd, s) -> dict:
    """An engine's forward dynamics qdd judged by its backward error in nedyn's equations
    of motion, |NE(q, qd, qdd) - u| / max(1, |u|, |M| |qdd|): a correct solver achieves
    rounding however ill-conditioned M is, where comparing qdd would charge it with cond(M)
    (1e17 on a humanoid with a massless joint)."""
    signed = nedyn.ne(robot, s.q, s.qd, qdd) - s.u
    residual = np.abs(signed)
    M_norm = np.abs(nedyn.inertia(robot, s.q)).sum(axis=-1).max(axis=-1)
    scale = np.maximum.reduce([np.ones(len(s.labels)), np.abs(s.u).max(axis=1), M_norm * np.abs(qdd).max(axis=1)])
    rel = residual.max(axis=1) / scale
    rel = np.where(np.isfinite(rel), rel, np.inf)
    k = int(np.argmax(rel))
    return {"max_abs_err": float(residual.max()), "max_rel_err": float(rel.max()), "worst_state": s.labels[k],
            "worst_joint": robot.dof_names[int(np.argmax(residual[k]))],
            "error_by_joint": [float(x) for x in (residual / scale[:, None]).max(axis=0)],
            "error_by_state": [float(x) for x in rel], "deviation": Deviation(tuple(s.labels), signed, scale)}


def _backward_error_record(record: Record, robot, qdd, s) -> Record:
    """Forward dynamics exists only where M(q) is positive definite: other states (a
    joint that moves no mass) are left out, and the record says how many."""
    M = nedyn.inertia(robot, s.q)
    defined = np.isfinite(M).all(axis=(-2, -1))
    smallest = np.full(len(M), -np.inf)
    smallest[defined] = np.linalg.eigvalsh(M[defined]).min(axis=-1)       # one batched call
    defined &= smallest > 1e-12 * np.maximum(1.0, np.abs(np.where(np.isfinite(M), M, 0.0)).max(axis=(-2, -1)))
    if not defined.any():
        return dataclasses.replace(record, status="unsupported", evidence={UNDEFINED: "M(q) is singular at every "
                                   "sampled state"}, cause="forward dynamics is undefined at every sampled state: "
                                   "M(q) is singular (a joint that moves no mass)")
    keep = np.flatnonzero(defined)
    subset = type(s)(tuple(s.labels[k] for k in keep), s.q[keep], s.qd[keep], s.qdd[keep], s.u[keep])
    if not np.all(np.isfinite(qdd[keep])):
        return _not_finite(record, "engine", qdd[keep], subset, robot.dof_names)
    residual = nedyn.ne(robot, subset.q, subset.qd, qdd[keep])
    if not np.all(np.isfinite(residual)):
        return _not_finite(record, "nedyn", residual, subset, robot.dof_names)
    found = backward_errors(robot, qdd[keep], subset)
    evidence = None if defined.all() else {"states left out, M(q) singular": int((~defined).sum())}
    return dataclasses.replace(record, evidence=evidence, **found)


def compare(instance, quantity: str, s, model: str) -> Record:
    """The record of one quantity of one engine instance over the sampled states s."""
    record = Record(model, instance.engine.name, instance.mode, quantity, budget=instance.engine.budget,
                    compared_with=instance.engine.compared_with)
    names = instance.robot.dof_names
    with np.errstate(all="ignore"):         # a non-finite answer is reported below, not warned about
        try:
            s = instance.states_for(quantity, s)
            theirs = instance.answer(quantity, s)
        except Unsupported as e:
            return dataclasses.replace(record, status="unsupported", cause=str(e))
        how = "; ".join(x for x in (instance.engine.derived.get(quantity), instance.note) if x)
        if QUANTITIES[quantity].inverse_of == "inverse_dynamics":     # judged in nedyn's equations
            found = _backward_error_record(record, instance.compared_robot, theirs, s)
            if how and found.status != "unsupported" and found.cause is None:
                found = dataclasses.replace(found, evidence={**(found.evidence or {}), "derived witness": how})
            return found
        ours = QUANTITIES[quantity].evaluate(instance.compared_robot, **s._asdict())
        entries = QUANTITIES[quantity].entries
        for who, values in (("nedyn", ours), ("engine", theirs)):   # nedyn's first: no witness vouches for it
            if not np.all(np.isfinite(values)):
                return _not_finite(record, who, values, s, names, entries)
        found = errors(theirs, ours, s, names, entries)
        return dataclasses.replace(record, evidence={"derived witness": how} if how else None, **found)


def self_checks(robot, s, model: str) -> list:
    """nedyn's own factorisation identities: S qd = c, and Mdot - 2S skew-symmetric."""
    with np.errstate(all="ignore"):
        return _self_checks(robot, s, model)


def _self_checks(robot, s, model: str) -> list:
    """The factorisation identities, and the end-effector frame's: J^T w against the NE
    routine's wrench; with a fixed base, J qd against the pose's rate and Jdot against J's
    (complex steps along qd: a floating base's velocity is not the rate of q)."""
    S = nedyn.coriolis_matrix(robot, s.q, s.qd)
    c = nedyn.coriolis(robot, s.q, s.qd)
    Mdot = nedyn.inertia_derivative(robot, s.q, s.qd)
    K = Mdot - 2 * S
    checks = [("S_qd_equals_c", np.einsum("...ij,...j->...i", S, s.qd), c, "dofs"),
              ("Mdot_minus_2S_skew", K + np.swapaxes(K, -1, -2), np.zeros_like(K), "dof pairs")]
    checks += _frame_checks(robot, s)
    out = [Record(model, IDENTITY_ENGINE, IDENTITY_MODE, quantity, status="unsupported", budget=IDENTITY_BUDGET,
                  compared_with="robot", cause="a floating base's velocity is not the rate of its coordinates: no "
                                               "complex step along it")
           for quantity in SELF_CHECKS if quantity not in [c[0] for c in checks]]
    for quantity, ours, zero_or_ref, entries in checks:
        record = Record(model, IDENTITY_ENGINE, IDENTITY_MODE, quantity, budget=IDENTITY_BUDGET,
                        compared_with="robot")
        if not (np.all(np.isfinite(ours)) and np.all(np.isfinite(zero_or_ref))):
            out.append(_not_finite(record, "nedyn", ours + zero_or_ref, s, robot.dof_names, entries))
            continue
        found = errors(ours, zero_or_ref, s, robot.dof_names, entries)
        if quantity == "Mdot_minus_2S_skew":   # relative to the size of Mdot
            scale = np.maximum(1.0, np.abs(Mdot).reshape(len(s.labels), -1).max(axis=1))
            found["max_rel_err"] = float((np.abs(ours).reshape(len(s.labels), -1).max(axis=1) / scale).max())
        out.append(dataclasses.replace(record, **found))
    return out


def _frame_checks(robot, s) -> list:
    """(name, nedyn's value, the other way's, entries) of the end-effector frame's identities."""
    w = np.random.default_rng(0).normal(size=(len(s.labels), 6))        # a wrench per state, frame axes
    J_frame = nedyn.jacobian(robot, s.q, expressed="frame")
    # ne(..., wrench=w) against ne(...) + J^T w: errors relative to u, as each NE pass rounds
    checks = [("JT_w_equals_ne_wrench", nedyn.ne(robot, s.q, s.qd, s.qdd, wrench=w),
               nedyn.ne(robot, s.q, s.qd, s.qdd) + np.einsum("bji,bj->bi", J_frame, w), "dofs")]
    if robot.floating:
        return checks
    step = s.q + 1j * _STEP * s.qd
    T, T_rate = nedyn.frame_pose(robot, s.q), nedyn.frame_pose(robot, step).imag / _STEP
    W = T_rate[:, :3, :3] @ np.swapaxes(T[:, :3, :3], -1, -2)                   # [w]x = R_dot R^T
    rate = np.concatenate([T_rate[:, :3, 3], np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], -1)], -1)
    checks.append(("J_qd_equals_pose_rate", nedyn.frame_velocity(robot, s.q, s.qd), rate, "twist"))
    checks.append(("Jdot_equals_J_rate", nedyn.jacobian_dot(robot, s.q, s.qd),
                   nedyn.jacobian(robot, step).imag / _STEP, "twist by dofs"))
    return checks
