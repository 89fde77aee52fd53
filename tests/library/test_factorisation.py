"""The modified NE and the factorisation c = S qd, on random DH chains and URDF trees."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given

import nedyn
import reference
from strategies import dh_tables, random_states, seeds
from tolerances import ROUNDING, scaled_error
from urdf_trees import to_urdf, trees

# Pinocchio's Christoffel C against Kawasaki's polarisation (issue 5): 1e-10 relative.
CHRISTOFFEL_VS_PINOCCHIO = 1e-10
METHODS = ("modified", "christoffel")


def dh_robot(table):
    return nedyn.robot_from_dh(table)


def tree_robot(tmp_path_factory, tree):
    path = tmp_path_factory.mktemp("tree") / "tree.urdf"
    path.write_text(to_urdf(tree))
    return nedyn.load(path)


def _robots():
    """Hypothesis strategies for the two kinds of robot, as (robot factory, strategy)."""
    return {"dh": dh_tables(), "tree": trees()}


def make(kind, drawn, tmp_path_factory):
    return dh_robot(drawn) if kind == "dh" else tree_robot(tmp_path_factory, drawn)


@pytest.mark.parametrize("kind", ["dh", "tree"])
def test_consistency_nehat_with_qdr_equal_qd_is_ne_to_the_last_bit(kind, tmp_path_factory):
    @given(drawn=_robots()[kind], seed=seeds)
    def check(drawn, seed):
        robot = make(kind, drawn, tmp_path_factory)
        q, qd, qdd = random_states(robot.n, seed)
        for gravity in (True, False):
            hat = nedyn.ne_modified(robot, q, qd, qd.copy(), qdd, gravity=gravity)
            assert np.array_equal(hat, nedyn.ne(robot.without_friction(), q, qd, qdd, gravity=gravity))
    check()


@pytest.mark.parametrize("kind", ["dh", "tree"])
def test_nehat_is_linear_in_the_reference_velocity(kind, tmp_path_factory):
    @given(drawn=_robots()[kind], seed=seeds)
    def check(drawn, seed):
        robot = make(kind, drawn, tmp_path_factory)
        q, qd, x = random_states(robot.n, seed)
        y, zero = np.random.default_rng(seed).uniform(-2, 2, q.shape), np.zeros_like(q)
        hat = lambda r: nedyn.ne_modified(robot, q, qd, r, zero, gravity=False)  # noqa: E731
        assert scaled_error(hat(2.5 * x - 1.5 * y), 2.5 * hat(x) - 1.5 * hat(y)) < ROUNDING
    check()


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("kind", ["dh", "tree"])
def test_factorisation_properties(kind, method, tmp_path_factory):
    """S qd = c; Mdot - 2S skew-symmetric; Mdot = S + S^T (with the exact Mdot)."""
    @given(drawn=_robots()[kind], seed=seeds)
    def check(drawn, seed):
        robot = make(kind, drawn, tmp_path_factory)
        q, qd, _ = random_states(robot.n, seed)
        S = nedyn.coriolis_matrix(robot, q, qd, method=method)
        Mdot = nedyn.inertia_derivative(robot, q, qd)
        assert scaled_error(np.einsum("...ij,...j->...i", S, qd), nedyn.coriolis(robot, q, qd)) < ROUNDING
        K = Mdot - 2 * S
        assert np.abs(K + np.swapaxes(K, -1, -2)).max() <= ROUNDING * max(1.0, np.abs(Mdot).max())
        assert scaled_error(S + np.swapaxes(S, -1, -2), Mdot) < ROUNDING
    check()


@given(table=dh_tables(), seed=seeds)
def test_inertia_derivative_is_the_time_derivative_of_m(table, seed):
    robot = dh_robot(table)
    q, qd, _ = random_states(robot.n, seed)
    h = 1e-6   # central difference: error O(h^2) ~ 1e-12, cancellation ~ 1e-10
    central = (nedyn.inertia(robot, q + h * qd) - nedyn.inertia(robot, q - h * qd)) / (2 * h)
    assert scaled_error(nedyn.inertia_derivative(robot, q, qd), central) < 1e-8


@given(table=dh_tables(), seed=seeds)
def test_christoffel_matrix_equals_pinocchio(table, seed):
    robot = dh_robot(table)
    q, qd, _ = random_states(robot.n, seed)
    with reference.engine("pinocchio").load(robot, "canonical") as pin:
        C = pin.coriolis_matrix(q, qd)
    assert scaled_error(nedyn.coriolis_matrix(robot, q, qd, method="christoffel"), C) < CHRISTOFFEL_VS_PINOCCHIO


@given(tree=trees(), seed=seeds)
def test_christoffel_matrix_equals_pinocchio_on_trees(tmp_path_factory, tree, seed):
    robot = tree_robot(tmp_path_factory, tree)
    q, qd, _ = random_states(robot.n, seed)
    with reference.engine("pinocchio").load(robot, "canonical") as pin:
        C = pin.coriolis_matrix(q, qd)
    assert scaled_error(nedyn.coriolis_matrix(robot, q, qd, method="christoffel"), C) < CHRISTOFFEL_VS_PINOCCHIO


@given(seed=seeds)
def test_planar2r_s_equals_the_christoffel_c(seed):
    robot = nedyn.load("planar2r")
    q, qd, _ = random_states(2, seed, scale=np.pi)
    S, C = (nedyn.coriolis_matrix(robot, q, qd, method=m) for m in METHODS)
    assert scaled_error(S, C) < ROUNDING
    # and both are the closed form: S = m2 l1 d2 sin q2 [[-qd2, -(qd1 + qd2)], [qd1, 0]]
    h = 5.0 * 1.0 * 0.5 * np.sin(q[:, 1])
    closed = np.stack([np.stack([-h * qd[:, 1], -h * (qd[:, 0] + qd[:, 1])], -1),
                       np.stack([h * qd[:, 0], 0 * h], -1)], -2)
    assert scaled_error(C, closed) < ROUNDING


def test_s_differs_from_c_on_3d_arms_and_not_for_point_masses():
    robot = nedyn.load("ur5").rigid_body()
    q, qd = np.random.default_rng(0).uniform(-2, 2, (2, 6))
    S, C = (nedyn.coriolis_matrix(robot, q, qd, method=m) for m in METHODS)
    assert scaled_error(S, C) > 0.1              # two different factorisations, both valid
    point_masses = dataclasses.replace(robot, inertia_com=np.zeros((6, 3, 3)))
    S, C = (nedyn.coriolis_matrix(point_masses, q, qd, method=m) for m in METHODS)
    assert scaled_error(S, C) < ROUNDING


def test_unknown_method_is_refused():
    robot = nedyn.load("planar2r")
    with pytest.raises(ValueError, match="method must be 'modified' or 'christoffel'"):
        nedyn.coriolis_matrix(robot, np.zeros(2), np.zeros(2), method="kawasaki")


def test_motor_inertia_enters_nehat_with_the_acceleration_argument():
    robot = nedyn.load("puma560")
    q, qd, qdr, qdd = np.random.default_rng(1).uniform(-1, 1, (4, 6))
    difference = nedyn.ne_modified(robot, q, qd, qdr, qdd) - nedyn.ne_modified(robot.rigid_body(), q, qd, qdr, qdd)
    assert scaled_error(difference, robot.reflected_motor_inertia * qdd) < ROUNDING


