"""One comparison, one record: a quantity of one model asked of nedyn and of one engine
in one mode, over the sampled states. The quantities are the table of
``nedyn.quantities``: its names, nedyn's functions and their inputs."""

from __future__ import annotations

import dataclasses

import numpy as np

import nedyn
from nedyn.quantities import QUANTITIES

from ..base import Unsupported
from . import inverses
from .record import UNDEFINED, Deviation, Record, errors, not_finite

__all__ = ["IDENTITY_BUDGET", "IDENTITY_ENGINE", "IDENTITY_MODE", "SELF_CHECKS", "UNDEFINED", "Deviation", "Record",
           "compare", "self_checks"]
# nedyn's own identities, checked without an engine (engine "nedyn", mode "identity")
IDENTITY_ENGINE, IDENTITY_MODE = "nedyn", "identity"
SELF_CHECKS = ("S_qd_equals_c", "Mdot_minus_2S_skew", "JT_w_equals_ne_wrench", "J_qd_equals_pose_rate",
               "Jdot_equals_J_rate")
#: the complex step of the frame identities
_STEP = 1e-20
# both are rounding of double-precision sums, as for the double-precision engines
IDENTITY_BUDGET = 1e-12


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
        inverse_of = QUANTITIES[quantity].inverse_of
        if inverse_of is not None:          # judged against what it inverts, nedyn's
            found = inverses.judge(inverse_of, record, instance.compared_robot, theirs, s)
            if how and found.status != "unsupported" and found.cause is None:
                found = dataclasses.replace(found, evidence={**(found.evidence or {}), "derived witness": how})
            if found.status != "unsupported" and _shared(instance):
                found = dataclasses.replace(found, evidence={**(found.evidence or {}), **_shared(instance)})
            return found
        ours = QUANTITIES[quantity].evaluate(instance.compared_robot, **s._asdict())
        entries = QUANTITIES[quantity].entries
        for who, values in (("nedyn", ours), ("engine", theirs)):   # nedyn's first: no witness vouches for it
            if not np.all(np.isfinite(values)):
                return not_finite(record, who, values, s, names, entries)
        found = errors(theirs, ours, s, names, entries)
        evidence = {**({"derived witness": how} if how else {}), **_shared(instance)}
        return dataclasses.replace(record, evidence=evidence or None, **found)


#: the evidence key of a build that shares nedyn's reading of the file (``Instance.shared_reading``)
SHARED_READING = "shares nedyn's reading"


def _shared(instance) -> dict:
    return {SHARED_READING: instance.shared_reading} if instance.shared_reading else {}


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
            out.append(not_finite(record, "nedyn", ours + zero_or_ref, s, robot.dof_names, entries))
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
