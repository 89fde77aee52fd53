"""Floating bases in the reference engines: Pinocchio's free flyer and MuJoCo's free joint
answer in nedyn's coordinates; PyBullet, the toolbox, the Euler-Lagrange witness and the
published figures say why they do not."""

from __future__ import annotations

import os
import tempfile

import numpy as np
import pytest

import engine_check
import nedyn
import reference
from nedyn import floating

ROBOTS = ("solo", "talos_reduced", "a1", "borinot_flying_arm_2", "ur5")


def floating_states(robot, batch: int = 4, seed: int = 0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.0, 1.0, (batch, robot.nq))
    quaternion = rng.normal(size=(batch, 4))
    q[:, 3:7] = quaternion / np.linalg.norm(quaternion, axis=1, keepdims=True)
    v, a = rng.normal(size=(2, batch, robot.nv))
    return q, v, a


@pytest.mark.parametrize("engine, mode", [("pinocchio", "native"), ("pinocchio", "canonical"), ("mujoco", "native"),
                                          ("mujoco", "canonical"), ("lagrange", "canonical")])
@pytest.mark.parametrize("name", ROBOTS + ("quadrotor_base",))
def test_free_flyer_free_joint_and_the_energy_method_agree_with_nedyn(name, engine, mode):
    robot = nedyn.load(name, base="floating")
    with reference.engine(engine).load(robot, mode) as instance:
        found = engine_check.errors(instance, *floating_states(robot))
    expected = {"inverse_dynamics", "gravity", "coriolis", "mass_matrix", "momentum", "forward_dynamics"}
    if engine != "mujoco":
        expected.add("coriolis_matrix")          # Pinocchio's, and the chart's mapped; MuJoCo has none for a free joint
    if engine != "lagrange":
        # the end effector's, nv columns; Lambda exists everywhere, as the base moves the frame every way
        expected |= {"jacobian", "frame_acceleration_bias", "cartesian_inertia"}
    assert set(found) == expected
    assert max(found.values()) < instance.engine.budget, found


def test_mujoco_keeps_nedyns_coordinates_apart_from_its_own():
    """MuJoCo's qvel has the root's linear velocity in the world frame: a pure forward
    velocity of a rotated base is MuJoCo's R v, and the answers come back in nedyn's."""
    robot = nedyn.load("solo", base="floating")
    q = np.r_[0.0, 0.0, 0.3, 0.0, 0.0, np.sin(0.6), np.cos(0.6), np.zeros(robot.n)]       # 1.2 rad about z
    v = np.zeros(robot.nv)
    v[0] = 1.0
    with reference.engine("mujoco").load(robot, "native") as instance:
        instance._set(q, v)
        assert np.allclose(instance.data.qvel[instance._dof[:3]], (np.cos(1.2), np.sin(1.2), 0.0))
        assert np.allclose(instance.data.qpos[3:7], (np.cos(0.6), 0.0, 0.0, np.sin(0.6)))     # scalar first
        p = instance.momentum(q[None], v[None])[0]
    assert np.allclose(p, nedyn.momentum(robot.without_friction(), q, v), atol=1e-14)


@pytest.mark.parametrize("engine", ["pybullet", "rtb", "lagrange", "published"])
def test_engines_without_a_floating_base_say_why(engine):
    robot = nedyn.load("puma560" if engine in ("rtb", "published") else "solo", base="floating")
    with pytest.raises(reference.Unsupported, match="floating|fixed"):
        reference.engine(engine).load(robot, "native")


def test_the_energy_methods_chart_gives_pinocchios_coriolis_matrix():
    """The Euler-Lagrange witness in its chart of the base (translation, then Rx Ry Rz):
    C_chart - M Jdot, in the body twist's coordinates, is Pinocchio's computeCoriolisMatrix,
    and Jdot v is the body twist's rate the chart's accelerations leave out."""
    robot = nedyn.load("talos_reduced", base="floating").rigid_body()
    q, v, _ = floating_states(robot, 2, seed=4)
    with reference.engine("lagrange").load(robot, "canonical") as chart, \
            reference.engine("pinocchio").load(robot, "native") as pinocchio:
        for qk, vk in zip(q, v):
            assert np.abs(chart._coriolis_matrix(qk, vk) - pinocchio._coriolis_matrix(qk, vk)).max() < 1e-12
            jdot_v = chart._jdot(vk) @ vk
            w = vk[3:6]
            assert np.allclose(jdot_v[:3], -np.cross(w, vk[:3])) and np.allclose(
                jdot_v[3:6], (w[1] * w[2], -w[0] * w[2], w[0] * w[1]))


def test_pybullet_composes_the_floating_base_orientation_in_the_wrong_order():
    """The measurement behind PyBullet's FLOATING_REASON, on PyBullet itself: its gravity
    at a floating base equals nedyn's at the identity and at single-axis turns; elsewhere
    it equals nedyn's at the rotation Rx Ry Rz of PyBullet's own roll, pitch, yaw (whose
    rotation is Rz Ry Rx), not at the base's true orientation."""
    import pybullet

    from reference.pybullet_adapter import prepared
    from reference.silence import silenced
    from reference.urdf_text import robot_urdf_path, stripped

    robot = nedyn.load("solo", base="floating").rigid_body()
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "solo.urdf")
        with open(path, "w") as f:
            f.write(prepared(stripped(robot_urdf_path(robot, "PyBullet")), robot.name))
        with silenced():
            client = pybullet.connect(pybullet.DIRECT)
        try:
            body = pybullet.loadURDF(path, useFixedBase=False, flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                                     physicsClientId=client)
            pybullet.setGravity(*robot.gravity, physicsClientId=client)

            def pybullet_gravity(q):
                zero = [0.0] * robot.nv
                return np.asarray(pybullet.calculateInverseDynamics(body, [float(x) for x in q], zero, zero,
                                                                    physicsClientId=client))

            rng = np.random.default_rng(1)
            q = np.zeros(robot.nq)
            q[7:] = rng.uniform(-1, 1, robot.n)
            for turn in np.eye(3) * 0.7:                                   # about x, y, z alone
                q[3:7] = pybullet.getQuaternionFromEuler(turn.tolist())
                assert np.abs(pybullet_gravity(q) - nedyn.gravity(robot, q)).max() < 1e-12
            worst_true, worst_swapped = np.inf, 0.0
            for _ in range(10):
                quaternion = rng.normal(size=4)
                q[3:7] = quaternion / np.linalg.norm(quaternion)
                roll_pitch_yaw = pybullet.getEulerFromQuaternion(q[3:7].tolist())
                swapped = q.copy()
                # Rx(a) Ry(b) Rz(c) = (Rz(-c) Ry(-b) Rx(-a))^T: the conjugate of PyBullet's quaternion of -angles
                x, y, z, w = pybullet.getQuaternionFromEuler([-angle for angle in roll_pitch_yaw])
                swapped[3:7] = (-x, -y, -z, w)
                u = pybullet_gravity(q)
                worst_true = min(worst_true, np.abs(u - nedyn.gravity(robot, q)).max())
                worst_swapped = max(worst_swapped, np.abs(u - nedyn.gravity(robot, swapped)).max())
            assert worst_swapped < 1e-12 and worst_true > 1e-2, (worst_swapped, worst_true)
        finally:
            pybullet.disconnect(physicsClientId=client)


def test_floating_states_are_checked_before_an_engine_sees_them():
    robot = nedyn.load("solo", base="floating")
    q, v, a = floating_states(robot, 1)
    q[0, 3:7] *= 2.0
    with reference.engine("pinocchio").load(robot, "native") as instance:
        with pytest.raises(ValueError, match="unit quaternion"):
            instance.inverse_dynamics(q, v, a)
    assert floating.QUATERNION_TOL == 1e-9
