"""Physics identities every robot must satisfy, each checked against something computed
another way (see lagrange.py). Shared by the DH tests and the URDF tree tests.

Each check takes the Robot, its independent Lagrangian model and a batch of states.
"""

import numpy as np

import lagrange
import nedyn
from tolerances import BATCH, COMPLEX_STEP, ROUNDING, scaled_error


def mv(M, x):
    return np.einsum("...ij,...j->...i", M, x)


def inertia_symmetric_positive(robot, model, q, qd, qdd):
    M = nedyn.inertia(robot, q)
    assert scaled_error(M, np.swapaxes(M, -1, -2)) < ROUNDING
    assert np.linalg.eigvalsh(M).min() > -ROUNDING * max(1.0, np.abs(M).max())


def inertia_columns_are_ne0(robot, model, q, qd, qdd):
    M = nedyn.inertia(robot, q)
    for i in range(robot.n):
        column = nedyn.ne(robot, q, np.zeros(robot.n), np.eye(robot.n)[i], gravity=False)
        assert scaled_error(M[..., :, i], column) < ROUNDING


def ne_is_the_sum_of_its_terms(robot, model, q, qd, qdd):
    parts = (mv(nedyn.inertia(robot, q), qdd) + nedyn.coriolis(robot, q, qd)
             + nedyn.gravity(robot, q) + nedyn.friction(robot, qd))
    assert scaled_error(nedyn.ne(robot, q, qd, qdd), parts) < ROUNDING
    assert scaled_error(nedyn.ne(robot, q, qd, qdd, gravity=False), parts - nedyn.gravity(robot, q)) < ROUNDING


def momentum_is_inertia_times_velocity(robot, model, q, qd, qdd):
    p = nedyn.momentum(robot, q, qd)
    assert scaled_error(p, mv(nedyn.inertia(robot, q), qd)) < ROUNDING
    assert scaled_error(p, nedyn.ne(robot, q, np.zeros(robot.n), qd, gravity=False)) < ROUNDING


def kinetic_energy_is_the_sum_of_link_energies(robot, model, q, qd, qdd):
    from_M = 0.5 * np.einsum("...i,...ij,...j->...", qd, nedyn.inertia(robot, q), qd)
    assert scaled_error(from_M, lagrange.kinetic_energy(model, q, qd)) < COMPLEX_STEP


def gravity_is_the_gradient_of_the_potential(robot, model, q, qd, qdd):
    grad_V = lagrange.gradient(lambda qq: lagrange.potential_energy(model, qq), q)
    assert scaled_error(nedyn.gravity(robot, q), grad_V) < COMPLEX_STEP


def coriolis_satisfies_euler_lagrange(robot, model, q, qd, qdd):
    """c = Mdot qd - 1/2 d/dq (qd^T M qd), the Lagrangian velocity terms."""
    Mdot = lagrange.complex_step(lambda qq: nedyn.inertia(robot, qq), q, qd)
    dT_dq = lagrange.gradient(lambda qq: np.einsum("...i,...ij,...j->...", qd, nedyn.inertia(robot, qq), qd), q)
    assert scaled_error(nedyn.coriolis(robot, q, qd), mv(Mdot, qd) - 0.5 * dT_dq) < COMPLEX_STEP


def batch_equals_loop(robot, model, q, qd, qdd):
    batch = q.shape[0]
    q = q.reshape(batch, 1, robot.n)  # leading axes (batch, 1) broadcast against qd (batch, n)
    # entry [k, k] of a (batch, batch, ...) result is sample k; [k, 0] for functions of q alone
    results = {
        "ne": (nedyn.ne(robot, q, qd, qdd), lambda x, k: x[k, k], lambda k: nedyn.ne(robot, q[k, 0], qd[k], qdd[k])),
        "coriolis": (nedyn.coriolis(robot, q, qd), lambda x, k: x[k, k], lambda k: nedyn.coriolis(robot, q[k, 0], qd[k])),
        "momentum": (nedyn.momentum(robot, q, qd), lambda x, k: x[k, k], lambda k: nedyn.momentum(robot, q[k, 0], qd[k])),
        "gravity": (nedyn.gravity(robot, q), lambda x, k: x[k, 0], lambda k: nedyn.gravity(robot, q[k, 0])),
        "inertia": (nedyn.inertia(robot, q), lambda x, k: x[k, 0], lambda k: nedyn.inertia(robot, q[k, 0])),
    }
    assert results["ne"][0].shape == (batch, batch, robot.n)
    assert results["inertia"][0].shape == (batch, 1, robot.n, robot.n)
    for name, (batched, pick, one) in results.items():
        for k in range(batch):
            assert scaled_error(pick(batched, k), one(k)) <= BATCH, name


def wrench_adds_jacobian_transpose_times_wrench(robot, model, q, qd, qdd, frame_index=-1, frame=None):
    w = np.random.default_rng(0).normal(size=(q.shape[0], 6))
    J = lagrange.frame_jacobian(model, q, frame_index)
    du = nedyn.ne(robot, q, qd, qdd, wrench=w, wrench_frame=frame) - nedyn.ne(robot, q, qd, qdd)
    assert scaled_error(du, np.einsum("...ji,...j->...i", J, w)) < COMPLEX_STEP


CHECKS = {f.__name__: f for f in (
    inertia_symmetric_positive, inertia_columns_are_ne0, ne_is_the_sum_of_its_terms,
    momentum_is_inertia_times_velocity, kinetic_energy_is_the_sum_of_link_energies,
    gravity_is_the_gradient_of_the_potential, coriolis_satisfies_euler_lagrange, batch_equals_loop,
    wrench_adds_jacobian_transpose_times_wrench)}
