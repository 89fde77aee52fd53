"""Direct dynamics through the NE routine, and simulation."""

import numpy as np
import pytest
from hypothesis import given

import findings
import nedyn
import reference
from reference.mujoco_adapter import MujocoEngine
from strategies import dh_tables, random_states, seeds
from tolerances import ROUNDING, scaled_error

# forward dynamics against Pinocchio's aba and MuJoCo's mj_forward (issue 5): 1e-10
FORWARD_VS_ENGINES = 1e-10
# a 2 s simulation against MuJoCo's RK4 with the same step (issue 5): final state 1e-8
SIMULATION_VS_MUJOCO = 1e-8


@given(table=dh_tables(), seed=seeds)
def test_accel_then_ne_returns_u(table, seed):
    robot = nedyn.robot_from_dh(table)
    q, qd, u = random_states(robot.n, seed)
    qdd = nedyn.accel(robot, q, qd, u)
    assert scaled_error(nedyn.ne(robot, q, qd, qdd), u) < ROUNDING


@pytest.mark.parametrize("model", ["puma560", "stanford", "ur5", "talos_reduced"])
def test_accel_agrees_with_pinocchio_aba_and_mujoco(model):
    robot = nedyn.load(model).without_friction()       # the engines model armature, not friction
    q, qd, u = np.random.default_rng(3).uniform(-2, 2, (3, 5, robot.n))
    ours = nedyn.accel(robot, q, qd, u)
    with reference.engine("pinocchio").load(robot, "canonical") as pin:
        aba = pin.forward_dynamics(q, qd, u)
    with MujocoEngine(raw_inertia=True).load(robot, "canonical") as mj:
        forward = mj.forward_dynamics(q, qd, u)
    for name, theirs in (("pinocchio aba", aba), ("mujoco mj_forward", forward)):
        error = scaled_error(ours, theirs)
        findings.record_worst(f"accel vs {name}", "qdd", error, model)
        assert error < FORWARD_VS_ENGINES, (name, error)


def test_accel_refuses_a_singular_inertia_matrix(tmp_path):
    text = ('<robot name="ghost"><link name="base"/><link name="arm"/>'
            '<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>'
            '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>')
    (tmp_path / "ghost.urdf").write_text(text)
    with pytest.raises(ValueError, match="M\\(q\\) is not positive definite at sample 0"):
        nedyn.accel(nedyn.load(tmp_path / "ghost.urdf"), [0.0], [0.0], [1.0])


def test_puma560_two_second_fall_agrees_with_mujoco_rk4():
    robot = nedyn.load("puma560").without_friction()
    h, steps = 4e-3, 500
    t = np.arange(steps + 1) * h
    sim = nedyn.simulate(robot, np.zeros(6), np.zeros(6), np.zeros(6), t)
    with MujocoEngine(raw_inertia=True).load(robot, "canonical") as mj:
        q_mj, qd_mj = mj.rk4(np.zeros(6), np.zeros(6), np.zeros(6), h, steps)
    error = max(np.abs(sim.q[-1] - q_mj).max(), np.abs(sim.qd[-1] - qd_mj).max())
    findings.LINES.append(f"Puma 560, 2 s fall from rest, RK4 h = 4 ms: nedyn vs MuJoCo final state {error:.1e}")
    assert error < SIMULATION_VS_MUJOCO
    assert np.abs(sim.q[-1]).max() > 1.0          # it really fell


def test_puma560_fall_conserves_energy_to_fourth_order():
    """u = 0, no friction: the energy drift of RK4 shrinks 16-fold when the step halves."""
    robot = nedyn.load("puma560").without_friction()
    drift = {}
    for h in (8e-3, 4e-3):
        t = np.arange(0.0, 1.0 + h / 2, h)
        sim = nedyn.simulate(robot, np.zeros(6), np.zeros(6), np.zeros(6), t)
        E = nedyn.kinetic_energy(robot, sim.q, sim.qd) + nedyn.potential_energy(robot, sim.q)
        drift[h] = np.abs(E - E[0]).max()
    ratio = drift[8e-3] / drift[4e-3]
    findings.LINES.append(f"Puma 560, 1 s fall, RK4 energy drift: {drift[8e-3]:.2e} J (h = 8 ms), "
                          f"{drift[4e-3]:.2e} J (h = 4 ms), ratio {ratio:.1f} (4th order: 16)")
    assert 10 < ratio < 24 and drift[4e-3] < 1e-6


def test_simulate_takes_forces_as_array_constant_or_function():
    robot = nedyn.load("planar2r")
    t = np.linspace(0, 0.2, 21)
    g0 = nedyn.gravity(robot, robot.poses["goal"])
    hold = nedyn.simulate(robot, robot.poses["goal"], np.zeros(2), g0, t)      # gravity balanced: stays
    assert np.abs(hold.q - robot.poses["goal"]).max() < 1e-12 and hold.u.shape == (21, 2)
    over_t = nedyn.simulate(robot, robot.poses["goal"], np.zeros(2), np.tile(g0, (21, 1)), t)
    assert np.array_equal(over_t.q, hold.q)
    pd = nedyn.simulate(robot, np.zeros(2), np.zeros(2),
                        lambda tk, q, qd: nedyn.gravity(robot, q) + 50 * (robot.poses["goal"] - q) - 10 * qd, t)
    assert pd.q.shape == (21, 2) and np.abs(pd.q[-1] - robot.poses["goal"]).max() < np.abs(robot.poses["goal"]).max()
    batch = nedyn.simulate(robot, np.zeros((3, 2)), np.zeros((3, 2)), np.zeros(2), t)
    assert batch.q.shape == (21, 3, 2) and batch.qdd.shape == (21, 3, 2)
    with pytest.raises(ValueError, match="u must be a function"):
        nedyn.simulate(robot, np.zeros(2), np.zeros(2), np.zeros((5, 2)), t)
    with pytest.raises(ValueError, match="t must be increasing"):
        nedyn.simulate(robot, np.zeros(2), np.zeros(2), np.zeros(2), t[::-1])


def test_contributions_add_up_to_u():
    robot = nedyn.load("puma560")
    q, qd, qdd = np.random.default_rng(4).uniform(-2, 2, (3, 4, 6))
    parts = nedyn.contributions(robot, q, qd, qdd)
    assert scaled_error(parts.inertial + parts.coriolis + parts.gravity + parts.friction, parts.total) < ROUNDING
    assert scaled_error(parts.inertial, np.einsum("...ij,...j->...i", nedyn.inertia(robot, q), qdd)) < ROUNDING
