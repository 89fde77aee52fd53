"""De Luca's 2R planar arm against its closed-form Euler-Lagrange model.

Two thin uniform rods (m1 = 10 kg, m2 = 5 kg, l1 = l2 = 1 m) in a vertical plane:
with d_i = l_i / 2 and I_i = m_i l_i^2 / 12 about the centre of mass,

    d11 = I1 + m1 d1^2 + I2 + m2 (l1^2 + d2^2 + 2 l1 d2 cos q2)
    d12 = I2 + m2 (d2^2 + l1 d2 cos q2),   d22 = I2 + m2 d2^2
    c1  = -m2 l1 d2 sin q2 (2 qd1 qd2 + qd2^2),   c2 = m2 l1 d2 sin q2 qd1^2
    g1  = (m1 d1 + m2 l1) g0 cos q1 + m2 d2 g0 cos(q1 + q2),   g2 = m2 d2 g0 cos(q1 + q2)
"""

import numpy as np
import pytest
from hypothesis import given

import nedyn
from strategies import random_states, seeds
from tolerances import ROUNDING, scaled_error

M1, M2, L1, L2, G0 = 10.0, 5.0, 1.0, 1.0, 9.81
D1, D2 = L1 / 2, L2 / 2
I1, I2 = M1 * L1**2 / 12, M2 * L2**2 / 12


def closed_form(q, qd):
    """M (..., 2, 2), c (..., 2), g (..., 2) of the 2R arm."""
    c2, s2 = np.cos(q[..., 1]), np.sin(q[..., 1])
    d11 = I1 + M1 * D1**2 + I2 + M2 * (L1**2 + D2**2 + 2 * L1 * D2 * c2)
    d12 = I2 + M2 * (D2**2 + L1 * D2 * c2)
    d22 = I2 + M2 * D2**2 + 0 * c2
    M = np.stack([np.stack([d11, d12], -1), np.stack([d12, d22], -1)], -2)
    h = M2 * L1 * D2 * s2
    c = np.stack([-h * (2 * qd[..., 0] * qd[..., 1] + qd[..., 1] ** 2), h * qd[..., 0] ** 2], -1)
    c12 = np.cos(q[..., 0] + q[..., 1])
    g = np.stack([(M1 * D1 + M2 * L1) * G0 * np.cos(q[..., 0]) + M2 * D2 * G0 * c12,
                  M2 * D2 * G0 * c12], -1)
    return M, c, g


@pytest.fixture(scope="module")
def planar2r():
    return nedyn.load("planar2r")


TERMS = {  # nedyn's term, and its index in closed_form's (M, c, g)
    "inertia": (lambda robot, q, qd: nedyn.inertia(robot, q), 0),
    "coriolis": (lambda robot, q, qd: nedyn.coriolis(robot, q, qd), 1),
    "gravity": (lambda robot, q, qd: nedyn.gravity(robot, q), 2),
}


@pytest.mark.parametrize("term", TERMS)
@given(seed=seeds)
def test_planar2r_term_matches_closed_form(planar2r, term, seed):
    q, qd, _ = random_states(2, seed, scale=np.pi)
    compute, index = TERMS[term]
    assert scaled_error(compute(planar2r, q, qd), closed_form(q, qd)[index]) < ROUNDING


@given(seed=seeds)
def test_planar2r_complete_inverse_dynamics(planar2r, seed):
    q, qd, qdd = random_states(2, seed, scale=np.pi)
    M, c, g = closed_form(q, qd)
    expected = np.einsum("...ij,...j->...i", M, qdd) + c + g
    assert scaled_error(nedyn.ne(planar2r, q, qd, qdd), expected) < ROUNDING


def test_planar2r_lecture_end_poses(planar2r):
    """The lecture's end poses at rest: at (0, 90 deg) link 1 is horizontal and link 2
    points straight up, so u1 = (m1 d1 + m2 l1) g0 balances the link weights and u2 = 0;
    at (90, -180 deg) link 1 points up with link 2 folded back along it, a free
    equilibrium, u = 0."""
    u = nedyn.gravity(planar2r, planar2r.poses["goal"])
    assert u[0] == pytest.approx((M1 * D1 + M2 * L1) * G0, rel=1e-15)
    assert abs(u[1]) < 1e-13
    assert np.abs(nedyn.gravity(planar2r, planar2r.poses["start"])).max() < 1e-13  # free equilibrium
