"""URDF files: what is loaded, what is refused (with the file and the element), and
what is loaded with a lint warning."""

import numpy as np
import pytest

import nedyn
import pinocchio_reference
from nedyn.cli import main
from bad_files import BAD_URDFS as BAD, edit
from robot_texts import BRANCHY as VALID
from tolerances import ROUNDING, scaled_error



def write(tmp_path, text, name="robot.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return path




def test_valid_urdf_loads_as_a_tree(tmp_path):
    robot = nedyn.load(write(tmp_path, VALID))
    assert robot.name == "branchy"
    assert robot.joint_names == ("shoulder", "elbow", "slide")          # depth first, declaration order
    assert robot.joint_types == ("revolute", "continuous", "prismatic")
    assert robot.parent == (-1, 0, 0)
    assert robot.limits.tolist() == [[-2, 2], [-np.inf, np.inf], [0, 0.3]]
    assert robot.viscous.tolist() == [0.5, 0, 0] and robot.coulomb[0].tolist() == [0.2, -0.2]
    assert robot.mimic == {"slide": ("elbow", 0.5, 0.1)}
    assert robot.frames["tool"][0] == 1 and robot.frames["base"][0] == -1
    assert robot.ee_frame == "slider"
    assert robot.lint == ("moving links without <inertial>, loaded with zero mass (PyBullet gives each 1 kg, "
                          "MuJoCo a mass from its collision geometry): tool",)


def test_valid_urdf_agrees_with_pinocchio(tmp_path):
    robot = nedyn.load(write(tmp_path, VALID)).rigid_body()
    model = pinocchio_reference.load_text(VALID)
    q, qd, qdd = np.array([0.3, -1.2, 0.1]), np.array([0.5, 1.0, -0.4]), np.array([1.0, -2.0, 0.5])
    u, M, g = pinocchio_reference.terms(model, robot, q, qd, qdd)
    assert scaled_error(nedyn.ne(robot, q, qd, qdd), u) < ROUNDING
    assert scaled_error(nedyn.inertia(robot, q), M) < ROUNDING
    assert scaled_error(nedyn.gravity(robot, q), g) < ROUNDING


def test_dynamics_become_viscous_and_coulomb_friction(tmp_path):
    robot = nedyn.load(write(tmp_path, VALID))
    q, qdd = np.zeros(3), np.zeros(3)
    for qd1, coulomb in ((0.4, 0.2), (-0.4, -0.2), (0.0, 0.0)):
        qd = np.array([qd1, 0.3, 0.2])
        du = nedyn.ne(robot, q, qd, qdd) - nedyn.ne(robot.without_friction(), q, qd, qdd)
        assert du.tolist() == pytest.approx([0.5 * qd1 + coulomb, 0, 0], abs=1e-15)


def test_fixed_joints_are_fused_into_their_parent(tmp_path):
    """A link carried by a chain of fixed joints (through a massless link) weighs on its
    parent exactly as if its inertial were written in the parent, moved by the chain."""
    mass, com, I = 1.5, np.array([0.05, -0.02, 0.1]), np.diag([0.02, 0.03, 0.04])
    chain = edit('<link name="tool"/>', '<link name="tool"/><link name="flange"><inertial><origin xyz="'
                 + " ".join(repr(float(x)) for x in com) + f'"/><mass value="{mass}"/><inertia ixx="0.02" ixy="0" '
                 'ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial></link>')
    chain = chain.replace("</robot>", '<joint name="flange_mount" type="fixed"><parent link="tool"/>'
                          '<child link="flange"/><origin xyz="0.01 0.02 0.03" rpy="0.4 0 0"/></joint></robot>')
    fused = nedyn.load(write(tmp_path, chain, "chain.urdf"))
    # by hand: flange pose in 'fore' = tool_mount origin @ flange_mount origin
    from urdf_trees import rpy_matrix
    T1, T2 = np.eye(4), np.eye(4)
    T1[:3, :3], T1[:3, 3] = rpy_matrix((0, 0.3, 0)), (0, 0, 0.25)
    T2[:3, :3], T2[:3, 3] = rpy_matrix((0.4, 0, 0)), (0.01, 0.02, 0.03)
    T = T1 @ T2
    c_fore = T[:3, :3] @ com + T[:3, 3]
    I_fore = T[:3, :3] @ I @ T[:3, :3].T
    fore = edit('<inertial><origin xyz="0 0 0.1"/><mass value="1.0"/>\n'
                '      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial>',
                _inertials_as_xml([(1.0, (0, 0, 0.1), np.diag([0.01, 0.01, 0.005])), (mass, c_fore, I_fore)]))
    by_hand = nedyn.load(write(tmp_path, fore, "by_hand.urdf"))
    q, qd, qdd = np.array([0.3, -1.2, 0.1]), np.array([0.5, 1.0, -0.4]), np.array([1.0, -2.0, 0.5])
    assert scaled_error(nedyn.ne(fused, q, qd, qdd), nedyn.ne(by_hand, q, qd, qdd)) < ROUNDING
    assert fused.frames["flange"][0] == fused.joint_names.index("elbow")


def _inertials_as_xml(parts):
    """One <inertial> equal to several, combined by hand (parallel axis theorem)."""
    m = sum(p[0] for p in parts)
    c = sum(p[0] * np.asarray(p[1]) for p in parts) / m
    I = sum(p[2] + p[0] * ((np.asarray(p[1]) - c) @ (np.asarray(p[1]) - c) * np.eye(3)
                           - np.outer(np.asarray(p[1]) - c, np.asarray(p[1]) - c)) for p in parts)
    r = lambda x: repr(float(x))  # noqa: E731
    return (f'<inertial><origin xyz="{r(c[0])} {r(c[1])} {r(c[2])}"/><mass value="{r(m)}"/>'
            f'<inertia ixx="{r(I[0, 0])}" ixy="{r(I[0, 1])}" ixz="{r(I[0, 2])}" iyy="{r(I[1, 1])}" '
            f'iyz="{r(I[1, 2])}" izz="{r(I[2, 2])}"/></inertial>')


def test_meshes_are_never_opened(tmp_path):
    assert "package://nowhere/upper.stl" in VALID
    nedyn.load(write(tmp_path, VALID))      # the mesh files do not exist




@pytest.mark.parametrize("text,fragments", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_urdf_is_refused_naming_the_file_and_element(tmp_path, text, fragments):
    path = write(tmp_path, text)
    with pytest.raises(nedyn.ModelError) as info:
        nedyn.load(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    for fragment in fragments:
        assert fragment in message, (fragment, message)


LINTED = [
    ("triangle inequality", edit('ixx="0.03" ixy="0.001" ixz="0" iyy="0.04" iyz="0" izz="0.05"',
                                 'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.05"'),
     "link 'upper': inertia breaks the triangle inequality: principal moments [0.01, 0.01, 0.05]"),
    ("indefinite inertia", edit('izz="0.005"', 'izz="-0.005"'), "link 'fore': inertia must be positive semi-definite"),
    ("non-unit axis", edit('<axis xyz="0 1 0"/>', '<axis xyz="0 2 0"/>'), "joint 'elbow': axis [0.0, 2.0, 0.0] has norm 2; normalised"),
    ("link without inertial", edit('<inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" '
                                   'iyz="0" izz="0.001"/></inertial>', ""),
     "moving links without <inertial>, loaded with zero mass (PyBullet gives each 1 kg, MuJoCo a mass from "
     "its collision geometry): tool, slider"),
    ("revolute joint without limits", edit('<limit lower="-2" upper="2" effort="10" velocity="1"/>', ""),
     "joint 'shoulder': revolute joint without <limit lower upper>; unbounded"),
    # issue 13: what was silently ignored or taken as written
    ("mass 0 with an inertia", edit('<mass value="2.0"/>', '<mass value="0"/>'),
     "link 'upper': mass 0 with a non-zero inertia, physically meaningless (MuJoCo drops it); loaded as written"),
    ("two inertials", edit('izz="0.005"/></inertial>', 'izz="0.005"/></inertial>\n<inertial><mass value="9"/>'
                           '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>'),
     "link 'fore': 2 <inertial> elements (lines 11, 13); only the first (line 11) is used"),
    ("two masses", edit('<mass value="1.0"/>', '<mass value="1.0"/><mass value="3.0"/>'),
     "link 'fore': 2 <mass> elements in its <inertial> (lines 11, 11); only the first (line 11) is used"),
    ("two inertias", edit('izz="0.005"/>', 'izz="0.005"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>'),
     "link 'fore': 2 <inertia> elements in its <inertial> (lines 12, 12); only the first (line 12) is used"),
    ("two origins of an inertial", edit('<origin xyz="0 0 0.1"/>', '<origin xyz="0 0 0.1"/><origin xyz="0 0 0.5"/>'),
     "link 'fore': 2 <origin> elements in its <inertial> (lines 11, 11); only the first (line 11) is used"),
    ("two axes", edit('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/>\n<axis xyz="1 0 0"/>'),
     "joint 'elbow': 2 <axis> elements (lines 25, 26); only the first (line 25) is used"),
    ("two origins of a joint", edit('<origin xyz="0.4 0 0" rpy="1.5707963267948966 0 0"/>',
                                    '<origin xyz="0.4 0 0" rpy="1.5707963267948966 0 0"/><origin xyz="1 1 1"/>'),
     "joint 'elbow': 2 <origin> elements (lines 24, 24); only the first (line 24) is used"),
    ("misspelt element", edit('<origin xyz="0.4 0 0" rpy="1.5707963267948966 0 0"/>',
                              '<orgin xyz="0.4 0 0" rpy="1.5707963267948966 0 0"/>'),
     "joint 'elbow' (line 24): unknown element <orgin> in <joint>, ignored (did you mean <origin>?)"),
    ("misspelt attribute", edit('<origin xyz="0.4 0 0"', '<origin xzy="0.4 0 0"'),
     "joint 'elbow' (line 24): unknown attribute 'xzy' of <origin>, ignored (did you mean 'xyz'?)"),
    ("unknown element in an inertial", edit('<mass value="1.0"/>', '<mass value="1.0"/><centre_of_mass/>'),
     "link 'fore' (line 11): unknown element <centre_of_mass> in <inertial>, ignored"),
    ("unknown attribute of a mass", edit('<mass value="1.0"/>', '<mass value="1.0" unit="kg"/>'),
     "link 'fore' (line 11): unknown attribute 'unit' of <mass>, ignored"),
]


@pytest.mark.parametrize("text,warning", [c[1:] for c in LINTED], ids=[c[0] for c in LINTED])
def test_questionable_urdf_loads_with_a_lint_warning(tmp_path, text, warning):
    robot = nedyn.load(write(tmp_path, text))
    assert any(m.startswith(warning) for m in robot.lint), robot.lint


def test_the_same_unknown_attribute_in_many_joints_is_one_warning(tmp_path):
    text = VALID.replace('effort="10"', 'effort="10" current="3"')
    robot = nedyn.load(write(tmp_path, text))
    assert [m for m in robot.lint if "current" in m] == [
        "joints 'shoulder' (line 20), 'slide' (line 32): unknown attribute 'current' of <limit>, ignored"]


# URDF elements and attributes nedyn does not read, and common extensions (PyBullet's <contact>, Pinocchio's
# <collision_checking>, Isaac Sim's dont_collapse, <gazebo>, <transmission>, ros2_control, ...): not reported
# as unknown
KNOWN_UNUSED = (
    VALID.replace('<link name="tool"/>', '<link name="tool"><visual name="v"><origin xyz="0 0 0"/><geometry><box '
                  'size="1 1 1"/></geometry><material name="grey"><color rgba="1 1 1 1"/></material></visual>'
                  '<collision name="c"><geometry><sphere radius="0.1"/></geometry></collision>'
                  '<contact><lateral_friction value="1"/></contact></link>')
    .replace('name="tool_mount" type="fixed"', 'name="tool_mount" type="fixed" dont_collapse="true"')
    .replace('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/><calibration rising="0.1"/><safety_controller '
             'soft_lower_limit="-1" soft_upper_limit="1" k_position="10" k_velocity="1"/><dynamics damping="0"/>')
    .replace("</robot>", '<material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>'
             '<transmission name="t"><type>transmission_interface/SimpleTransmission</type><joint name="elbow">'
             '<hardwareInterface>EffortJointInterface</hardwareInterface></joint></transmission>'
             '<gazebo reference="upper"><mu1>0.2</mu1></gazebo><ros2_control name="r" type="system"/></robot>')
)


def test_known_urdf_elements_that_nedyn_does_not_use_are_not_linted(tmp_path):
    assert nedyn.load(write(tmp_path, KNOWN_UNUSED)).lint == nedyn.load(write(tmp_path, VALID, "valid.urdf")).lint


def test_expanded_xacro_output_keeps_the_namespace_and_loads(tmp_path):
    """xacro's output keeps xmlns:xacro on <robot> (38 of the 69 example-robot-data URDFs do)."""
    text = VALID.replace('<robot name="branchy">', '<robot name="branchy" xmlns:xacro="http://www.ros.org/wiki/xacro">')
    assert nedyn.load(write(tmp_path, text)).lint == nedyn.load(write(tmp_path, VALID, "valid.urdf")).lint


def test_a_xacro_file_by_its_suffix_is_expanded_first(tmp_path):
    """A .xacro file goes through xacro (tests/library/test_xacro.py), plain URDF in it too."""
    assert nedyn.load(write(tmp_path, VALID, "arm.urdf.xacro")).joint_names == ("shoulder", "elbow", "slide")


def test_blank_lines_before_the_xml_declaration_are_read_with_a_lint_warning(tmp_path):
    """XML allows nothing before its declaration; PyBullet, Pinocchio and MuJoCo read such a file."""
    robot = nedyn.load(write(tmp_path, "\n\n  " + VALID))
    assert robot.joint_names == ("shoulder", "elbow", "slide")
    assert robot.lint[0] == ("whitespace before the XML declaration (lines 1..3), which XML does not allow; "
                             "read without it")
    # the lines of messages stay those of the file
    with pytest.raises(nedyn.ModelError, match=r"link 'upper' \(line 6\): <mass value='two'>"):
        nedyn.load(write(tmp_path, "\n\n" + edit('<mass value="2.0"/>', '<mass value="two"/>')))


def test_trailing_nul_bytes_are_read_with_a_lint_warning(tmp_path):
    path = tmp_path / "robot.urdf"
    path.write_bytes(VALID.encode() + b"\x00\x00\n")
    robot = nedyn.load(path)
    assert robot.joint_names == ("shoulder", "elbow", "slide")
    assert robot.lint[0] == (f"2 NUL bytes at the end of the file (offset {len(VALID.encode())}), which XML "
                             "does not allow; read without them")


def test_a_utf16_file_is_not_taken_for_nul_bytes(tmp_path):
    path = tmp_path / "robot.urdf"
    path.write_bytes(VALID.replace('<?xml version="1.0"?>', '<?xml version="1.0" encoding="UTF-16"?>')
                     .encode("utf-16"))
    assert nedyn.load(path).lint == nedyn.load(write(tmp_path, VALID, "valid.urdf")).lint


def test_non_unit_axis_is_normalised(tmp_path):
    robot = nedyn.load(write(tmp_path, edit('<axis xyz="0 1 0"/>', '<axis xyz="0 2 0"/>')))
    assert robot.axis[1].tolist() == [0.0, 1.0, 0.0]


def test_ur5_wrench_at_tool0_adds_the_frame_jacobian_transpose():
    """tool0 is fused into wrist_3_link; Pinocchio's LOCAL frame Jacobian of tool0 maps
    the wrench the tool exerts, in tool0, to joint torques."""
    import pinocchio as pin
    robot = nedyn.load("ur5").rigid_body()
    model = pinocchio_reference.load_file(robot.path)
    data = model.createData()
    q = np.array([0.3, -1.0, 1.2, 0.4, -0.6, 0.9])
    w = np.array([3.0, -1.0, 2.0, 0.4, -0.2, 0.7])
    J = pin.computeFrameJacobian(model, data, q, model.getFrameId("tool0"), pin.ReferenceFrame.LOCAL)
    du = nedyn.ne(robot, q, q, q, wrench=w, wrench_frame="tool0") - nedyn.ne(robot, q, q, q)
    assert scaled_error(du, J.T @ w) < ROUNDING


def test_wrench_frame_without_a_wrench_is_refused():
    robot, z = nedyn.load("ur5"), np.zeros(6)
    for q in (z, z[None]):           # the one-state shortcut and the batch
        with pytest.raises(ValueError, match="wrench_frame given without a wrench"):
            nedyn.ne(robot, q, q, q, wrench_frame="tool0")
    with pytest.raises(ValueError, match="wrench_frame given without a wrench"):
        nedyn.newton_euler.ne_alpha(robot, z[None], z[None], z[None], wrench_frame="tool0")


def test_unknown_wrench_frame_is_refused():
    robot = nedyn.load("ur5")
    with pytest.raises(ValueError, match="robot 'ur5' has no frame 'tool1'"):
        nedyn.ne(robot, np.zeros(6), np.zeros(6), np.zeros(6), wrench=np.zeros(6), wrench_frame="tool1")


def test_info_describes_the_tree_and_the_mimic_joint(tmp_path, capsys):
    assert main(["info", str(write(tmp_path, VALID))]) == 0
    out = capsys.readouterr().out
    assert out.startswith("branchy: 3 joints (1R 1P 1C), tree")
    assert "Kinematic tree" in out and "0.5 * elbow + 0.1" in out
    assert "upper, slider" not in out and "fore, tool" in out


def test_models_lists_every_name_with_its_source(capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line and not line.startswith(" ")}
    assert rows["ur5"][1:4] == ["6", "6R", "chain"] and rows["ur5"][-1] == "ur_description/urdf/ur5_robot.urdf"
    assert rows["talos_reduced"][3] == "tree"
    assert rows["puma560"][-1] == "models/puma560.toml"
    assert rows["anymal_b_simple_anymal"][-1] == "anymal_b_simple_description/robots/anymal.urdf"
    assert rows["anymal_c_simple_anymal"][-1] == "anymal_c_simple_description/urdf/anymal.urdf"
    assert "ur3: ur_description/urdf/ur3.urdf: <robot> (line 6) has no 'name' attribute" in out
    assert "xarm7" in rows and "alexander_v1.lowerBodyOnly" in rows


def test_a_name_with_a_dot_loads_by_name():
    assert nedyn.load("alexander_v1.lowerBodyOnly").n == 13
