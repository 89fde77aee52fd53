"""Physics identities on random DH robots drawn by hypothesis (no reference engine).

Every quantity is checked against something computed another way: M against the
links' kinetic energies, g against the gradient of the potential energy, c against
the Euler-Lagrange equations, the wrench against the Jacobian, all by complex step
on forward kinematics written straight from the DH formulas (tests/lagrange.py).
"""

import dataclasses

import numpy as np
import pytest
from hypothesis import given

import physics_identities as identities
import lagrange
import nedyn
from strategies import dh_tables, random_states, seeds
from tolerances import ROUNDING, scaled_error

from nedyn.dh import rotx, transl


@pytest.mark.parametrize("check", identities.CHECKS)
@given(table=dh_tables(), seed=seeds)
def test_identity_on_random_dh_robots(check, table, seed):
    robot = nedyn.robot_from_dh(table)
    q, qd, qdd = random_states(robot.n, seed, batch=5)
    identities.CHECKS[check](robot, lagrange.dh_model(table), q, qd, qdd)


@given(dh_tables(), seeds)
def test_inertia_is_positive_definite_when_every_link_has_mass(table, seed):
    robot = nedyn.robot_from_dh(table)
    assert np.all(np.linalg.eigvalsh(nedyn.inertia(robot, random_states(robot.n, seed)[0])) > 0)


@given(dh_tables(), seeds)
def test_link_poses_follow_the_dh_formulas(table, seed):
    robot = nedyn.robot_from_dh(table)
    q, _, _ = random_states(robot.n, seed)
    assert scaled_error(nedyn.link_poses(robot, q), lagrange.dh_frames(table, q)) < ROUNDING


def modified_twin(table: nedyn.DHTable) -> nedyn.DHTable:
    """The modified-DH description of a standard-DH robot.

    Modified frame i is standard frame i-1 moved by joint i; standard frame i is it
    followed by Tx(a_i) Rx(alpha_i). So the modified row i takes a_{i-1}, alpha_{i-1},
    and link i's centre of mass and inertia are carried through Tx(a_i) Rx(alpha_i).
    """
    rows, a_prev, alpha_prev = [], 0.0, 0.0
    for j in table.joints:
        A = transl(j.a, 0, 0) @ rotx(j.alpha)
        R = A[:3, :3]
        rows.append(dataclasses.replace(
            j, a=a_prev, alpha=alpha_prev,
            com=tuple(R @ np.array(j.com) + A[:3, 3]),
            inertia=tuple(map(tuple, R @ np.array(j.inertia) @ R.T))))
        a_prev, alpha_prev = j.a, j.alpha
    return dataclasses.replace(table, convention="modified", joints=tuple(rows))


@given(dh_tables(), seeds)
def test_modified_dh_twin_equals_standard_dh(table, seed):
    standard, modified = nedyn.robot_from_dh(table), nedyn.robot_from_dh(modified_twin(table))
    q, qd, qdd = random_states(standard.n, seed)
    assert scaled_error(nedyn.ne(modified, q, qd, qdd), nedyn.ne(standard, q, qd, qdd)) < ROUNDING
    assert scaled_error(nedyn.inertia(modified, q), nedyn.inertia(standard, q)) < ROUNDING


@pytest.mark.parametrize("check", identities.CHECKS)
@given(table=dh_tables(convention="modified"), seed=seeds)
def test_identity_on_random_modified_dh_robots(check, table, seed):
    """The identities again, on robots described in modified DH from the start."""
    robot = nedyn.robot_from_dh(table)
    q, qd, qdd = random_states(robot.n, seed, batch=5)
    identities.CHECKS[check](robot, lagrange.dh_model(table), q, qd, qdd)
