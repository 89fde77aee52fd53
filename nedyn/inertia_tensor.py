"""Checks on rigid-body inertia tensors (about the centre of mass).

A tensor must be symmetric and positive semi-definite to be loaded at all. The
triangle inequality (each principal moment at most the sum of the other two) holds
for every real body; a tensor that breaks it is loaded as written, as Pinocchio
does, and reported as a lint warning, since MuJoCo refuses such a body and
PyBullet silently zeroes it.
"""

from __future__ import annotations

import numpy as np

# Relative budget for symmetry and definiteness: the rounding of tensors typed
# with ~15 significant digits, far below any physical inertia.
INERTIA_RTOL = 1e-12


def inertia_problem(I: np.ndarray) -> str | None:
    """Why a 3x3 inertia tensor cannot be loaded, or None if it can."""
    scale = max(float(np.abs(I).max()), np.finfo(float).tiny)
    if np.abs(I - I.T).max() > INERTIA_RTOL * scale:
        return f"must be symmetric, got {I.tolist()}"
    eig = np.linalg.eigvalsh(I)
    if eig.min() < -INERTIA_RTOL * scale:
        return (f"must be positive semi-definite, got {I.tolist()} "
                f"with eigenvalues {eig.tolist()}")
    return None


def triangle_inequality_problem(I: np.ndarray) -> str | None:
    """A lint message if the principal moments break the triangle inequality."""
    eig = np.linalg.eigvalsh(I)
    scale = max(float(eig.max()), np.finfo(float).tiny)
    for k in range(3):
        others = eig.sum() - eig[k]
        if eig[k] > others + INERTIA_RTOL * scale:
            return (f"breaks the triangle inequality: principal moments "
                    f"{eig.tolist()}, {eig[k]:.6g} > {others:.6g}")
    return None


def rotate_inertia(R: np.ndarray, I: np.ndarray) -> np.ndarray:
    """The tensor I expressed in a frame rotated by R: R I R^T."""
    return R @ I @ R.T


def shift_to_point(mass: float, d: np.ndarray) -> np.ndarray:
    """Parallel-axis term: the inertia of a point mass at offset d, m (|d|^2 E - d d^T)."""
    return mass * (float(d @ d) * np.eye(3) - np.outer(d, d))


def combine(parts) -> tuple:
    """Mass, centre of mass and inertia about it of rigidly joined bodies.

    parts: iterable of (mass kg, com (3,) m, inertia about com (3, 3) kg m^2), all
    expressed in one frame. Massless parts with rotational inertia count too.
    Returns (mass, com (3,), inertia about the common com (3, 3)), same frame.
    """
    parts = list(parts)
    mass = sum(m for m, _, _ in parts)
    com = sum(m * np.asarray(c) for m, c, _ in parts) / mass if mass > 0 else np.zeros(3)
    inertia = sum((np.asarray(I) + shift_to_point(m, np.asarray(c) - com) for m, c, I in parts),
                  np.zeros((3, 3)))
    return mass, com, inertia
