"""Operational space: the Cartesian inertia of a frame, Lambda = (J M^-1 J^T)^-1 (Khatib;
the toolbox's ``cinertia`` and ``inertia_x``), its inverse J M^-1 J^T, and where it exists."""

from __future__ import annotations

import numpy as np

from . import dynamics, frames, states
from .robot import Robot

#: J M^-1 J^T is singular where its smallest eigenvalue is below this times its largest
SINGULAR = 1e-12


def _mobility_factors(J, M):
    """The SVD of B^T = L^-1 J^T (M = L L^T; J M^-1 J^T = B B^T) for states (k, 6, nv) and
    (k, nv, nv) with M positive definite: (s (k, r), V (k, 6, r), small (k, r) the singular
    values that count as zero, rank (k,)), r = min(6, nv)."""
    L = np.linalg.cholesky(M)
    # its singular values decide the rank, squared they are the eigenvalues of J M^-1 J^T
    # (thresholds on them are on sqrt(SINGULAR)), and inverting through them loses cond(B)
    # digits where forming J M^-1 J^T would lose cond(B)^2
    _, s, Vt = np.linalg.svd(np.linalg.solve(L, np.swapaxes(J, -1, -2)), full_matrices=False)
    small = s < np.sqrt(SINGULAR) * np.maximum(s[:, :1], np.finfo(float).tiny)
    return s, np.swapaxes(Vt, -1, -2), small, s.shape[1] - small.sum(axis=1)


def _frame_terms(robot: Robot, q, frame):
    """(lead, J (k, 6, nv), M (k, nv, nv), where M is positive definite (k,)), q flattened."""
    lead, (q,) = states.broadcast(robot, q=q)
    J = frames.jacobian(robot, q, frame)
    M = dynamics.inertia(robot, q)
    return lead, J, M, dynamics.positive_definite(M)


def where_defined(robot: Robot, q, frame: str | None = None) -> np.ndarray:
    """Where the frame's Cartesian inertia exists, bool (...): M(q) positive definite
    (``nedyn.dynamics.positive_definite``) and J M^-1 J^T of rank 6 (its smallest eigenvalue at
    least 1e-12 times its largest), i.e. six independent directions move the frame."""
    lead, J, M, regular = _frame_terms(robot, q, frame)
    defined = regular.copy()
    if regular.any():
        defined[regular] = _mobility_factors(J[regular], M[regular])[3] == 6
    return defined.reshape(lead)


def inverse_cartesian_inertia(robot: Robot, q, frame: str | None = None) -> np.ndarray:
    """J M^-1 J^T, shape (..., 6, 6), world axes: the frame's acceleration per unit wrench
    at rest without gravity (units 1/kg, 1/(kg m), 1/(kg m^2)); M with the reflected motor
    inertia, which must be positive definite (a ValueError names the first state where it
    is not). Symmetric positive semi-definite; the Cartesian inertia's inverse where that
    exists."""
    lead, J, M, regular = _frame_terms(robot, q, frame)
    _require_regular(robot, regular)
    B = np.linalg.solve(np.linalg.cholesky(M), np.swapaxes(J, -1, -2))         # L^-1 J^T
    return (np.swapaxes(B, -1, -2) @ B).reshape(lead + (6, 6))


def _require_regular(robot: Robot, regular) -> None:
    if not regular.all():
        raise ValueError(f"robot {robot.name!r}: M(q) is not positive definite at state "
                         f"{int(np.flatnonzero(~regular)[0])} (a joint that moves no mass): no Cartesian inertia")


def cartesian_inertia(robot: Robot, q, frame: str | None = None, singular: str = "raise") -> np.ndarray:
    """Lambda(q) = (J M^-1 J^T)^-1, shape (..., 6, 6): the inertia the frame presents to
    a wrench, for the frame's world Jacobian J (rows: linear, angular) and M with the
    reflected motor inertia; symmetric, positive definite where J has full row rank.
    Units kg (linear block), kg m (mixed), kg m^2 (angular).

    singular: "raise" (default): a ValueError names the first state where J M^-1 J^T is
    singular (fewer than 6 joints move the frame, or a kinematic singularity; smallest
    eigenvalue below 1e-12 times the largest: ``where_defined`` says where); "pinv": its
    Moore-Penrose pseudo-inverse there (eigenvalues below that threshold dropped), the
    inverse elsewhere. Either way M must be positive definite (``nedyn.dynamics.positive_definite``):
    a ValueError names the first state where it is not.

    Computed without forming J M^-1 J^T: with M = L L^T, the SVD of L^-1 J^T; with six
    velocity coordinates and J regular, as J^-T M J^-1."""
    if singular not in ("raise", "pinv"):
        raise ValueError(f"singular={singular!r}: choose 'raise' or 'pinv'")
    lead, J, M, regular = _frame_terms(robot, q, frame)
    _require_regular(robot, regular)
    s, V, small, rank = _mobility_factors(J, M)
    if singular == "raise" and (rank < 6).any():
        k = int(np.flatnonzero(rank < 6)[0])
        raise ValueError(f"robot {robot.name!r}, frame {frames.frame_body(robot, frame)[0]!r}: J M^-1 J^T is "
                         f"singular at state {k} (rank {int(rank[k])} of 6: fewer than six independent directions "
                         "move the frame); cartesian_inertia(..., singular='pinv') gives the pseudo-inverse")
    inverse_squares = np.where(small, 0.0, 1.0 / np.where(small, 1.0, s) ** 2)
    Lambda = np.einsum("bij,bj,bkj->bik", V, inverse_squares, V)
    if robot.nv == 6:       # a square J: J^-T M J^-1 inverts J only, as the toolbox's cinertia does
        full = rank == 6
        if full.any():
            J_T = np.swapaxes(J[full], -1, -2)
            left = np.linalg.solve(J_T, M[full])                       # J^-T M
            Lambda[full] = np.swapaxes(np.linalg.solve(J_T, np.swapaxes(left, -1, -2)), -1, -2)
    Lambda = 0.5 * (Lambda + np.swapaxes(Lambda, -1, -2))
    return Lambda.reshape(lead + (6, 6))
