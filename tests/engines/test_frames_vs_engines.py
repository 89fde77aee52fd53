"""Frame kinematics against the reference engines: Pinocchio's frame Jacobians, poses,
classical accelerations and Cartesian inertias (the inverse of its Delassus matrix) on the
catalogue (fixed and floating), and the toolbox's jacob0,
jacobe, jacob0_dot, inertia_x, payload and payload_capacity on the DH models."""

from __future__ import annotations

import os

import numpy as np
import pytest

import findings
import nedyn
import reference
from nedyn.catalogue import catalogue
from reference.rtb_adapter import toolbox_robot
from tolerances import ROUNDING, scaled_error

URDF_MODELS = [name for name, entry in catalogue().items() if str(entry.path).endswith(".urdf")]
DH_MODELS = [name for name, entry in catalogue().items() if str(entry.path).endswith(".toml")]
MOBILE_MODELS = [name for name, entry in catalogue().items() if entry.mobile]
#: the frames compared per robot: every one Pinocchio also has under the thorough profile
#: (NEDYN_HYPOTHESIS_PROFILE=thorough), else at most 16 spread over the tree
FRAMES_PER_ROBOT = None if os.environ.get("NEDYN_HYPOTHESIS_PROFILE") == "thorough" else 16


def loads(name, base="fixed"):
    try:
        return nedyn.load(name, base=base)
    except nedyn.ModelError as e:
        pytest.skip(f"nedyn refuses {name}: {e}")


def some_frames(robot, names) -> list:
    """The frames both sides have (at most FRAMES_PER_ROBOT of them, spread over the tree,
    and the end effector)."""
    shared = [f for f in robot.frames if f in names]
    step = 1 if FRAMES_PER_ROBOT is None else max(1, len(shared) // FRAMES_PER_ROBOT)
    return sorted(set(shared[::step]) | ({robot.ee_frame} & set(shared)))


def states(robot, count=3, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.5, 1.5, (count, robot.nq))
    if robot.floating:
        quaternion = rng.normal(size=(count, 4))
        q[:, 3:7] = quaternion / np.linalg.norm(quaternion, axis=1, keepdims=True)
    return q, rng.uniform(-2, 2, (count, robot.nv))


def conditioned_error(Lambda, theirs, robot, q, frame) -> float:
    """The Cartesian inertia's scaled error divided by cond(J M^-1 J^T), the factor by which
    inverting it multiplies rounding (``reference.check.inverses``)."""
    eigenvalues = np.linalg.eigvalsh(nedyn.inverse_cartesian_inertia(robot, q, frame))
    return scaled_error(Lambda, theirs) / (eigenvalues[-1] / eigenvalues[0])


def check_against_pinocchio(robot, label):
    with reference.engine("pinocchio").load(robot, "native") as pin:
        names = [f.name for f in pin.model.frames if pin.frame_id(f.name) is not None]
        frames = some_frames(robot, names)
        assert frames, f"{label}: no frame in common with Pinocchio"
        q, qd = states(robot)
        worst = {}

        def compare(key, ours, theirs, error=scaled_error):
            worst[key] = max(worst.get(key, 0.0), error(ours, theirs))

        regular = nedyn.dynamics.positive_definite(nedyn.inertia(robot, q))
        for frame in frames:
            compare("pose", nedyn.frame_pose(robot, q, frame), [pin.frame_pose(x, frame) for x in q])
            compare("J world", nedyn.jacobian(robot, q, frame), [pin.frame_jacobian(x, frame, "world") for x in q])
            compare("J frame", nedyn.jacobian(robot, q, frame, "frame"),
                    [pin.frame_jacobian(x, frame, "frame") for x in q])
            compare("Jdot qd", nedyn.frame_acceleration_bias(robot, q, qd, frame),
                    [pin.frame_classical_acceleration(x, v, frame) for x, v in zip(q, qd)])
            defined = np.flatnonzero(regular)
            if defined.size:
                defined = defined[nedyn.operational.where_defined(robot, q[defined], frame)]
            for k in defined:
                compare("Lambda / cond", nedyn.cartesian_inertia(robot, q[k], frame),
                        pin.cartesian_inertia_of(q[k], frame),
                        lambda ours, theirs: conditioned_error(ours, theirs, robot, q[k], frame))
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


@pytest.mark.parametrize("name", DH_MODELS)
def test_the_toolbox_payload_and_payload_capacity_on_the_dh_models(name):
    """payload(m, p) combines a point mass with the last link (1.5.0); payload_capacity for
    a world-fixed 1 kg weight w = (0, 0, -9.81, 0, 0, 0) per joint, nan where gravity alone
    exceeds a limit, inf where the joint takes no part. Limits: the Puma's fuse limits for
    the Puma, else the largest gravity torque over the states times 1.5 per joint."""
    robot = loads(name)
    q, _ = states(robot, 5, seed=2)
    q = np.vstack([q, *robot.poses.values()])
    if name.startswith("puma560"):
        limits = np.array([56.0, 97.0, 52.0, 10.0, 10.0, 10.0])
    else:
        limits = 1.5 * np.abs(nedyn.gravity(robot, q)).max(axis=0) + 1.0
    model = toolbox_robot(robot)
    toolbox = model.payload_capacity(q, limits, [0, 0, -9.81, 0, 0, 0])
    ours = nedyn.payload_capacity(robot, q, limits)
    assert np.allclose(ours.per_joint, np.reshape(toolbox, ours.per_joint.shape), rtol=1e-12, atol=0, equal_nan=True)
    model.payload(3.0, [0.0, 0.01, 0.05])
    loaded = robot.with_payload(3.0, (0.0, 0.01, 0.05))
    worst = max(scaled_error(nedyn.gravity(loaded, x), model.gravload(x)) for x in q)
    findings.record_worst("nedyn vs the toolbox, payloads", "payload then gravload", worst, name)
    assert worst < ROUNDING


def test_the_toolboxs_payload_changes_nothing_on_a_robot_from_nofriction():
    """A toolbox finding (1.5.0): ``DHRobot.nofriction()`` returns a robot whose
    ``ee_links[0]`` is a copy of its last link that is not in its ``links``, so
    ``payload()``, which loads ``ee_links[0]``, leaves its dynamics as they were. This test
    fails when the toolbox fixes it; the payload test above builds its robot from links."""
    puma = loads("puma560")
    built = toolbox_robot(puma)
    copy = built.nofriction(coulomb=True, viscous=True)
    assert built.ee_links[0] is built.links[-1] and copy.ee_links[0] is not copy.links[-1]
    q = puma.poses["qn"]
    before = np.array(copy.gravload(q))
    copy.payload(3.0, [0.0, 0.0, 0.1])
    assert np.array_equal(copy.gravload(q), before)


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
