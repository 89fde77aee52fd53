"""Every term of the dynamic model, from the one NE routine (De Luca's NE_alpha).

    u = M(q) qdd + c(q, qd) + g(q) + F(qd) + J(q)^T w

Each function takes arrays shaped (..., n) and broadcasts over the leading axes,
so one call evaluates a whole trajectory. Units: q in rad (revolute) or m
(prismatic), qd per second, qdd per second squared; forces in N m or N.

With a floating base (``robot.floating``) q has shape (..., nq) = (..., 7 + n) and
velocities, accelerations and forces (..., nv) = (..., 6 + n), the base first
(``nedyn.floating`` has the coordinates); every term keeps its definition.
"""

from __future__ import annotations

import numpy as np

from typing import NamedTuple

from . import composite, drives, states
from .newton_euler import ne_alpha, one_state
from .robot import Robot


def ne(robot: Robot, q, qd, qdd, *, gravity: bool = True, wrench=None,
       wrench_frame: str | None = None) -> np.ndarray:
    """Complete inverse dynamics u = M qdd + c + g + F(qd) (+ J^T w): NE_alpha(q, qd, qdd).

    q, qd, qdd: joint positions, velocities, accelerations, shape (..., n).
    gravity: True for NE_g (the robot's gravity), False for NE_0.
    wrench: optional, shape (..., 6): the wrench (f, mu) in N and N m that the end
        effector exerts on the environment (De Luca's f_{N+1}, tau_{N+1}),
        at the origin of ``wrench_frame`` and expressed in it; it adds J^T w.
    wrench_frame: a name in ``robot.frames``; default ``robot.ee_frame`` (the last
        DH link frame; for URDF the child link of the last joint).
    Includes the reflected motor inertia G^2 Jm qdd and friction F(qd).
    Returns u, shape (..., n). A wrench_frame without a wrench raises ValueError.
    """
    if wrench is None and wrench_frame is not None:
        raise ValueError("wrench_frame given without a wrench")
    if wrench is None and type(q) is type(qd) is type(qdd) is np.ndarray:
        u = one_state(robot, q, qd, qdd, gravity, True, True)
        if u is not None:   # one float64 state, (n,) or (1, n), as a controller calls it: no broadcasting
            return u
    arrays = {k: states.as_vectors(v, states.size(robot, k), k, robot.name)
              for k, v in (("q", q), ("qd", qd), ("qdd", qdd))}
    if wrench is not None:
        arrays["wrench"] = states.as_vectors(wrench, 6, "wrench", robot.name)
        if wrench_frame is not None and wrench_frame not in robot.frames:
            raise ValueError(f"robot {robot.name!r} has no frame {wrench_frame!r} "
                             f"(frames: {', '.join(robot.frames)})")
    lead, flat = states.broadcast_arrays(arrays)
    q, qd, qdd = flat[:3]
    u = ne_alpha(robot, q, qd, qdd, gravity=gravity, wrench=flat[3] if wrench is not None else None,
                 wrench_frame=wrench_frame, motor_inertia=True, friction=True)
    return u.reshape(lead + (robot.nv,))


def gravity(robot: Robot, q) -> np.ndarray:
    """Gravity term g(q) = NE_g(q, 0, 0), shape (..., n).

    q: joint positions, shape (..., n). Returns the joint forces that balance
    gravity (the toolbox's gravload), N m or N.
    """
    lead, (q,) = states.broadcast(robot, q=q)
    zero = np.zeros((q.shape[0], robot.nv), dtype=q.dtype)
    return ne_alpha(robot, q, zero, zero, gravity=True).reshape(lead + (robot.nv,))


def coriolis(robot: Robot, q, qd) -> np.ndarray:
    """Coriolis and centrifugal term c(q, qd) = NE_0(q, qd, 0), rigid-body part only
    (no friction), shape (..., n).

    q, qd: joint positions and velocities, shape (..., n).
    """
    lead, (q, qd) = states.broadcast(robot, q=q, qd=qd)
    return ne_alpha(robot, q, qd, np.zeros_like(qd), gravity=False).reshape(lead + (robot.nv,))


def inertia(robot: Robot, q, *, method: str = "crba") -> np.ndarray:
    """Inertia matrix M(q), shape (..., n, n), symmetric, with the reflected motor
    inertia G^2 Jm on the diagonal. Units kg m^2, kg m or kg.

    q: joint positions, shape (..., n); real, or complex (complex-step derivatives).
    method: "crba" (default): Featherstone's composite-rigid-body algorithm
        (``nedyn.composite``), one pass over the bodies and one over the ancestor pairs,
        O(n^2) per state on a chain and less on a tree; "ne": the lecture's method,
        column i = NE_0(q, 0, e_i), nv NE passes per state (the reference the CRBA is
        tested against). Both agree to rounding.
    A floating base gives M of shape (..., 6 + n, 6 + n), its first 6 x 6 block the
    spatial inertia of the whole robot about the root origin, root frame.
    """
    lead, (q,) = states.broadcast(robot, q=q)
    n, batch = robot.nv, q.shape[0]
    if method == "crba":
        return composite.mass_matrix(robot, q).reshape(lead + (n, n))
    if method != "ne":
        raise ValueError(f"method must be 'crba' or 'ne', got {method!r}")
    # one NE call for all n columns of every sample: sample b, column j is row b n + j
    q_cols = np.repeat(q, n, axis=0)
    e = np.tile(np.eye(n, dtype=q.dtype), (batch, 1))
    cols = ne_alpha(robot, q_cols, np.zeros_like(e), e, gravity=False, motor_inertia=True)
    M = np.ascontiguousarray(cols.reshape(batch, n, n).transpose(0, 2, 1))   # row-major, as users expect
    return M.reshape(lead + (n, n))


#: M(q) counts as singular where its smallest eigenvalue is at most this times max(1, its
#: largest entry): a joint that moves no mass, to rounding
SINGULAR_INERTIA = 1e-12


def positive_definite(M) -> np.ndarray:
    """Where inertia matrices M, shape (..., n, n), are positive definite beyond rounding:
    bool (...), False where an entry is not finite or the smallest eigenvalue is at most
    1e-12 times max(1, max |M_ij|) (forward dynamics and the Cartesian inertia do not
    exist there)."""
    M = np.asarray(M)
    finite = np.isfinite(M).all(axis=(-2, -1))
    if M.shape[-1] == 0:                # no coordinates: nothing to be singular
        return finite
    smallest = np.full(M.shape[:-2], -np.inf)
    smallest[finite] = np.linalg.eigvalsh(M[finite]).min(axis=-1)        # one batched call
    size = np.abs(np.where(np.isfinite(M), M, 0.0)).max(axis=(-2, -1), initial=0.0)
    return finite & (smallest > SINGULAR_INERTIA * np.maximum(1.0, size))


def momentum(robot: Robot, q, qd) -> np.ndarray:
    """Generalised momentum p = M(q) qd = NE_0(q, 0, qd), shape (..., n).

    q, qd: joint positions and velocities, shape (..., n). Includes G^2 Jm qd.
    """
    lead, (q, qd) = states.broadcast(robot, q=q, qd=qd)
    p = ne_alpha(robot, q, np.zeros_like(qd), qd, gravity=False, motor_inertia=True)
    return p.reshape(lead + (robot.nv,))


def friction(robot: Robot, qd) -> np.ndarray:
    """Joint friction F(qd) = G^2 B qd + |G| Tc(qd), shape (..., nv), N m or N (zero
    on a floating base's six coordinates)."""
    lead, (qd,) = states.broadcast(robot, qd=qd)
    base = robot.nv - robot.n
    F = np.zeros(qd.shape, dtype=np.result_type(qd, float))
    F[:, base:] = drives.friction_torque(robot, qd[:, base:])
    return F.reshape(lead + (robot.nv,))


def kinetic_energy(robot: Robot, q, qd) -> np.ndarray:
    """Kinetic energy 1/2 qd^T M(q) qd (links and motors), shape (...), J."""
    return 0.5 * np.einsum("...i,...i->...", np.asarray(qd), momentum(robot, q, qd))


class Contributions(NamedTuple):
    """The terms of u = M qdd + c + g + F, each shape (..., n)."""

    inertial: np.ndarray   # M(q) qdd, motor inertia included
    coriolis: np.ndarray   # c(q, qd)
    gravity: np.ndarray    # g(q)
    friction: np.ndarray   # F(qd)
    total: np.ndarray      # u


def contributions(robot: Robot, q, qd, qdd) -> Contributions:
    """The complete inverse dynamics u split into its inertial, Coriolis/centrifugal,
    gravitational and friction parts (the lecture's torque plots), each shape (..., n)."""
    inertial, c, g, F = (momentum(robot, q, qdd), coriolis(robot, q, qd), gravity(robot, q), friction(robot, qd))
    return Contributions(inertial, c, g, F, ne(robot, q, qd, qdd))
