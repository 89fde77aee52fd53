"""Corke's Puma 560 (mdl_puma560): the published figures, gravity off, upside down."""

import numpy as np
import pytest

import nedyn
from nedyn.dh import rotx
from tolerances import ROUNDING, half_unit_in_last_digit, scaled_error

# gravload(qn) as printed by Corke's toolboxes (RTB for MATLAB, RTSX), N m
GRAVLOAD_QN = ("0", "31.63988", "6.035138", "0", "0.0282528", "0")


@pytest.fixture(scope="module")
def puma560():
    return nedyn.load("puma560")


@pytest.mark.parametrize("joint", range(6))
def test_puma560_gravload_at_qn_matches_published(puma560, joint):
    printed = GRAVLOAD_QN[joint]
    g = nedyn.gravity(puma560, puma560.poses["qn"])
    # a printed "0" is exact: allow only rounding of the NE sums
    budget = half_unit_in_last_digit(printed) if printed != "0" else ROUNDING
    assert abs(g[joint] - float(printed)) <= budget


def test_puma560_ne_at_rest_equals_gravload(puma560):
    qn, zero = puma560.poses["qn"], np.zeros(6)
    assert np.array_equal(nedyn.ne(puma560, qn, zero, zero), nedyn.gravity(puma560, qn))


def test_puma560_rest_without_gravity_is_zero(puma560):
    qn, zero = puma560.poses["qn"], np.zeros(6)
    assert np.array_equal(nedyn.ne(puma560, qn, zero, zero, gravity=False), zero)
    assert np.array_equal(nedyn.gravity(puma560.with_gravity([0, 0, 0]), qn), zero)


def test_puma560_upside_down_negates_gravity(puma560):
    qn = puma560.poses["qn"]
    upside_down = puma560.with_base(rotx(np.pi))
    assert scaled_error(nedyn.gravity(upside_down, qn), -nedyn.gravity(puma560, qn)) < ROUNDING


def test_puma560_base_translation_changes_nothing(puma560):
    qn = puma560.poses["qn"]
    moved = puma560.with_base(np.array([[1, 0, 0, 0.3], [0, 1, 0, -2], [0, 0, 1, 5], [0, 0, 0, 1.0]]))
    assert np.array_equal(nedyn.gravity(moved, qn), nedyn.gravity(puma560, qn))


def test_puma560_friction_as_in_the_toolbox(puma560):
    """F = G^2 B qd + |G| Tc+ (qd > 0) or |G| Tc- (qd < 0), on the motor side."""
    qd = np.array([0.5, -0.5, 0.0, 1.0, -2.0, 0.1])
    G, B = puma560.gear_ratio, puma560.viscous
    Tc = np.where(qd > 0, puma560.coulomb[:, 0], np.where(qd < 0, puma560.coulomb[:, 1], 0))
    expected = G**2 * B * qd + np.abs(G) * Tc
    assert scaled_error(nedyn.friction(puma560, qd), expected) < ROUNDING
    # joint 1: G = -62.6111, B = 1.48e-3, Tc+ = 0.395, so at qd1 = 0.5 rad/s:
    assert nedyn.friction(puma560, qd)[0] == pytest.approx(62.6111**2 * 1.48e-3 * 0.5 + 62.6111 * 0.395)
    q = puma560.poses["qn"]
    qdd = np.array([0.1, 0.2, -0.3, 0.4, 0.5, -0.6])
    with_friction = nedyn.ne(puma560, q, qd, qdd)
    assert scaled_error(with_friction - nedyn.ne(puma560.without_friction(), q, qd, qdd),
                        nedyn.friction(puma560, qd)) < ROUNDING


def test_puma560_motor_inertia_on_the_diagonal(puma560):
    q = puma560.poses["qn"]
    dM = nedyn.inertia(puma560, q) - nedyn.inertia(puma560.rigid_body(), q)
    assert scaled_error(dM, np.diag(puma560.gear_ratio**2 * puma560.motor_inertia)) < ROUNDING
    # joint 1: G^2 Jm = 62.6111^2 * 200e-6 = 0.78403 kg m^2
    assert dM[0, 0] == pytest.approx(0.78403, abs=5e-6)


def test_puma560_coriolis_and_gravity_exclude_friction(puma560):
    q, qd = puma560.poses["qn"], np.full(6, 0.7)
    assert np.array_equal(nedyn.coriolis(puma560, q, qd), nedyn.coriolis(puma560.rigid_body(), q, qd))
    assert np.array_equal(nedyn.gravity(puma560, q), nedyn.gravity(puma560.rigid_body(), q))


def test_puma560_lint_names_links_that_break_the_triangle_inequality(puma560):
    """Corke's link 1 and link 3 inertias are not those of real bodies (MuJoCo refuses them)."""
    assert [m.split(":")[0] for m in puma560.lint] == ["link of joint 1 ('q1')", "link of joint 3 ('q3')"]
