"""Frame kinematics against the reference engines: Pinocchio's frame Jacobians, poses and
classical accelerations on the catalogue (fixed and floating), and the toolbox's jacob0,
jacobe, jacob0_dot, inertia_x, payload and payload_capacity on the DH models."""

from __future__ import annotations

import numpy as np
import pytest

import findings
import nedyn
import reference
from nedyn.catalogue import catalogue
from tolerances import ROUNDING, scaled_error

URDF_MODELS = [name for name, entry in catalogue().items() if str(entry.path).endswith(".urdf")]
DH_MODELS = [name for name, entry in catalogue().items() if str(entry.path).endswith(".toml")]
MOBILE_MODELS = [name for name, entry in catalogue().items() if entry.mobile]
FRAMES_PER_ROBOT = 16


def loads(name, base="fixed"):
    try:
        return nedyn.load(name, base=base)
    except nedyn.ModelError as e:
        pytest.skip(f"nedyn refuses {name}: {e}")


def some_frames(robot, names) -> list:
    """At most FRAMES_PER_ROBOT of the frames both sides have, spread over the tree, and
    the end effector."""
    shared = [f for f in robot.frames if f in names]
    step = max(1, len(shared) // FRAMES_PER_ROBOT)
    return sorted(set(shared[::step]) | ({robot.ee_frame} & set(shared)))


def states(robot, count=3, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.5, 1.5, (count, robot.nq))
    if robot.floating:
        quaternion = rng.normal(size=(count, 4))
        q[:, 3:7] = quaternion / np.linalg.norm(quaternion, axis=1, keepdims=True)
    return q, rng.uniform(-2, 2, (count, robot.nv))


def check_against_pinocchio(robot, label):
    with reference.engine("pinocchio").load(robot, "native") as pin:
        names = [f.name for f in pin.model.frames if pin.frame_id(f.name) is not None]
        frames = some_frames(robot, names)
        assert frames, f"{label}: no frame in common with Pinocchio"
        q, qd = states(robot)
        worst = {}
        for frame in frames:
            for k in range(len(q)):
                pairs = {
                    "pose": (nedyn.frame_pose(robot, q[k], frame), pin.frame_pose(q[k], frame)),
                    "J world": (nedyn.jacobian(robot, q[k], frame), pin.frame_jacobian(q[k], frame, "world")),
                    "J frame": (nedyn.jacobian(robot, q[k], frame, "frame"),
                                pin.frame_jacobian(q[k], frame, "frame")),
                    "Jdot qd": (nedyn.frame_acceleration_bias(robot, q[k], qd[k], frame),
                                pin.frame_classical_acceleration(q[k], qd[k], frame)),
                }
                for key, (ours, theirs) in pairs.items():
                    worst[key] = max(worst.get(key, 0.0), scaled_error(ours, theirs))
        for key, error in worst.items():
            findings.record_worst("nedyn vs Pinocchio (native), frames", key, error, label)
        assert max(worst.values()) < ROUNDING, worst


@pytest.mark.parametrize("name", URDF_MODELS)
def test_frames_agree_with_pinocchio(name):
    check_against_pinocchio(loads(name), name)


@pytest.mark.parametrize("name", MOBILE_MODELS)
def test_frames_agree_with_pinocchios_free_flyer(name):
    check_against_pinocchio(loads(name, "floating"), f"{name}@floating")


# -- the toolbox on the DH models ----------------------------------------------------------


@pytest.mark.parametrize("name", DH_MODELS)
def test_the_toolbox_on_the_dh_models(name):
    robot = loads(name)
    with reference.engine("rtb").load(robot, "native") as rtb:
        model = rtb.model
        q, qd = states(robot, 4, seed=1)
        worst = {}
        for k in range(len(q)):
            pairs = {"jacob0": (nedyn.jacobian(robot, q[k]), model.jacob0(q[k])),
                     "jacobe": (nedyn.jacobian(robot, q[k], expressed="frame"), model.jacobe(q[k])),
                     "jacob0_dot": (nedyn.jacobian_dot(robot, q[k], qd[k]), model.jacob0_dot(q[k], qd[k]))}
            if robot.n == 6:
                try:
                    Lambda = nedyn.cartesian_inertia(robot, q[k])
                except ValueError:                  # a singular pose: no inverse to compare
                    Lambda = None
                if Lambda is not None:
                    pairs["inertia_x"] = (Lambda, model.inertia_x(q[k], representation=None))
            for key, (ours, theirs) in pairs.items():
                worst[key] = max(worst.get(key, 0.0), scaled_error(ours, theirs))
    for key, error in worst.items():
        findings.record_worst("nedyn vs the toolbox, frames", key, error, name)
    assert max(worst.values()) < ROUNDING, worst


def test_the_toolbox_payload_and_payload_capacity_on_the_puma_560():
    """payload(m, p) combines a point mass with the last link (1.5.0); payload_capacity for
    a world-fixed 1 kg weight w = (0, 0, -9.81, 0, 0, 0) per joint, nan where gravity alone
    exceeds a limit, inf where the joint takes no part."""
    robot = loads("puma560")
    limits = np.array([56.0, 97.0, 52.0, 10.0, 10.0, 10.0])
    q, _ = states(robot, 5, seed=2)
    q = np.vstack([q, robot.poses["qn"]])
    with reference.engine("rtb").load(robot, "native") as rtb:
        model = rtb.model
        toolbox = model.payload_capacity(q, limits, [0, 0, -9.81, 0, 0, 0])
        ours = nedyn.payload_capacity(robot, q, limits)
        assert np.allclose(ours.per_joint, toolbox, rtol=1e-12, atol=0, equal_nan=True)
        model.payload(3.0, [0.0, 0.01, 0.05])
        for x in q:
            assert scaled_error(nedyn.gravity(robot.with_payload(3.0, (0.0, 0.01, 0.05)), x),
                                model.gravload(x)) < ROUNDING
        model.payload(0)


@pytest.mark.parametrize("engine,mode", [("pinocchio", "native"), ("pinocchio", "canonical"), ("mujoco", "native"),
                                         ("mujoco", "canonical")])
def test_frame_answers_are_turned_from_the_base_frame_into_world_axes(engine, mode):
    """The engines' world is the robot's base frame (gravity is given there): with the base
    mounted tilted, their Jacobian and Jdot qd are nedyn's only once rotated by the base.
    (MuJoCo's adapter missed it: planar2r, whose base turns the DH plane vertical, was off
    by 1.0.)"""
    T = np.eye(4)
    T[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])      # Rx(90 deg)
    T[:3, 3] = (0.3, -0.2, 0.5)
    robot = nedyn.load("ur5").with_base(T)
    q, qd = states(robot, 3, seed=5)
    with reference.engine(engine).load(robot, mode) as instance:
        assert scaled_error(instance.jacobian(q), nedyn.jacobian(robot, q)) < ROUNDING
        assert scaled_error(instance.frame_acceleration_bias(q, qd), nedyn.frame_acceleration_bias(robot, q, qd)) \
            < ROUNDING
