"""Every URDF of the installed example-robot-data: loaded or refused with a specific
message, and, where Pinocchio loads it too, in agreement with Pinocchio."""

import numpy as np
import pinocchio as pin
import pytest

import findings
import nedyn
import pinocchio_reference
from nedyn.catalogue import ERD, catalogue
from tolerances import scaled_error

URDFS = {name: entry for name, entry in catalogue().items() if entry.origin.startswith(ERD)}

# The files nedyn refuses, and why: each is a property of the file, not a nedyn limit
# to lift silently.
REFUSED = {
    "ur3": "<robot> (line 6) has no 'name' attribute",           # Pinocchio refuses it too
    "quadrotor_base": "robot 'hector' has no movable joint (with a floating base it loads as a single free body)",
    "iris_simple": "robot 'iris' has no movable joint (with a floating base it loads as a single free body)",
}

# Pinocchio's budget on real robots (issue 3): 1e-10 relative. Seen: 4e-15 at worst.
PINOCCHIO_URDF = 1e-10


def test_catalogue_names_every_example_robot_data_urdf():
    robots_dir = nedyn.catalogue.erd_robots_dir()
    on_disk = sorted(p.relative_to(robots_dir).as_posix() for p in robots_dir.rglob("*.urdf"))
    assert sorted(e.relative for e in URDFS.values()) == on_disk
    assert len(on_disk) == 69   # example-robot-data 6.0.0


def test_every_example_robot_data_urdf_loads_or_is_refused_with_a_reason():
    loaded, refused = [], {}
    for name, entry in URDFS.items():
        try:
            robot = nedyn.load(name)
        except nedyn.ModelError as e:
            refused[name] = str(e)
            continue
        assert robot.n > 0 and robot.source.endswith(entry.relative)
        loaded.append(name)
    reasons = "; ".join(f"{name}: {message.split(': ', 1)[1]}" for name, message in refused.items())
    findings.LINES.append(f"example-robot-data: {len(URDFS)} URDFs, {len(loaded)} loaded, "
                          f"{len(refused)} refused ({reasons})")
    assert set(refused) == set(REFUSED)
    for name, reason in REFUSED.items():
        assert refused[name] == f"{URDFS[name].path}: {reason}"


@pytest.mark.parametrize("name", [name for name in URDFS if name not in REFUSED])
def test_example_robot_data_urdf_agrees_with_pinocchio(name):
    robot = nedyn.load(name).rigid_body()     # Pinocchio's rnea ignores damping and friction
    model = pinocchio_reference.load_file(URDFS[name].path)
    rng = np.random.default_rng(20261214)
    worst = {"u": 0.0, "M": 0.0, "g": 0.0}
    for _ in range(20):
        q, qd, qdd = rng.uniform(-2, 2, (3, robot.n))
        u, M, g = pinocchio_reference.terms(model, robot, q, qd, qdd)
        for key, ours, theirs in (("u", nedyn.ne(robot, q, qd, qdd), u), ("M", nedyn.inertia(robot, q), M),
                                  ("g", nedyn.gravity(robot, q), g)):
            worst[key] = max(worst[key], scaled_error(ours, theirs))
    for key, error in worst.items():
        findings.record_worst("nedyn vs Pinocchio on example-robot-data", key, error, name)
    assert max(worst.values()) < PINOCCHIO_URDF, worst


def test_pinocchio_refuses_ur3_too():
    with pytest.raises(Exception):
        pin.buildModelFromUrdf(str(URDFS["ur3"].path))


def test_the_mobile_robots_are_those_the_srdfs_say_float():
    """Every SRDF of example-robot-data that declares a floating virtual joint, or gives a
    free flyer's "root_joint" in a pose, belongs to a package marked mobile; and every
    mobile model that loads fixed loads floating too (with 7 + n coordinates)."""
    from lxml import etree

    from nedyn.catalogue import MOBILE, erd_robots_dir

    floating_packages = set()
    for srdf in erd_robots_dir().glob("*/srdf/*.srdf"):
        root = etree.parse(str(srdf)).getroot()
        floats = any(j.get("type") == "floating" for j in root.iter("virtual_joint"))
        root_pose = any(j.get("name") == "root_joint" and len(j.get("value", "").split()) == 7
                        for state in root.iter("group_state") for j in state.iter("joint"))
        if floats or root_pose:
            floating_packages.add(srdf.parent.parent.name)
    assert floating_packages and floating_packages <= set(MOBILE), floating_packages - set(MOBILE)
    for name, entry in catalogue().items():
        if not entry.mobile:
            continue
        try:
            fixed = nedyn.load(name)
        except nedyn.ModelError:
            continue                   # no movable joint (quadrotor_base, iris_simple): floating only
        free = nedyn.load(name, base="floating")
        assert (free.nq, free.nv, free.n) == (fixed.n + 7, fixed.n + 6, fixed.n), name


def test_nedyn_models_says_which_robots_are_mobile():
    from nedyn.info import format_models

    rows = {line.split()[0]: line.split() for line in format_models().splitlines()[1:] if line and line[0] != " "}
    assert rows["solo"][4] == "quadruped" and rows["talos_reduced"][4] == "humanoid" and rows["ur5"][4] == "-"
    assert rows["borinot_flying_arm_2"][4] == "flying" and rows["talos_left_arm"][4] == "-"
