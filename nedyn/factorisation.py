"""The modified NE of De Luca and Ferrajoli, the factorisation c = S(q, qd) qd, and Mdot.

``ne_modified`` keeps two angular velocities per body, w (with qd) and w_r (with the
reference velocity qdr), and replaces each velocity product of the plain NE by a
product linear in qdr (nedyn/ne_steps.py):

    revolute:   wd_i = R^T wd_p + qdd_i z + qd_i (R^T w_r,p) x z
    prismatic:  a_i gets qd_i (w_r,i x z) + qdr_i (w_i x z)     (plain NE: 2 qd_i w_i x z)
    a_i  = R^T (a_p + wd_p x r + w_p x (w_r,p x r)),   a_ci = a_i + wd_i x c + w_i x (w_r,i x c)
    mu_i = I wd_i + w_r,i x I w_i + c x m a_ci + (children)

De Luca and Ferrajoli (ICRA 2009) give the revolute recursion; the prismatic term was
derived here from the body-frame (spatial) form of the same factorisation, in which
the gyroscopic operator w_r -> w_r x I w = -(I w) x w_r is skew-symmetric: that
skew-symmetry is what makes Mdot - 2S skew. The tests check it on random chains
and trees with prismatic joints. With qdr = qd every product equals the plain
NE's, operation for operation, so NEhat(q, qd, qd, qdd) = NE(q, qd, qdd) to the last bit.

S is not unique. This S (``method="modified"``, n calls of NEhat) differs from the
Christoffel C (``method="christoffel"``, from composite inertias in nedyn/composite.py;
``method="christoffel_ne"``, Kawasaki's polarisation of c, 2n + 1 NE calls) on 3-D
arms; both satisfy S qd = c and Mdot - 2S skew, and they coincide for planar arms
with parallel axes and for point masses. (Replacing w_r x I w by
1/2 (w x I w_r + w_r x I w + I (w x w_r)) in the same recursion gives the
Christoffel C itself, in n calls.)
"""

from __future__ import annotations

import numpy as np

from . import composite, states
from .dynamics import inertia
from .newton_euler import ne_alpha
from .robot import Robot

# Complex-step size: the derivative is Im f(x + i h dx) / h, exact to rounding for
# any h small enough that h^2 terms vanish against 1e-16; 1e-30 keeps far from underflow.
COMPLEX_STEP = 1e-30


def ne_modified(robot: Robot, q, qd, qdr, qdd, *, gravity: bool = True) -> np.ndarray:
    """NEhat(q, qd, qdr, qdd) = M(q) qdd + S(q, qd) qdr (+ g(q)), shape (..., n).

    q, qd, qdr, qdd: joint positions, velocities, reference velocities and
        accelerations, shape (..., n). The motor inertia enters as G^2 Jm qdd;
        friction is not included (evaluate it with the true qd: ``nedyn.friction``).
    gravity: True for NEhat_g, False for NEhat_0.
    """
    lead, (q, qd, qdr, qdd) = states.broadcast(robot, q=q, qd=qd, qdr=qdr, qdd=qdd)
    u = ne_alpha(robot, q, qd, qdd, qdr=qdr, gravity=gravity, motor_inertia=True)
    return u.reshape(lead + (robot.nv,))


def coriolis_matrix(robot: Robot, q, qd, *, method: str = "modified") -> np.ndarray:
    """A factorisation matrix of the Coriolis/centrifugal term: S(q, qd) qd = c(q, qd)
    and Mdot - 2S skew-symmetric. Shape (..., n, n), N m s/rad (and the matching units
    of prismatic joints).

    q, qd: joint positions and velocities, shape (..., n); real or complex.
    method: "modified" (default): column i = NEhat_0(q, qd, e_i, 0), De Luca and
        Ferrajoli (a floating root's reference twist as ``floating.root_motion`` says);
        "christoffel": the Christoffel C
        (Pinocchio's computeCoriolisMatrix, for a floating base too: C v = c and
        Mdot - 2C skew with v the root's body twist),
        from composite inertias, their rates and momenta in one pass over the bodies and
        one over the ancestor pairs (``nedyn.composite``); "christoffel_ne": the same C
        by Kawasaki's three-call formula, column i = 1/2 (c(qd + e_i) - c(qd) - c(e_i)),
        2n + 1 NE passes (the reference "christoffel" is tested against; fixed bases only).
    """
    lead, (q, qd) = states.broadcast(robot, q=q, qd=qd)
    n, batch = robot.nv, q.shape[0]
    if method == "christoffel":
        return composite.christoffel_matrix(robot, q, qd).reshape(lead + (n, n))
    if robot.floating and method == "christoffel_ne":
        raise ValueError(
            f"robot {robot.name!r}: coriolis_matrix(method='christoffel_ne') needs a fixed base: a floating base's "
            "velocity is a body twist, not the rate of coordinates, so Kawasaki's polarisation of c gives no matrix "
            "with Mdot - 2C skew there; method='christoffel' is Pinocchio's computeCoriolisMatrix")
    q_cols, qd_cols = np.repeat(q, n, axis=0), np.repeat(qd, n, axis=0)
    e = np.tile(np.eye(n), (batch, 1))
    zero = np.zeros_like(qd_cols)
    if method == "modified":
        cols = ne_alpha(robot, q_cols, qd_cols, zero, qdr=e, gravity=False)
    elif method == "christoffel_ne":
        c_sum = ne_alpha(robot, q_cols, qd_cols + e, zero, gravity=False)
        c_e = ne_alpha(robot, q_cols, e, zero, gravity=False)
        c_qd = np.repeat(ne_alpha(robot, q, qd, np.zeros_like(q), gravity=False), n, axis=0)
        cols = 0.5 * (c_sum - c_qd - c_e)
    else:
        raise ValueError(f"method must be 'modified' or 'christoffel' (or 'christoffel_ne', the NE reference "
                         f"of 'christoffel'), got {method!r}")
    return cols.reshape(batch, n, n).transpose(0, 2, 1).reshape(lead + (n, n))


def inertia_derivative(robot: Robot, q, qd) -> np.ndarray:
    """Mdot(q, qd) = dM/dt along qd, exact to rounding (complex step), shape (..., n, n).

    q, qd: joint positions and velocities, shape (..., n); real.
    """
    lead, (q, qd) = states.broadcast(robot, q=q, qd=qd)
    if np.iscomplexobj(q) or np.iscomplexobj(qd):
        raise ValueError("inertia_derivative takes real q and qd (it differentiates by complex step)")
    if robot.floating:      # M depends on the joint positions only (the base's part is in the root frame)
        step = np.zeros(q.shape)
        step[:, 7:] = qd[:, 6:]
    else:
        step = qd
    M = inertia(robot, q + 1j * COMPLEX_STEP * step)
    return (M.imag / COMPLEX_STEP).reshape(lead + (robot.nv, robot.nv))
