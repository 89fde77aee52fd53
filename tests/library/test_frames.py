"""Frame kinematics, the Cartesian inertia and payloads (nedyn/frames.py, operational.py,
payload.py): the toolbox's published test values, and identities on random robots, each
against something computed another way."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import lagrange
import nedyn
from nedyn.dh import DHJoint, DHTable
from strategies import dh_tables, random_states, seeds
from tolerances import COMPLEX_STEP, ROUNDING, half_unit_in_last_digit, scaled_error
from urdf_trees import to_urdf, trees

H = 1e-20          # complex step


def complex_step(f, q, direction):
    """d/dt f(q + t direction) at t = 0, exact to rounding."""
    return f(q + 1j * H * direction).imag / H


# -- the toolbox's own test values (robotics-toolbox-python, tests/test_DHRobot.py at
#    commit 2227105aeedfc4cd8e0782c80f56956a441833ce; printed with 4 decimals) -----------

def four_link_robot():
    """test_jacob0 / test_jacobe's robot: PrismaticDH(theta=4), RevoluteDH(a=2),
    PrismaticDH(theta=2), RevoluteDH(), standard DH, no masses."""
    joints = (DHJoint("prismatic", 0.0, 0.0, theta=4.0), DHJoint("revolute", 2.0, 0.0),
              DHJoint("prismatic", 0.0, 0.0, theta=2.0), DHJoint("revolute", 0.0, 0.0))
    return nedyn.robot_from_dh(DHTable("four_link", "standard", joints, gravity=(0.0, 0.0, -9.81)))


TOOLBOX_J0 = [[0, 0.5588, 0, 0], [0, 1.9203, 0, 0], [1.0000, 0, 1.0000, 0], [0, 0, 0, 0], [0, 0, 0, 0],
              [0, 1.0000, 0, 1.0000]]                                                  # test_jacob0
TOOLBOX_JE = [[0, -0.5588, 0, 0], [0, 1.9203, 0, 0], [1.0000, 0, 1.0000, 0], [0, 0, 0, 0], [0, 0, 0, 0],
              [0, 1.0000, 0, 1.0000]]                                                  # test_jacobe
TOOLBOX_PUMA_INERTIA_X = [                                                             # test_inertia_x, at qn
    [17.2954, -2.7542, -9.6233, -0.0000, 0.2795, 0.0000],
    [-2.7542, 12.1909, 1.2459, -0.3254, -0.0703, -0.9652],
    [-9.6233, 1.2459, 13.3348, -0.0000, 0.2767, -0.0000],
    [-0.0000, -0.3254, -0.0000, 0.1941, 0.0000, 0.1941],
    [0.2795, -0.0703, 0.2767, 0.0000, 0.1713, 0.0000],
    [0.0000, -0.9652, -0.0000, 0.1941, 0.0000, 0.5791]]
PRINTED = half_unit_in_last_digit("0.0000")


@pytest.mark.parametrize("expressed,printed", [("world", TOOLBOX_J0), ("frame", TOOLBOX_JE)])
def test_the_toolbox_jacobians_of_its_four_link_robot(expressed, printed):
    J = nedyn.jacobian(four_link_robot(), [1.0, 2.0, 3.0, 4.0], "link4", expressed)
    assert np.abs(J - np.array(printed)).max() <= PRINTED


def test_the_toolbox_cartesian_inertia_of_the_puma_560():
    """cinertia / inertia_x(representation=None): (J^-T M J^-1) with jacob0, M with the
    motor inertia, at qn."""
    puma = nedyn.load("puma560")
    Lambda = nedyn.cartesian_inertia(puma, puma.poses["qn"])
    assert np.abs(Lambda - np.array(TOOLBOX_PUMA_INERTIA_X)).max() <= PRINTED


# -- the MATLAB toolbox's published values (robotics-toolbox-matlab, unit_test/SerialLinkTest.m,
#    commit 0541edf4c221049cc2c2850ca88288ef5f172fa9: Test_jacob0, Test_jacobn, Test_cinertia;
#    mdl_puma560, printed with 4 decimals; its qn has q4 = 1) -------------------------------

MATLAB_QZ, MATLAB_QN = [0, 1, 0, 0, 2, 0], [0, np.pi / 4, -np.pi, 1, np.pi / 4, 0]
MATLAB_JACOB0 = {
    "qz": [[0.1501, -0.6137, -0.2504, 0, 0, 0], [-0.1191, -0.0000, -0.0000, 0, 0, 0],
           [-0.0000, -0.1191, -0.3524, 0, 0, 0], [0, -0.0000, -0.0000, -0.8415, -0.0000, -0.1411],
           [0.0000, -1.0000, -1.0000, -0.0000, -1.0000, -0.0000], [1.0000, 0.0000, 0.0000, 0.5403, 0.0000, -0.9900]],
    "qn": [[0.1501, 0.0144, 0.3197, 0, 0, 0], [0.5963, -0.0000, -0.0000, 0, 0, 0],
           [-0.0000, 0.5963, 0.2910, 0, 0, 0], [0.0000, -0.0000, -0.0000, 0.7071, -0.5950, 0.7702],
           [-0.0000, -1.0000, -1.0000, 0, -0.5403, -0.5950], [1.0000, 0.0000, 0.0000, -0.7071, -0.5950, -0.2298]]}
MATLAB_JACOBN = {
    "qz": [[-0.1485, 0.5908, 0.1982, 0, 0, 0], [-0.1191, 0.0000, 0.0000, 0, 0, 0],
           [-0.0212, 0.2045, 0.3842, 0, 0, 0], [0.1411, 0, 0, 0.9093, 0, 0],
           [-0.0000, -1.0000, -1.0000, -0.0000, -1.0000, 0], [-0.9900, 0.0000, 0.0000, -0.4161, 0.0000, 1.0000]],
    "qn": [[0.3893, -0.4559, -0.1506, 0, 0, 0], [0.4115, 0.3633, 0.3633, 0, 0, 0],
           [-0.2392, -0.1260, 0.1793, 0, 0, 0], [-0.7702, -0.5950, -0.5950, 0.7071, 0, 0],
           [0.5950, -0.5403, -0.5403, -0.0000, -1.0000, 0], [-0.2298, 0.5950, 0.5950, 0.7071, 0.0000, 1.0000]]}
MATLAB_CINERTIA_QN = [
    [18.0741, -2.2763, -8.8446, -0.0283, 0.7541, -0.4015], [-2.2763, 11.2461, 1.7238, -0.0750, 0.2214, -0.4733],
    [-8.8446, 1.7238, 14.1135, -0.0300, 0.7525, -0.4032], [-0.0283, -0.0750, -0.0300, 0.1377, -0.0171, 0.0492],
    [0.7541, 0.2214, 0.7525, -0.0171, 0.4612, -0.2461], [-0.4015, -0.4733, -0.4032, 0.0492, -0.2461, 0.3457]]
#: a value on a tie prints either way: jacob0's first entry is d3 = 0.15005 m, printed 0.1501
ON_A_TIE = PRINTED * (1 + 1e-9)


@pytest.mark.parametrize("pose", ["qz", "qn"])
@pytest.mark.parametrize("expressed,printed", [("world", MATLAB_JACOB0), ("frame", MATLAB_JACOBN)])
def test_the_matlab_toolbox_jacobians_of_the_puma_560(pose, expressed, printed):
    q = MATLAB_QZ if pose == "qz" else MATLAB_QN
    J = nedyn.jacobian(nedyn.load("puma560"), q, expressed=expressed)
    assert np.abs(J - np.array(printed[pose])).max() <= ON_A_TIE


def test_the_matlab_toolbox_cartesian_inertia_of_the_puma_560():
    Lambda = nedyn.cartesian_inertia(nedyn.load("puma560"), MATLAB_QN)
    assert np.abs(Lambda - np.array(MATLAB_CINERTIA_QN)).max() <= PRINTED


def test_the_toolbox_jacobian_rate_of_the_puma_560():
    """test_jacob_dot: jacob0_dot(qn, qd) is the Jacobian's derivative along qd (the toolbox
    checks it against a numerical Hessian; here a complex step, exact to rounding)."""
    puma = nedyn.load("puma560")
    q, qd = puma.poses["qn"], np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
    expected = complex_step(lambda x: nedyn.jacobian(puma, x), q, qd)
    assert scaled_error(nedyn.jacobian_dot(puma, q, qd), expected) < COMPLEX_STEP


# -- identities on random robots ------------------------------------------------------------


def check_frame_identities(robot, q, qd, frame):
    """J against the pose (complex step), Jdot against J (complex step), the bias, J^T w
    against the NE routine's wrench, both expressions, batch = loop."""
    T = nedyn.frame_pose(robot, q, frame)
    J = nedyn.jacobian(robot, q, frame)
    J_frame = nedyn.jacobian(robot, q, frame, "frame")
    # J qd: the rate of the frame origin, and R_dot R^T = [w]x
    T_dot = complex_step(lambda x: nedyn.frame_pose(robot, x, frame), q, qd)
    W = T_dot[..., :3, :3] @ np.swapaxes(T[..., :3, :3], -1, -2)
    velocity = np.concatenate([T_dot[..., :3, 3], np.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], -1)], -1)
    assert scaled_error(nedyn.frame_velocity(robot, q, qd, frame), velocity) < COMPLEX_STEP
    R_T = np.swapaxes(T[..., :3, :3], -1, -2)
    assert scaled_error(J_frame, np.concatenate([R_T @ J[..., :3, :], R_T @ J[..., 3:, :]], -2)) < ROUNDING
    for expressed in ("world", "frame"):
        expected = complex_step(lambda x: nedyn.jacobian(robot, x, frame, expressed), q, qd)
        assert scaled_error(nedyn.jacobian_dot(robot, q, qd, frame, expressed), expected) < COMPLEX_STEP, expressed
    bias = np.einsum("bij,bj->bi", complex_step(lambda x: nedyn.jacobian(robot, x, frame), q, qd), qd)
    assert scaled_error(nedyn.frame_acceleration_bias(robot, q, qd, frame), bias) < COMPLEX_STEP
    # J^T w: the joint forces of a wrench at the frame's origin, in the frame's axes
    w = np.random.default_rng(3).normal(size=(len(q), 6))
    du = nedyn.ne(robot, q, qd, qd, wrench=w, wrench_frame=frame) - nedyn.ne(robot, q, qd, qd)
    assert scaled_error(du, np.einsum("bji,bj->bi", J_frame, w)) < ROUNDING
    for k in range(len(q)):
        assert np.array_equal(nedyn.jacobian(robot, q[k], frame), J[k])


@pytest.mark.parametrize("convention", ["standard", "modified"])
@given(data=st.data(), seed=seeds)
def test_dh_frames_against_the_independent_dh_model(convention, data, seed):
    """The last link's Jacobian in its own axes against tests/support/lagrange.py's (the DH
    matrices differentiated by complex step, no nedyn code), and the identities."""
    table = data.draw(dh_tables(convention))
    robot = nedyn.robot_from_dh(table)
    q, qd, _ = random_states(robot.n, seed)
    frame = f"link{robot.n}"
    J = nedyn.jacobian(robot, q, frame, "frame")
    assert scaled_error(J, lagrange.frame_jacobian(lagrange.dh_model(table), q)) < COMPLEX_STEP
    check_frame_identities(robot, q, qd, frame)


@given(tree=trees(), seed=seeds, base=st.sampled_from(["fixed", "floating"]))
def test_tree_frames(tmp_path_factory, tree, seed, base):
    """Every frame of a random URDF tree, fixed or floating: the identities (with a floating
    base, the complex step moves the joints only, and J's base columns are checked against
    the root's twist)."""
    path = tmp_path_factory.mktemp("tree") / "tree.urdf"
    path.write_text(to_urdf(tree))
    robot = nedyn.load(path, base=base)
    rng = np.random.default_rng(seed)
    q = rng.uniform(-2, 2, (3, robot.nq))
    if robot.floating:
        quaternion = rng.normal(size=(3, 4))
        q[:, 3:7] = quaternion / np.linalg.norm(quaternion, axis=1, keepdims=True)
    qd = rng.uniform(-2, 2, (3, robot.nv))
    for frame in robot.frames:
        if robot.floating:
            check_floating_frame(robot, q, qd, frame)
        else:
            check_frame_identities(robot, q, qd, frame)


def check_floating_frame(robot, q, qd, frame):
    """J qd is the frame's velocity when the root moves by its twist (v, w) in its own
    frame and the joints at their rates: d/dt of the pose along integrate(q, qd t)."""
    T = nedyn.frame_pose(robot, q, frame)
    J = nedyn.jacobian(robot, q, frame)
    h = 1e-7
    ahead = nedyn.frame_pose(robot, nedyn.integrate(robot, q, h * qd), frame)
    behind = nedyn.frame_pose(robot, nedyn.integrate(robot, q, -h * qd), frame)
    T_dot = (ahead - behind) / (2 * h)                   # central difference: O(h^2), about 1e-9
    W = T_dot[..., :3, :3] @ np.swapaxes(T[..., :3, :3], -1, -2)
    velocity = np.concatenate([T_dot[..., :3, 3], np.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], -1)], -1)
    assert scaled_error(np.einsum("bij,bj->bi", J, qd), velocity) < 1e-7
    w = np.random.default_rng(3).normal(size=(len(q), 6))
    du = nedyn.ne(robot, q, qd, qd, wrench=w, wrench_frame=frame) - nedyn.ne(robot, q, qd, qd)
    assert scaled_error(du, np.einsum("bji,bj->bi", nedyn.jacobian(robot, q, frame, "frame"), w)) < ROUNDING


@given(table=dh_tables(max_joints=8), seed=seeds)
def test_the_cartesian_inertia_is_symmetric_positive_definite_where_j_has_full_row_rank(table, seed):
    robot = nedyn.robot_from_dh(table)
    q, _, _ = random_states(robot.n, seed)
    J = nedyn.jacobian(robot, q)
    M = nedyn.inertia(robot, q)
    A = J @ np.linalg.solve(M, np.swapaxes(J, -1, -2))
    values = np.linalg.eigvalsh(A)
    full = values[:, 0] > 1e-9 * values[:, -1]
    clearly_singular = values[:, 0] < 1e-13 * values[:, -1]
    defined = nedyn.operational.where_defined(robot, q)
    assert defined[full].all() and not defined[clearly_singular].any()
    condition_M = np.linalg.cond(M)                         # both form J M^-1 J^T through M
    assert np.all(np.abs(nedyn.inverse_cartesian_inertia(robot, q) - A).max(axis=(-2, -1))
                  < 1e-13 * condition_M * np.maximum(1.0, np.abs(A).max(axis=(-2, -1))))
    if full.all():
        Lambda = nedyn.cartesian_inertia(robot, q)
        assert scaled_error(Lambda, np.swapaxes(Lambda, -1, -2)) < ROUNDING
        assert np.linalg.eigvalsh(Lambda)[:, 0].min() > 0
        # the inverse of A, to the rounding A itself carries: cond(A) times a few ulps
        residual = np.abs(Lambda @ A - np.eye(6)).max(axis=(-2, -1))
        assert np.all(residual < 1e-13 * values[:, -1] / values[:, 0]), residual
    elif clearly_singular.any():                                # refused, or the pseudo-inverse
        with pytest.raises(ValueError, match="J M\\^-1 J\\^T is singular at state"):
            nedyn.cartesian_inertia(robot, q)
        Lambda = nedyn.cartesian_inertia(robot, q, singular="pinv")
        assert scaled_error(Lambda @ A @ Lambda, Lambda) < 1e-9 * max(1.0, float(np.abs(Lambda).max()))


# -- payloads ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["puma560", "ur5", "panda"])
def test_a_point_payload_adds_its_weight_through_the_jacobian(name):
    robot = nedyn.load(name)
    q = np.random.default_rng(4).uniform(-1, 1, (5, robot.n))
    loaded = robot.with_payload(2.5)
    J_v = nedyn.jacobian(robot, q)[:, :3]
    expected = nedyn.gravity(robot, q) - 2.5 * np.einsum("bij,i->bj", J_v, robot.gravity)
    assert scaled_error(nedyn.gravity(loaded, q), expected) < ROUNDING
    assert loaded is not robot and robot.mass.sum() + 2.5 == pytest.approx(loaded.mass.sum())


def test_a_rigid_payload_moves_with_its_body():
    """A payload with an offset and an inertia: the loaded robot's dynamics are those of
    the robot plus a body whose Jacobian is the payload's centre's (Newton-Euler of the
    payload through J^T)."""
    robot = nedyn.load("ur5").rigid_body()
    rng = np.random.default_rng(5)
    q, qd, qdd = rng.uniform(-1, 1, (3, 4, robot.n))
    com = np.array([0.02, -0.01, 0.1])
    points = 0.1 * rng.normal(size=(4, 3))                     # a physical inertia: of point masses
    inertia = sum(0.3 * (p @ p * np.eye(3) - np.outer(p, p)) for p in points)
    loaded = robot.with_payload(1.5, com, inertia)
    # the payload alone: its wrench at the frame origin (frame axes) from its acceleration
    name = robot.ee_frame
    T = nedyn.frame_pose(robot, q, name)
    R = T[:, :3, :3]
    J = nedyn.jacobian(robot, q, name)
    v, a = np.einsum("bij,bj->bi", J, qd), np.einsum("bij,bj->bi", J, qdd) + nedyn.frame_acceleration_bias(
        robot, q, qd, name)
    w, w_dot = v[:, 3:], a[:, 3:]
    r = np.einsum("bij,j->bi", R, com)                       # origin -> payload centre, world axes
    a_c = a[:, :3] + np.cross(w_dot, r) + np.cross(w, np.cross(w, r))
    I_world = R @ inertia @ np.swapaxes(R, -1, -2)
    force = 1.5 * (a_c - robot.gravity)
    moment = np.einsum("bij,bj->bi", I_world, w_dot) + np.cross(w, np.einsum("bij,bj->bi", I_world, w))
    moment_origin = moment + np.cross(r, force)
    wrench_world = np.concatenate([force, moment_origin], axis=1)
    expected = nedyn.ne(robot, q, qd, qdd) + np.einsum("bji,bj->bi", J, wrench_world)
    assert scaled_error(nedyn.ne(loaded, q, qd, qdd), expected) < ROUNDING


def test_payload_capacity_is_the_mass_that_meets_the_limiting_joints_limit():
    puma = nedyn.load("puma560")
    limits = np.array([56.0, 97.0, 52.0, 10.0, 10.0, 10.0])       # the toolbox's example (fuse limits)
    q = np.stack([puma.poses["qn"], puma.poses["qr"], puma.poses["qs"]])
    capacity = nedyn.payload_capacity(puma, q, limits)
    assert capacity.mass.shape == (3,) and capacity.per_joint.shape == (3, 6)
    for k in range(len(q)):
        m, j = float(capacity.mass[k]), int(capacity.joint[k])
        if not np.isfinite(m):
            continue
        u = nedyn.gravity(puma.with_payload(m), q[k])
        assert abs(abs(u[j]) - limits[j]) < 1e-9 * limits[j]
        assert np.all(np.abs(u) <= limits * (1 + 1e-12))
        assert np.any(np.abs(nedyn.gravity(puma.with_payload(1.01 * m), q[k])) > limits)
    lower_upper = nedyn.payload_capacity(puma, q, np.stack([-limits, limits]))
    assert np.array_equal(lower_upper.per_joint, capacity.per_joint, equal_nan=True)


def test_payload_capacity_when_gravity_alone_exceeds_a_limit():
    puma = nedyn.load("puma560")
    q = puma.poses["qn"]
    g = nedyn.gravity(puma, q)
    limits = np.abs(g) + 1.0
    j = int(np.argmax(np.abs(g)))
    limits[j] = 0.5 * abs(g[j])
    capacity = nedyn.payload_capacity(puma, q, limits)
    assert np.isnan(capacity.mass) and int(capacity.joint) == j and np.isnan(capacity.per_joint[j])


# -- errors -----------------------------------------------------------------------------


def test_errors_name_the_frame_the_argument_and_the_value():
    puma = nedyn.load("puma560")
    q = puma.poses["qn"]
    with pytest.raises(ValueError, match="robot 'puma560' has no frame 'tool0' \\(frames: base, link1, link2"):
        nedyn.jacobian(puma, q, "tool0")
    with pytest.raises(ValueError, match="expressed='base': choose 'world' or 'frame'"):
        nedyn.jacobian(puma, q, expressed="base")
    with pytest.raises(ValueError, match="payload mass must be a finite number >= 0 kg, got -1"):
        puma.with_payload(-1)
    with pytest.raises(ValueError, match="payload inertia breaks the triangle inequality: principal moments"):
        puma.with_payload(1.0, inertia=np.diag([1.0, 0.1, 0.1]))
    with pytest.raises(ValueError, match="torque_limits must have shape \\(6,\\) or \\(2, 6\\), got \\(5,\\)"):
        nedyn.payload_capacity(puma, q, np.ones(5))
    with pytest.raises(ValueError, match="J M\\^-1 J\\^T is singular at state 0 \\(rank 5 of 6"):
        nedyn.cartesian_inertia(puma, puma.poses["qz"])      # the stretched-out arm: a wrist singularity
    massless_wrist = nedyn.DHTable("massless_wrist", "standard", tuple(
        nedyn.DHJoint("revolute", a=0.3, alpha=np.pi / 2, mass=0.0 if i == 5 else 1.0, com=(0.1, 0.0, 0.0),
                      inertia=np.diag([0.01, 0.02, 0.02]) * (i < 5)) for i in range(6)))
    robot = nedyn.robot_from_dh(massless_wrist)
    q = np.zeros((2, 6))
    assert not nedyn.operational.where_defined(robot, q).any()
    with pytest.raises(ValueError, match="robot 'massless_wrist': M\\(q\\) is not positive definite at state 0 "
                                         "\\(a joint that moves no mass\\): no Cartesian inertia"):
        nedyn.cartesian_inertia(robot, q, singular="pinv")
    ur5 = nedyn.load("ur5")
    with pytest.raises(ValueError, match="is fixed to the base: a payload there moves no joint"):
        ur5.with_payload(1.0, frame=ur5.base_link)


def test_nedyn_eval_prints_a_frames_jacobian_and_refuses_a_wrong_frame(capsys):
    from nedyn.cli import main

    assert main(["eval", "puma560", "jacobian", "--pose", "qn", "--frame", "link6"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == ("puma560: geometric Jacobian J(q) of a frame (default the end effector), rows (v, w), "
                        "world axes")
    assert lines[1].split() == ["q1", "q2", "q3", "q4", "q5", "q6"]
    puma = nedyn.load("puma560")
    printed = np.array([[float(x) for x in line.split()[1:]] for line in lines[2:8]])
    assert [line.split()[0] for line in lines[2:8]] == ["vx", "vy", "vz", "wx", "wy", "wz"]
    assert np.abs(printed - nedyn.jacobian(puma, puma.poses["qn"])).max() < 1e-6
    assert main(["eval", "puma560", "jacobian", "--pose", "qn", "--frame", "tool0"]) == 2
    assert "has no frame 'tool0' (frames: base, link1" in capsys.readouterr().err
    assert main(["eval", "puma560", "gravity", "--pose", "qn", "--frame", "link6"]) == 2
    assert "--frame and --expressed apply to the frame quantities" in capsys.readouterr().err
    assert main(["eval", "puma560", "cartesian_inertia", "--pose", "qz"]) == 2
    assert "J M^-1 J^T is singular at state 0 (rank 5 of 6" in capsys.readouterr().err
