"""Named poses from the robots' SRDF files, as Pinocchio reads them."""

from __future__ import annotations

import numpy as np
import pytest

import nedyn
from nedyn.catalogue import catalogue
from nedyn.srdf import find_srdf

WITH_POSES = [name for name, entry in catalogue().items() if entry.origin != "nedyn" and find_srdf(entry.path)]


@pytest.mark.parametrize("name", WITH_POSES)
def test_poses_are_pinocchios_reference_configurations(name):
    import pinocchio as pin
    import reference

    try:
        robot = nedyn.load(name, base="floating")
    except nedyn.ModelError:
        pytest.skip(f"{name} does not load")
    model = pin.buildModelFromUrdf(str(robot.path), pin.JointModelFreeFlyer())
    pin.loadReferenceConfigurations(model, str(find_srdf(robot.path)), False)
    with reference.engine("pinocchio").load(robot, "native") as instance:
        for pose in robot.srdf_poses:
            q = np.concatenate([robot.root_poses.get(pose, [0, 0, 0, 0, 0, 0, 1]), robot.poses[pose]])
            expected = model.referenceConfigurations[pose]
            if pose not in robot.root_poses:       # Pinocchio keeps its neutral base where the SRDF gives none
                q[:7] = expected[:7]
            assert np.abs(instance._config(q) - expected).max() < 1e-12, pose


def test_talos_half_sitting_and_its_root_pose():
    robot = nedyn.load("talos_reduced", base="floating")
    assert robot.srdf_poses == ("half_sitting",)
    pose = dict(zip(robot.joint_names, robot.poses["half_sitting"]))
    assert pose["leg_left_4_joint"] == pytest.approx(0.859395, abs=1e-9)      # the knees bent (the file says 0.859395)
    assert robot.root_poses["half_sitting"][2] == pytest.approx(1.01927, abs=1e-5)
    fixed = nedyn.load("talos_reduced")
    assert np.array_equal(fixed.poses["half_sitting"], robot.poses["half_sitting"])


def test_the_srdf_of_a_urdf_is_its_name_or_the_longest_start_of_it():
    assert find_srdf(catalogue()["solo12"].path).name == "solo.srdf"
    assert find_srdf(catalogue()["talos_reduced"].path).name == "talos.srdf"
    assert find_srdf(catalogue()["romeo_small"].path).name == "romeo_small.srdf"
    assert find_srdf(catalogue()["ur10"].path) is None


def test_another_robots_pose_is_not_read_and_says_so():
    robot = nedyn.load("romeo_laas_small")
    assert not robot.srdf_poses
    assert any("pose 'half_sitting' names 1 of the robot's 33 joints and 60 it does not have: another robot's "
               "pose, not read" in line for line in robot.lint)
    pr2 = nedyn.load("pr2")                   # a group's pose: 7 of its 30 joints, none it lacks
    assert set(pr2.srdf_poses) == {"tuck_right_arm", "tuck_left_arm"}
    assert not any("SRDF" in line for line in pr2.lint)


def test_a_continuous_joints_cos_sin_and_a_missing_joint(tmp_path):
    (tmp_path / "pkg" / "urdf").mkdir(parents=True)
    (tmp_path / "pkg" / "srdf").mkdir()
    inertial = ('<inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>'
                '</inertial>')
    urdf = tmp_path / "pkg" / "urdf" / "wheel.urdf"
    urdf.write_text(f'<robot name="wheel"><link name="base"/><link name="a">{inertial}</link>'
                    f'<link name="b">{inertial}</link>'
                    '<joint name="spin" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>'
                    '</joint><joint name="lift" type="prismatic"><parent link="a"/><child link="b"/>'
                    '<axis xyz="0 0 1"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>')
    (tmp_path / "pkg" / "srdf" / "wheel.srdf").write_text(
        '<robot name="wheel"><group_state name="turned" group="all"><joint name="spin" value="0 1"/>'
        '<joint name="root_joint" value="1 2 3 0 0 0 1"/></group_state>'
        '<group_state name="up" group="all"><joint name="lift" value="0.4"/></group_state></robot>')
    robot = nedyn.load(urdf)
    assert robot.poses["turned"] == pytest.approx([np.pi / 2, 0.0])           # (cos, sin); lift left at zero
    assert robot.poses["up"] == pytest.approx([0.0, 0.4])
    assert robot.root_poses["turned"] == pytest.approx([1, 2, 3, 0, 0, 0, 1]) and "up" not in robot.root_poses
