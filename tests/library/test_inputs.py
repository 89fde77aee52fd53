"""Inputs to the NE functions: shapes, broadcasting, dtypes; and the Robot's variants."""

import numpy as np
import pytest

import nedyn
import lagrange
from tolerances import COMPLEX_STEP, scaled_error


@pytest.fixture(scope="module")
def puma560():
    return nedyn.load("puma560")


@pytest.mark.parametrize("function,args", [
    ("ne", 3), ("gravity", 1), ("coriolis", 2), ("inertia", 1), ("momentum", 2), ("friction", 1)])
def test_puma560_wrong_shape_names_the_expected_shape(puma560, function, args):
    bad = [np.zeros(6)] * (args - 1) + [np.zeros(5)]
    with pytest.raises(ValueError, match=r"must have shape \(\.\.\., 6\) for robot 'puma560', got shape \(5,\)"):
        getattr(nedyn, function)(puma560, *bad)


def test_puma560_scalar_input_is_refused(puma560):
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 6\)"):
        nedyn.gravity(puma560, 0.0)


def test_puma560_leading_axes_that_do_not_broadcast(puma560):
    with pytest.raises(ValueError, match=r"leading axes do not broadcast: q \(3, 6\), qd \(4, 6\)"):
        nedyn.coriolis(puma560, np.zeros((3, 6)), np.zeros((4, 6)))


def test_puma560_wrench_of_the_wrong_shape(puma560):
    z = np.zeros(6)
    with pytest.raises(ValueError, match=r"wrench must have shape \(\.\.\., 6\)"):
        nedyn.ne(puma560, z, z, z, wrench=np.zeros(3))


def test_puma560_non_numeric_input_is_refused(puma560):
    with pytest.raises(ValueError, match="real or complex numbers"):
        nedyn.gravity(puma560, np.array(["0"] * 6))
    with pytest.raises(ValueError, match="real or complex numbers"):
        nedyn.gravity(puma560, np.zeros(6, dtype=bool))


def test_puma560_integer_arrays_are_accepted(puma560):
    q = [0, 1, 3, 0, 1, 0]
    assert np.array_equal(nedyn.gravity(puma560, q), nedyn.gravity(puma560, np.array(q, dtype=float)))
    assert nedyn.inertia(puma560, q).dtype == np.float64


def test_puma560_trajectory_shapes(puma560):
    q = np.zeros((10, 3, 6))
    assert nedyn.ne(puma560, q, np.zeros(6), np.zeros(6)).shape == (10, 3, 6)
    assert nedyn.inertia(puma560, q).shape == (10, 3, 6, 6)
    assert nedyn.ne(puma560, q, q, q, wrench=np.zeros((3, 6))).shape == (10, 3, 6)


def test_puma560_complex_inputs_give_exact_derivatives(puma560):
    """Complex step through ne: d/dq g(q) dq equals the change of the gravity torque."""
    q, dq = puma560.poses["qn"], np.array([0.3, -0.2, 0.1, 0.5, -0.4, 0.2])
    derivative = lagrange.complex_step(lambda qq: nedyn.gravity(puma560, qq), q, dq)
    h = 1e-6  # central difference, error O(h^2) ~ 1e-12 relative
    central = (nedyn.gravity(puma560, q + h * dq) - nedyn.gravity(puma560, q - h * dq)) / (2 * h)
    assert scaled_error(central, derivative) < 1e-8  # limited by the difference, not the complex step
    assert nedyn.ne(puma560, q + 0j, q, q).dtype == np.complex128


def test_puma560_complex_step_does_not_switch_coulomb_friction(puma560):
    qd = np.array([0.1, -0.1, 0.2, -0.2, 0.3, -0.3])
    dF = lagrange.complex_step(lambda v: nedyn.friction(puma560, v), qd, np.ones(6))
    assert scaled_error(dF, puma560.gear_ratio**2 * puma560.viscous) < COMPLEX_STEP


def test_robot_is_immutable(puma560):
    with pytest.raises(AttributeError):
        puma560.mass = np.zeros(6)
    with pytest.raises(ValueError):
        puma560.mass[0] = 1.0
    with pytest.raises(TypeError):
        puma560.poses["new"] = np.zeros(6)


def test_variants_leave_the_original_alone(puma560):
    rigid = puma560.rigid_body()
    assert np.all(rigid.motor_inertia == 0) and np.all(rigid.viscous == 0) and np.all(rigid.coulomb == 0)
    assert puma560.motor_inertia[0] == 200e-6
    no_friction = puma560.without_friction()
    assert np.array_equal(no_friction.motor_inertia, puma560.motor_inertia)
    assert np.all(no_friction.coulomb == 0)


@pytest.mark.parametrize("T,reason", [
    (np.eye(3), "4x4"),
    (np.diag([1.0, 1.0, 2.0, 1.0]), "not a rigid transform"),
    (np.diag([1.0, 1.0, -1.0, 1.0]), "not a rigid transform"),          # a reflection
    (np.full((4, 4), np.nan), "finite"),
])
def test_puma560_with_base_refuses_a_non_rigid_transform(puma560, T, reason):
    with pytest.raises(ValueError, match=reason):
        puma560.with_base(T)
