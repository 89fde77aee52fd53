"""An independent Euler-Lagrange reference for DH robots, for the tests.

Forward kinematics straight from the DH formulas (not from nedyn's Robot), link
velocities and energies from it, and derivatives by complex step (exact to
rounding: f'(x) dx = Im f(x + i h dx) / h with h = 1e-20, no cancellation).
"""

from typing import Callable, NamedTuple

import numpy as np

H = 1e-20


def _rotx(t):
    c, s = np.cos(t), np.sin(t)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([one, zero, zero, zero], -1), np.stack([zero, c, -s, zero], -1),
                     np.stack([zero, s, c, zero], -1), np.stack([zero, zero, zero, one], -1)], -2)


def _rotz(t):
    c, s = np.cos(t), np.sin(t)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([c, -s, zero, zero], -1), np.stack([s, c, zero, zero], -1),
                     np.stack([zero, zero, one, zero], -1), np.stack([zero, zero, zero, one], -1)], -2)


def _trans(x, y, z, like):
    T = np.zeros(np.shape(like) + (4, 4), dtype=np.result_type(like, x, y, z, float))
    T[..., 0, 0] = T[..., 1, 1] = T[..., 2, 2] = T[..., 3, 3] = 1
    T[..., 0, 3], T[..., 1, 3], T[..., 2, 3] = x, y, z
    return T


def dh_frames(table, q):
    """World poses of the DH link frames, shape q.shape[:-1] + (n, 4, 4), from the
    DH formulas of the table's convention. q may be complex."""
    q = np.asarray(q)
    T = np.broadcast_to(np.asarray(table.base, dtype=float), q.shape[:-1] + (4, 4)).astype(
        np.result_type(q, float))
    frames = []
    for i, j in enumerate(table.joints):
        qi = q[..., i] + j.offset
        theta = qi + j.theta if j.type == "revolute" else j.theta + 0 * qi
        d = qi + j.d if j.type == "prismatic" else j.d + 0 * qi
        if table.convention == "standard":
            A = _rotz(theta) @ _trans(0, 0, d, qi) @ _trans(j.a, 0, 0, qi) @ _rotx(j.alpha + 0 * qi)
        else:
            A = _rotx(j.alpha + 0 * qi) @ _trans(j.a, 0, 0, qi) @ _rotz(theta) @ _trans(0, 0, d, qi)
        T = T @ A
        frames.append(T)
    return np.stack(frames, axis=-3)


def complex_step(f, x, dx):
    """Directional derivative f'(x) dx by complex step."""
    return np.imag(f(np.asarray(x) + 1j * H * np.asarray(dx))) / H


class Model(NamedTuple):
    """A rigid multibody for the Lagrangian reference: a function from q (..., n) to the
    world poses of its links (..., L, 4, 4), and each link's inertial parameters in its
    own frame (mass (L,), com (L, 3), inertia about the com (L, 3, 3)), the reflected
    motor inertias G^2 Jm (n,) and the world gravity (3,)."""

    frames: Callable
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    reflected: np.ndarray
    gravity: np.ndarray


def dh_model(table) -> Model:
    """The Lagrangian model of a DH table, from the DH formulas."""
    return Model(lambda q: dh_frames(table, q),
                 np.array([j.mass for j in table.joints]), np.array([j.com for j in table.joints]),
                 np.array([j.inertia for j in table.joints]),
                 np.array([j.gear_ratio ** 2 * j.motor_inertia for j in table.joints]),
                 np.asarray(table.gravity, dtype=float))


def _com_world(model: Model, q):
    T = model.frames(q)
    return np.einsum("...ij,...j->...i", T[..., :3, :3], model.com) + T[..., :3, 3]


def link_velocities(model: Model, q, qd):
    """World linear velocity of each centre of mass and world angular velocity of
    each link, both shape (..., L, 3), by complex-step differentiation of the frames."""
    v = complex_step(lambda qq: _com_world(model, qq), q, qd)
    R = model.frames(q)[..., :3, :3].real
    Rdot = complex_step(lambda qq: model.frames(qq)[..., :3, :3], q, qd)
    W = Rdot @ np.swapaxes(R, -1, -2)          # skew(omega) = Rdot R^T
    omega = np.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], axis=-1)
    return v, omega, R


def kinetic_energy(model: Model, q, qd):
    """Sum of the links' kinetic energies (translation of the centre of mass plus
    rotation about it, inertia turned into the world) plus the motors' 1/2 G^2 Jm qd^2."""
    v, omega, R = link_velocities(model, q, qd)
    I_world = R @ model.inertia @ np.swapaxes(R, -1, -2)
    rot = np.einsum("...i,...ij,...j->...", omega, I_world, omega)
    trans = model.mass * np.einsum("...i,...i->...", v, v)
    return 0.5 * (trans + rot).sum(-1) + 0.5 * (model.reflected * qd ** 2).sum(-1)


def potential_energy(model: Model, q):
    """V(q) = -sum m_i g . p_ci(q), with g the world gravity."""
    return -(model.mass * (_com_world(model, q) @ model.gravity)).sum(-1)


def gradient(f, q):
    """df/dq by complex step, shape q.shape."""
    q = np.asarray(q, dtype=float)
    return np.stack([complex_step(f, q, np.eye(q.shape[-1])[k]) for k in range(q.shape[-1])], -1)


def frame_jacobian(model: Model, q, link: int = -1):
    """Geometric Jacobian of a link frame, expressed in that frame: (v, omega) rows,
    shape (..., 6, n)."""
    n = np.shape(q)[-1]
    cols = []
    R = model.frames(q)[..., link, :3, :3].real
    for k in range(n):
        dT = complex_step(lambda qq: model.frames(qq)[..., link, :, :], q, np.eye(n)[k])
        v = np.einsum("...ji,...j->...i", R, dT[..., :3, 3])
        W = np.swapaxes(R, -1, -2) @ dT[..., :3, :3]       # skew(omega in the frame) = R^T Rdot
        cols.append(np.concatenate([v, np.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], -1)], -1))
    return np.stack(cols, axis=-1)
