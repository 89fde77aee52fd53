"""Direct dynamics through the NE routine, and its numerical integration.

    qdd = M(q)^-1 (u - n(q, qd)),   n = NE_g(q, qd, 0) (Coriolis, centrifugal, gravity, friction)

as on the lecture's last slide: n from one NE call; M from the composite-rigid-body
algorithm and its Cholesky factor from Featherstone's sparse LTL factorisation, in one
compiled pass per state (nedyn/composite.py).
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import numpy as np

from . import composite, floating, states
from .dynamics import ne
from .robot import Robot


def accel(robot: Robot, q, qd, u) -> np.ndarray:
    """Forward dynamics qdd = M^-1 (u - n), shape (..., n).

    q, qd: joint positions and velocities, shape (..., n); u: joint forces, shape
    (..., n), N m or N. n = NE_g(q, qd, 0) includes friction; M includes G^2 Jm.
    Returns qdd in rad/s^2 or m/s^2. Raises ValueError naming the first sample of the
    (flattened) batch where M(q) is not positive definite.
    """
    lead, (q, qd, u) = states.broadcast(robot, q=q, qd=qd, u=u)
    bias = ne(robot, q, qd, np.zeros_like(qd))
    qdd, failed = composite.solve_inertia(robot, q, u - bias)
    if failed.any():
        raise ValueError(f"M(q) is not positive definite at sample {int(np.argmax(failed))} of the batch (a joint "
                         "that moves no mass?): no forward dynamics there")
    return qdd.reshape(lead + (robot.nv,))


class Simulation(NamedTuple):
    """A simulated motion: times (k,), s; q, qd, qdd, u each (k, ..., n)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    u: np.ndarray


def simulate(robot: Robot, q0, qd0, u, t, *, method: str = "rk4") -> Simulation:
    """Integrate the direct dynamics from (q0, qd0) over the times t.

    q0, qd0: initial state, shape (..., nq) and (..., nv) (n and n for a fixed base; a batch
        of initial states integrates at once).
    u: joint forces: an array over t, shape (k, n) or (k, ..., n), held constant over each
        step (zero-order hold, as a digital controller and MuJoCo's ctrl do); or an
        array (n,) held throughout; or a function u(t, q, qd) -> (..., n), called at
        every stage of the integrator.
    t: sample times, shape (k,), increasing, s; steps may differ.
    method: "rk4", the classical fixed-step fourth-order Runge-Kutta; with a floating base
        its Lie-group form (Munthe-Kaas, RKMK4): the configuration moves by the SE(3)
        exponential (``nedyn.floating.integrate``) of an increment built from the stages'
        velocities through the inverse of its differential (to the order the method needs),
        never by q + v dt, so the quaternion stays unit to rounding.
    Returns Simulation(t, q, qd, qdd, u) at the sample times.
    """
    if method != "rk4":
        raise ValueError(f"method must be 'rk4', got {method!r}")
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError("t must be increasing sample times, shape (k,) with k >= 2")
    lead, (q, qd) = states.broadcast(robot, q=q0, qd=qd0)
    shape = lead + (robot.nv,)
    q, qd = q.reshape(lead + (robot.nq,)).astype(float), qd.reshape(shape).astype(float)
    force = _force(u, t, shape)

    def f(k, tk, q, qd):
        return qd, accel(robot, q, qd, force(k, tk, q, qd))

    step = _lie_rk4_step if robot.floating else _rk4_step
    out_q, out_qd = [q], [qd]
    for k in range(t.size - 1):
        q, qd = step(robot, f, k, t[k], t[k + 1] - t[k], q, qd)
        out_q.append(q)
        out_qd.append(qd)
    Q, QD = np.stack(out_q), np.stack(out_qd)
    U = np.stack([np.broadcast_to(force(k, t[k], Q[k], QD[k]), shape) for k in range(t.size)])
    return Simulation(t, Q, QD, accel(robot, Q, QD, U), U)


def _rk4_step(robot: Robot, f, k: int, tk: float, h: float, q, qd) -> tuple:
    """One classical RK4 step of (q, qd), f(k, t, q, qd) -> (qd, qdd)."""
    k1q, k1v = f(k, tk, q, qd)
    k2q, k2v = f(k, tk + h / 2, q + h / 2 * k1q, qd + h / 2 * k1v)
    k3q, k3v = f(k, tk + h / 2, q + h / 2 * k2q, qd + h / 2 * k2v)
    k4q, k4v = f(k, tk + h, q + h * k3q, qd + h * k3v)
    return q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q), qd + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)


def _lie_rk4_step(robot: Robot, f, k: int, tk: float, h: float, q, v) -> tuple:
    """One RKMK4 step on SE(3) x R^n: the stages at integrate(q, theta_i), the configuration's
    stage rates dexp^-1(theta_i, v_i), the step integrate(q, h/6 (k1 + 2 k2 + 2 k3 + k4))."""
    def stage(theta, tk_, v_):
        q_ = floating.integrate(robot, q, theta)
        rate, vdot = f(k, tk_, q_, v_)
        return floating.dexp_inverse(robot, theta, rate), vdot

    zero = np.zeros_like(v)
    k1q, k1v = stage(zero, tk, v)
    k2q, k2v = stage(h / 2 * k1q, tk + h / 2, v + h / 2 * k1v)
    k3q, k3v = stage(h / 2 * k2q, tk + h / 2, v + h / 2 * k2v)
    k4q, k4v = stage(h * k3q, tk + h, v + h * k3v)
    return (floating.integrate(robot, q, h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)),
            v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v))


def _force(u, t: np.ndarray, shape: tuple) -> Callable:
    """u as a function of (step index, time, q, qd)."""
    if callable(u):
        return lambda k, tk, q, qd: np.asarray(u(tk, q, qd), dtype=float)
    u = np.asarray(u, dtype=float)
    if u.shape == shape[-1:] or u.shape == shape:
        return lambda k, tk, q, qd: u
    if u.shape[:1] == t.shape and u.shape[-1:] == shape[-1:]:
        return lambda k, tk, q, qd: u[k]
    raise ValueError(f"u must be a function, an array ({shape[-1]},), or an array over t "
                     f"({t.size}, ..., {shape[-1]}); got shape {u.shape}")
