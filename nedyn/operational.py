"""Operational space: the Cartesian inertia of a frame, Lambda = (J M^-1 J^T)^-1 (Khatib;
the toolbox's ``cinertia`` and ``inertia_x``), its inverse J M^-1 J^T, and where it exists."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import dynamics, frames, states
from .robot import Robot

#: J M^-1 J^T is singular where its smallest eigenvalue is below this times its largest
SINGULAR = 1e-12


class _Factors(NamedTuple):
    """B^T = L^-1 J^T (M = L L^T, so J M^-1 J^T = B B^T) and its SVD, for k states with M
    positive definite: B (k, nv, 6); s (k, r) the singular values, V (k, 6, r), small (k, r)
    those that count as zero, rank (k,); r = min(6, nv)."""

    J: np.ndarray
    M: np.ndarray
    B: np.ndarray
    s: np.ndarray
    V: np.ndarray
    small: np.ndarray
    rank: np.ndarray


def _factors(J, M) -> _Factors:
    B = np.linalg.solve(np.linalg.cholesky(M), np.swapaxes(J, -1, -2))
    # its singular values decide the rank, squared they are the eigenvalues of J M^-1 J^T
    # (thresholds on them are on sqrt(SINGULAR)), and inverting through them loses cond(B)
    # digits where forming J M^-1 J^T would lose cond(B)^2
    _, s, Vt = np.linalg.svd(B, full_matrices=False)
    small = s < np.sqrt(SINGULAR) * np.maximum(s[:, :1], np.finfo(float).tiny)
    return _Factors(J, M, B, s, np.swapaxes(Vt, -1, -2), small, s.shape[1] - small.sum(axis=1))


def _mobility(f: _Factors) -> np.ndarray:
    """J M^-1 J^T = B^T B, (k, 6, 6)."""
    return np.swapaxes(f.B, -1, -2) @ f.B


def _inverse(f: _Factors) -> np.ndarray:
    """Lambda (k, 6, 6): the pseudo-inverse through the SVD (singular values counted as
    zero dropped); with six velocity coordinates and J regular, J^-T M J^-1, inverting J
    only, as the toolbox's cinertia does."""
    inverse_squares = np.where(f.small, 0.0, 1.0 / np.where(f.small, 1.0, f.s) ** 2)
    Lambda = np.einsum("bij,bj,bkj->bik", f.V, inverse_squares, f.V)
    full = f.rank == 6
    if f.J.shape[-1] == 6 and full.any():
        J_T = np.swapaxes(f.J[full], -1, -2)
        left = np.linalg.solve(J_T, f.M[full])                       # J^-T M
        Lambda[full] = np.swapaxes(np.linalg.solve(J_T, np.swapaxes(left, -1, -2)), -1, -2)
    return 0.5 * (Lambda + np.swapaxes(Lambda, -1, -2))


def _frame_factors(robot: Robot, q, frame):
    """(lead, where M is positive definite (k,), the factors at those states), q flattened."""
    lead, (q,) = states.broadcast(robot, q=q)
    J = frames.jacobian(robot, q, frame)
    M = dynamics.inertia(robot, q)
    regular = dynamics.positive_definite(M)
    return lead, regular, (_factors(J[regular], M[regular]) if regular.any() else None)


def _require_regular(robot: Robot, regular) -> None:
    if not regular.all():
        raise ValueError(f"robot {robot.name!r}: M(q) is not positive definite at state "
                         f"{int(np.flatnonzero(~regular)[0])} (a joint that moves no mass): no Cartesian inertia")


class CartesianTerms(NamedTuple):
    """A frame's operational-space terms over states, from one evaluation of J and M:
    defined (k,) where the Cartesian inertia exists (``where_defined``), and there (nan
    elsewhere) Lambda (k, 6, 6) and J M^-1 J^T (k, 6, 6)."""

    defined: np.ndarray
    cartesian_inertia: np.ndarray
    inverse_cartesian_inertia: np.ndarray


def cartesian_terms(robot: Robot, q, frame: str | None = None) -> CartesianTerms:
    """``where_defined``, ``cartesian_inertia`` and ``inverse_cartesian_inertia`` at once,
    for q of shape (k, nq), the last two nan where the first is False (what the harness
    compares: one evaluation of J and M instead of three)."""
    lead, regular, f = _frame_factors(robot, q, frame)
    k = regular.size
    defined = regular.copy()
    Lambda, A = np.full((k, 6, 6), np.nan), np.full((k, 6, 6), np.nan)
    if f is not None:
        defined[regular] = f.rank == 6
        full = np.flatnonzero(regular)[f.rank == 6]
        Lambda[full] = _inverse(f)[f.rank == 6]
        A[full] = _mobility(f)[f.rank == 6]
    return CartesianTerms(defined.reshape(lead), Lambda.reshape(lead + (6, 6)), A.reshape(lead + (6, 6)))


def where_defined(robot: Robot, q, frame: str | None = None) -> np.ndarray:
    """Where the frame's Cartesian inertia exists, bool (...): M(q) positive definite
    (``nedyn.dynamics.positive_definite``) and J M^-1 J^T of rank 6 (its smallest eigenvalue at
    least 1e-12 times its largest), i.e. six independent directions move the frame."""
    lead, regular, f = _frame_factors(robot, q, frame)
    defined = regular.copy()
    if f is not None:
        defined[regular] = f.rank == 6
    return defined.reshape(lead)


def inverse_cartesian_inertia(robot: Robot, q, frame: str | None = None) -> np.ndarray:
    """J M^-1 J^T, shape (..., 6, 6), world axes: the frame's acceleration per unit wrench
    at rest without gravity (units 1/kg, 1/(kg m), 1/(kg m^2)); M with the reflected motor
    inertia, which must be positive definite (a ValueError names the first state where it
    is not). Symmetric positive semi-definite; the Cartesian inertia's inverse where that
    exists."""
    lead, regular, f = _frame_factors(robot, q, frame)
    _require_regular(robot, regular)
    return _mobility(f).reshape(lead + (6, 6))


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
    lead, regular, f = _frame_factors(robot, q, frame)
    _require_regular(robot, regular)
    if singular == "raise" and (f.rank < 6).any():
        k = int(np.flatnonzero(f.rank < 6)[0])
        raise ValueError(f"robot {robot.name!r}, frame {frames.frame_body(robot, frame)[0]!r}: J M^-1 J^T is "
                         f"singular at state {k} (rank {int(f.rank[k])} of 6: fewer than six independent directions "
                         "move the frame); cartesian_inertia(..., singular='pinv') gives the pseudo-inverse")
    return _inverse(f).reshape(lead + (6, 6))
