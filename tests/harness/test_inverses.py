"""The harness's Cartesian inertia records (reference/check/inverses.py): states where it is
undefined left out and counted, errors divided by the conditioning of J M^-1 J^T, and
wrong answers caught however near a singularity the states are."""

from __future__ import annotations

import numpy as np
import pytest

import nedyn
import reference
from nedyn.quantities import QUANTITIES
from reference.check import inverses
from reference.check.compare import UNDEFINED, Record, compare
from reference.check.sampling import States


def states(robot, q) -> States:
    q = np.atleast_2d(q)
    zero = np.zeros((len(q), robot.nv))
    return States(tuple(f"state {k}" for k in range(len(q))), q, zero, zero, zero)


def record(model="arm") -> Record:
    return Record(model, "engine", "canonical", "cartesian_inertia", budget=1e-12)


def judged(robot, Lambda, s) -> Record:
    return inverses.judge(QUANTITIES["cartesian_inertia"].inverse_of, record(robot.name), robot, Lambda, s)


def near_the_wrist_singularity(robot, count=4):
    """UR5 states with the wrist joint 5 at 1e-4 rad from its singularity: cond(J M^-1 J^T)
    from 1e10 to 1e12, just short of where it counts as singular."""
    q = np.random.default_rng(7).uniform(-2, 2, (count, robot.n))
    q[:, 4] = 1e-4
    return q


def test_a_second_correct_inversion_agrees_however_ill_conditioned_the_state():
    """numpy's inverse of nedyn's own J M^-1 J^T differs from nedyn's Lambda (SVD of
    L^-1 J^T, or J^-T M J^-1) by rounding times cond, 1e10 and more here: an agreement."""
    ur5 = nedyn.load("ur5")
    s = states(ur5, near_the_wrist_singularity(ur5))
    A = nedyn.inverse_cartesian_inertia(ur5, s.q)
    eigenvalues = np.linalg.eigvalsh(A)
    assert np.all(eigenvalues[:, -1] / eigenvalues[:, 0] > 5e9)
    found = judged(ur5, np.linalg.inv(A), s)
    assert found.status == "agree" and not found.disagrees and found.max_rel_err < 1e-14, found
    assert "errors divided by cond(J M^-1 J^T)" in found.evidence


def test_a_wrong_cartesian_inertia_disagrees_at_the_regular_states_of_a_sample():
    """A 1e-6 relative error in one entry, at every state (what a model error does): past
    the budget once divided by cond at a regular state (cond 6e2 to 5e4 here). At the
    states near the singularity it is not (no comparison can see an error below cond
    ulps there: rounding moves Lambda that much), so a sample needs regular states, as
    the harness's have: the record names the regular state as the worst."""
    ur5 = nedyn.load("ur5")
    q = np.vstack([np.random.default_rng(8).uniform(-2, 2, (2, ur5.n)), near_the_wrist_singularity(ur5)])
    s = states(ur5, q)
    wrong = nedyn.cartesian_inertia(ur5, s.q)
    wrong[:, 2, 2] *= 1 + 1e-6
    found = judged(ur5, wrong, s)
    assert found.disagrees and found.worst_joint == "vz, vz" and found.worst_state in ("state 0", "state 1"), found
    near = judged(ur5, wrong[2:], states(ur5, q[2:]))
    assert not near.disagrees, near


def test_singular_states_are_left_out_and_counted():
    """Puma 560: qz stretches the arm and aligns joints 4 and 6 (rank 5): left out."""
    puma = nedyn.load("puma560")
    q = np.stack([puma.poses["qn"], puma.poses["qz"], puma.poses["qn"] + 0.1, puma.poses["qz"]])
    s = states(puma, q)
    Lambda = np.full((4, 6, 6), np.nan)                    # nothing asked at the singular ones
    Lambda[[0, 2]] = nedyn.cartesian_inertia(puma, q[[0, 2]])
    found = judged(puma, Lambda, s)
    assert found.status == "agree" and found.evidence["states left out, J M^-1 J^T singular"] == 2
    assert len(found.error_by_state) == 2 and found.worst_state in ("state 0", "state 2")


def test_a_robot_that_moves_its_frame_in_fewer_than_six_directions_has_none():
    planar = nedyn.load("planar2r")
    s = states(planar, np.random.default_rng(9).uniform(-1, 1, (3, 2)))
    found = judged(planar, np.zeros((3, 6, 6)), s)
    assert found.status == "unsupported" and UNDEFINED in found.evidence
    assert found.cause == ("the Cartesian inertia is undefined at every sampled state: J M^-1 J^T is singular: fewer "
                           "than six independent directions move frame 'link2' (2 coordinates move it)")


def test_an_engine_answer_that_is_not_finite_is_its_fault():
    ur5 = nedyn.load("ur5")
    s = states(ur5, np.random.default_rng(10).uniform(-2, 2, (3, ur5.n)))
    Lambda = nedyn.cartesian_inertia(ur5, s.q)
    Lambda[1, 0, 3] = np.nan
    found = judged(ur5, Lambda, s)
    assert found.evidence == {"not finite": "engine", "explains": "engine"} and found.worst_state == "state 1"
    assert found.worst_joint == "vx, wx"


@pytest.mark.parametrize("engine,mode", [("pinocchio", "canonical"), ("mujoco", "canonical"), ("rtb", "native")])
def test_the_engines_cartesian_inertia_agrees_on_the_puma_560(engine, mode):
    """Through compare(), with the Puma's motor inertia: Pinocchio's Delassus matrix (its
    armature), MuJoCo's J and M, the toolbox's inertia_x (its Jm and G)."""
    from reference.check.sampling import sample

    puma = nedyn.load("puma560")
    assert np.any(puma.motor_inertia)
    s = sample(puma, 4, 0)
    with reference.engine(engine).load(puma, mode) as instance:
        found = compare(instance, "cartesian_inertia", s, "puma560")
    assert found.status == "agree" and found.max_rel_err < 1e-14, found
    assert found.evidence["states left out, J M^-1 J^T singular"] > 0         # qz, qr and qs are singular


def test_the_toolbox_refuses_a_robot_without_six_joints_and_says_why():
    planar = nedyn.load("planar2r")
    from reference.check.sampling import sample

    with reference.engine("rtb").load(planar, "native") as instance:
        found = compare(instance, "cartesian_inertia", sample(planar, 2, 0), "planar2r")
    assert found.status == "unsupported" and "inertia_x is J^-T M J^-1, defined for six joints" in found.cause
