"""Answers judged against what they invert: an engine's forward dynamics put back into
nedyn's equations of motion (a backward error: a correct solver achieves rounding however
ill-conditioned M is, where comparing qdd would charge it with cond(M), 1e17 on a
humanoid with a massless joint); an engine's Cartesian inertia compared with nedyn's,
the difference divided by the condition number of J M^-1 J^T, which the inversion
multiplies every rounding error by (1e10 near a UR arm's wrist singularity).

Either exists only where what it inverts is regular: the other states are left out and
the record counts them; where no sampled state is regular the record is ``unsupported``
with the evidence key ``UNDEFINED``."""

from __future__ import annotations

import dataclasses

import numpy as np

import nedyn
from nedyn import operational
from nedyn.dynamics import positive_definite

from .record import UNDEFINED, Deviation, Record, entry_name, not_finite


def judge(inverse_of: str, record: Record, robot, theirs, s) -> Record:
    """The record of an engine's answer theirs to the quantity that inverts inverse_of
    (``Quantity.inverse_of``), over the states s, nedyn's robot being robot."""
    return _JUDGES[inverse_of](record, robot, theirs, s)


def _subset(s, keep):
    return type(s)(tuple(s.labels[k] for k in keep), s.q[keep], s.qd[keep], s.qdd[keep], s.u[keep])


def _undefined(record: Record, what: str, why: str) -> Record:
    return dataclasses.replace(record, status="unsupported", evidence={UNDEFINED: why},
                               cause=f"{what} is undefined at every sampled state: {why}")


# -- forward dynamics ---------------------------------------------------------

def backward_errors(robot, qdd, s) -> dict:
    """An engine's forward dynamics qdd judged by its backward error in nedyn's equations
    of motion, |NE(q, qd, qdd) - u| / max(1, |u|, |M| |qdd|)."""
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


def forward_dynamics_record(record: Record, robot, qdd, s) -> Record:
    """Forward dynamics exists only where M(q) is positive definite: other states (a
    joint that moves no mass) are left out, and the record says how many."""
    defined = positive_definite(nedyn.inertia(robot, s.q))
    if not defined.any():
        return _undefined(record, "forward dynamics", "M(q) is singular (a joint that moves no mass)")
    keep = np.flatnonzero(defined)
    subset = _subset(s, keep)
    if not np.all(np.isfinite(qdd[keep])):
        return not_finite(record, "engine", qdd[keep], subset, robot.dof_names)
    residual = nedyn.ne(robot, subset.q, subset.qd, qdd[keep])
    if not np.all(np.isfinite(residual)):
        return not_finite(record, "nedyn", residual, subset, robot.dof_names)
    found = backward_errors(robot, qdd[keep], subset)
    evidence = None if defined.all() else {"states left out, M(q) singular": int((~defined).sum())}
    return dataclasses.replace(record, evidence=evidence, **found)


# -- the Cartesian inertia ----------------------------------------------------

def conditioned_errors(answer, reference, mobility, s) -> tuple:
    """An engine's Cartesian inertia answer (k, 6, 6) against nedyn's reference, each
    state's scaled error max |answer - reference| / max(1, max |reference|) divided by the
    condition number of nedyn's mobility A = J M^-1 J^T (k, 6, 6) there: if answer is the
    inverse of A + E, answer - reference is about reference E reference, so this is (to
    first order) the smallest relative error |E| / |A| in the engine's J M^-1 J^T that
    explains the difference. Engines form J M^-1 J^T to rounding (about 10 ulps: MuJoCo's
    and Pinocchio's Delassus matrix, the latter losing more where cond(M) is large), and
    the inversion multiplies that by cond(A), up to 1e10 at the sampled states.

    Returns (the record's fields, the evidence: the range of cond(A))."""
    k = len(s.labels)
    signed = (answer - reference).reshape(k, 36)
    eigenvalues = np.linalg.eigvalsh(mobility)
    condition = eigenvalues[:, -1] / eigenvalues[:, 0]
    scale = np.maximum(1.0, np.abs(reference).reshape(k, 36).max(axis=1)) * condition
    rel = np.abs(signed).max(axis=1) / scale
    worst = int(np.argmax(rel))
    found = {"max_abs_err": float(np.abs(signed).max()), "max_rel_err": float(rel.max()),
             "worst_state": s.labels[worst],
             "worst_joint": entry_name(int(np.argmax(np.abs(signed[worst]))), (), "twist pairs"),
             "error_by_joint": None, "error_by_state": [float(x) for x in rel],
             "deviation": Deviation(tuple(s.labels), signed, scale)}
    return found, {"errors divided by cond(J M^-1 J^T)": f"{condition.min():.2g} to {condition.max():.2g} "
                                                          f"(at {s.labels[worst]}: {condition[worst]:.2g})"}


def cartesian_inertia_record(record: Record, robot, Lambda, s) -> Record:
    """The Cartesian inertia exists only where M(q) is positive definite and J M^-1 J^T
    has rank 6 (``nedyn.operational.where_defined``): other states (a kinematic
    singularity) are left out, and the record says how many."""
    frame = robot.ee_frame
    terms = operational.cartesian_terms(robot, s.q)            # one evaluation of J and M
    defined = terms.defined
    if not defined.any():
        if not positive_definite(nedyn.inertia(robot, s.q)).any():
            return _undefined(record, "the Cartesian inertia", "M(q) is singular (a joint that moves no mass)")
        moving = int(np.any(nedyn.jacobian(robot, s.q[0]) != 0, axis=0).sum())
        return _undefined(record, "the Cartesian inertia", f"J M^-1 J^T is singular: fewer than six independent "
                          f"directions move frame {frame!r} ({moving} coordinate"
                          f"{'s move' if moving != 1 else ' moves'} it)")
    keep = np.flatnonzero(defined)
    subset = _subset(s, keep)
    theirs = Lambda[keep]
    if not np.all(np.isfinite(theirs)):
        return not_finite(record, "engine", theirs, subset, (), "twist pairs")
    ours = terms.cartesian_inertia[keep]
    if not np.all(np.isfinite(ours)):
        return not_finite(record, "nedyn", ours, subset, (), "twist pairs")
    found, conditioning = conditioned_errors(theirs, ours, terms.inverse_cartesian_inertia[keep], subset)
    left_out = {} if defined.all() else {"states left out, J M^-1 J^T singular": int((~defined).sum())}
    return dataclasses.replace(record, evidence={**left_out, **conditioning}, **found)


_JUDGES = {"inverse_dynamics": forward_dynamics_record, "inverse_cartesian_inertia": cartesian_inertia_record}
