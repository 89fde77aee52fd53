"""The 2R example of the lecture: a rest-to-rest quintic from (90, -180) deg to
(0, 90) deg in T = 1 s, in a vertical plane, and the figures it shows."""

import numpy as np
import pytest

import nedyn
from nedyn.cli import main

START, GOAL = np.radians([90.0, -180.0]), np.radians([0.0, 90.0])


@pytest.fixture(scope="module")
def motion():
    robot = nedyn.load("planar2r")
    t = np.linspace(0.0, 1.0, 101)
    q, qd, qdd = nedyn.trajectory.quintic(START, GOAL, 1.0, t)
    return robot, t, q, qd, qdd, nedyn.contributions(robot, q, qd, qdd)


def test_planar2r_quintic_is_rest_to_rest(motion):
    robot, t, q, qd, qdd, _ = motion
    assert np.allclose(q[0], START, atol=0) and np.allclose(q[-1], GOAL, atol=1e-15)
    assert np.abs(qd[[0, -1]]).max() == 0 and np.abs(qdd[[0, -1]]).max() < 1e-12
    assert np.abs(qdd[0]).max() == 0          # the lecture: zero initial accelerations


def test_planar2r_starts_in_free_equilibrium(motion):
    *_, parts = motion
    assert np.abs(parts.total[0]).max() < 1e-12


def test_planar2r_ends_with_the_link_weights_balanced(motion):
    """u1 = (m1 l1 / 2 + m2 l1) g0 = 98.1 N m, u2 = 0: link 2 stands upright."""
    *_, parts = motion
    assert parts.total[-1, 0] == pytest.approx(98.1, abs=1e-10)
    assert abs(parts.total[-1, 1]) < 1e-10
    assert np.abs(parts.total[-1] - parts.gravity[-1]).max() < 1e-10


def test_planar2r_plot_writes_the_lecture_figures(tmp_path, capsys):
    assert main(["plot", "planar2r", "--quintic", "90,-180", "0,90", "--T", "1", "--out", str(tmp_path)]) == 0
    written = capsys.readouterr().out.split()
    names = sorted(p.split("/")[-1] for p in written)
    assert names == ["accelerations.png", "contributions.png", "positions.png", "torques.png", "velocities.png"]
    for path in written:
        with open(path, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_plot_with_a_wrong_number_of_positions_exits_2(tmp_path, capsys):
    assert main(["plot", "planar2r", "--quintic", "90", "0,90", "--out", str(tmp_path)]) == 2
    assert "--quintic: expected 2 numbers, got 1" in capsys.readouterr().err
