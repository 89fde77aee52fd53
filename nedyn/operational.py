"""Operational space: the Cartesian inertia of a frame, Lambda = (J M^-1 J^T)^-1 (Khatib;
the toolbox's ``cinertia``)."""

from __future__ import annotations

import numpy as np

from . import dynamics, frames, states
from .robot import Robot

#: J M^-1 J^T is singular where its smallest eigenvalue is below this times its largest
SINGULAR = 1e-12


def cartesian_inertia(robot: Robot, q, frame: str | None = None, singular: str = "raise") -> np.ndarray:
    """Lambda(q) = (J M^-1 J^T)^-1, shape (..., 6, 6): the inertia the frame presents to
    a wrench, for the frame's world Jacobian J (rows: linear, angular) and M with the
    reflected motor inertia; symmetric, positive definite where J has full row rank.
    Units kg (linear block), kg m (mixed), kg m^2 (angular).

    singular: "raise" (default): a ValueError names the first state where J M^-1 J^T is
    singular (fewer than 6 joints move the frame, or a kinematic singularity; smallest
    eigenvalue below 1e-12 times the largest); "pinv": its Moore-Penrose pseudo-inverse
    there (eigenvalues below that threshold dropped), the inverse elsewhere.

    Computed without forming J M^-1 J^T: with M = L L^T, the SVD of L^-1 J^T; with six
    velocity coordinates and J regular, as J^-T M J^-1. M must be positive definite."""
    if singular not in ("raise", "pinv"):
        raise ValueError(f"singular={singular!r}: choose 'raise' or 'pinv'")
    lead, (q,) = states.broadcast(robot, q=q)
    J = frames.jacobian(robot, q, frame)
    M = dynamics.inertia(robot, q)
    name = frames.frame_body(robot, frame)[0]
    try:
        L = np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise ValueError(f"robot {robot.name!r}: M(q) is not positive definite at some state (a joint that moves "
                         "no mass): no Cartesian inertia") from None
    # J M^-1 J^T = B B^T with B^T = L^-1 J^T: its singular values decide the rank, squared
    # they are the eigenvalues (thresholds on them are on sqrt(SINGULAR)), and inverting
    # through them loses cond(B) digits where forming J M^-1 J^T would lose cond(B)^2
    U, s, Vt = np.linalg.svd(np.linalg.solve(L, np.swapaxes(J, -1, -2)), full_matrices=False)
    small = s < np.sqrt(SINGULAR) * np.maximum(s[:, :1], np.finfo(float).tiny)
    rank = s.shape[1] - small.sum(axis=1)           # with fewer than six coordinates, at most nv
    if singular == "raise" and (rank < 6).any():
        k = int(np.flatnonzero(rank < 6)[0])
        raise ValueError(f"robot {robot.name!r}, frame {name!r}: J M^-1 J^T is singular at state {k} (rank "
                         f"{int(rank[k])} of 6: fewer than six independent directions move the frame); "
                         "cartesian_inertia(..., singular='pinv') gives the pseudo-inverse")
    V = np.swapaxes(Vt, -1, -2)
    inverse_squares = np.where(small, 0.0, 1.0 / np.where(small, 1.0, s) ** 2)
    Lambda = np.einsum("bij,bj,bkj->bik", V, inverse_squares, V)
    if robot.nv == 6:       # a square J: J^-T M J^-1 inverts J only, as the toolbox's cinertia does
        regular = rank == 6
        if regular.any():
            J_T = np.swapaxes(J[regular], -1, -2)
            left = np.linalg.solve(J_T, M[regular])                       # J^-T M
            Lambda[regular] = np.swapaxes(np.linalg.solve(J_T, np.swapaxes(left, -1, -2)), -1, -2)
    Lambda = 0.5 * (Lambda + np.swapaxes(Lambda, -1, -2))
    return Lambda.reshape(lead + (6, 6))
