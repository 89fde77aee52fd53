"""xacro files (nedyn/xacro.py): a xacro written for the tests (macros, properties, includes,
arguments, $(find) of its own package and of one on the package path) equals the URDF it
stands for; the xacro sources that installed packages ship load as another expander
(xacrodoc) reads them, or are refused naming the file and line; bad xacro is one line."""

import dataclasses
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import findings
import nedyn
from nedyn.catalogue import erd_robots_dir

ARRAYS = ("R_parent_joint", "p_parent_joint", "axis", "joint_offset", "mass", "com", "inertia_com", "T_body_link",
          "viscous", "coulomb", "limits")


def assert_same_robot(a, b, rtol=1e-12):
    assert (a.name, a.joint_names, a.joint_types, a.parent) == (b.name, b.joint_names, b.joint_types, b.parent)
    for key in ARRAYS:
        x, y = getattr(a, key), getattr(b, key)
        assert np.allclose(x, y, rtol=rtol, atol=1e-15), key
    assert set(a.frames) == set(b.frames)


def _write(folder: Path, files: dict) -> None:
    for name, text in files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))


PACKAGE_XML = "<package format='3'><name>{}</name><version>1.0.0</version></package>"

# an arm package whose top file includes a macro file beside it, a file of another package
# through $(find), and takes two arguments
ARM = {
    "arm_description/package.xml": PACKAGE_XML.format("arm_description"),
    "arm_description/urdf/arm.urdf.xacro": """\
        <?xml version="1.0"?>
        <robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
          <xacro:arg name="links" default="2"/>
          <xacro:arg name="tool" default="true"/>
          <xacro:property name="L" value="0.4"/>
          <xacro:include filename="macros.xacro"/>
          <xacro:include filename="$(find common_parts)/urdf/tool.xacro"/>
          <link name="base"/>
          <xacro:link_and_joint name="l1" parent="base" length="${L}" mass="2.0"/>
          <xacro:if value="${$(arg links) >= 2}">
            <xacro:link_and_joint name="l2" parent="l1" length="${L / 2}" mass="${2.0 / 2}"/>
          </xacro:if>
          <xacro:if value="$(arg tool)">
            <xacro:tool parent="l2"/>
          </xacro:if>
        </robot>
        """,
    "arm_description/urdf/macros.xacro": """\
        <?xml version="1.0"?>
        <robot xmlns:xacro="http://www.ros.org/wiki/xacro">
          <xacro:macro name="link_and_joint" params="name parent length mass">
            <link name="${name}">
              <inertial><origin xyz="${length / 2} 0 0"/><mass value="${mass}"/>
                <inertia ixx="0.001" ixy="0" ixz="0" iyy="${mass * length**2 / 12}" iyz="0" izz="${mass * length**2 / 12}"/>
              </inertial>
            </link>
            <joint name="${name}_joint" type="revolute">
              <parent link="${parent}"/><child link="${name}"/><origin xyz="0 0 0.1" rpy="0 ${pi / 2} 0"/>
              <axis xyz="0 1 0"/><limit lower="${-pi}" upper="${pi}" effort="10" velocity="1"/>
            </joint>
          </xacro:macro>
        </robot>
        """,
    "common/common_parts/package.xml": PACKAGE_XML.format("common_parts"),
    "common/common_parts/urdf/tool.xacro": """\
        <?xml version="1.0"?>
        <robot xmlns:xacro="http://www.ros.org/wiki/xacro">
          <xacro:macro name="tool" params="parent">
            <link name="tool"><inertial><mass value="0.5"/>
              <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
            <joint name="tool_slide" type="prismatic"><parent link="${parent}"/><child link="tool"/>
              <origin xyz="0.2 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.1" effort="1" velocity="1"/></joint>
          </xacro:macro>
        </robot>
        """,
}


def _link(name, parent, length, mass):
    I = mass * length ** 2 / 12
    return f"""
      <link name="{name}">
        <inertial><origin xyz="{length / 2} 0 0"/><mass value="{mass}"/>
          <inertia ixx="0.001" ixy="0" ixz="0" iyy="{I!r}" iyz="0" izz="{I!r}"/></inertial>
      </link>
      <joint name="{name}_joint" type="revolute">
        <parent link="{parent}"/><child link="{name}"/><origin xyz="0 0 0.1" rpy="0 {np.pi / 2!r} 0"/>
        <axis xyz="0 1 0"/><limit lower="{-np.pi!r}" upper="{np.pi!r}" effort="10" velocity="1"/>
      </joint>"""


# the URDF that arm.urdf.xacro stands for, written by hand
ARM_URDF = f"""<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>{_link("l1", "base", 0.4, 2.0)}{_link("l2", "l1", 0.2, 1.0)}
  <link name="tool"><inertial><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="tool_slide" type="prismatic"><parent link="l2"/><child link="tool"/>
    <origin xyz="0.2 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.1" effort="1" velocity="1"/></joint>
</robot>
"""


@pytest.fixture
def arm(tmp_path):
    _write(tmp_path, ARM)
    (tmp_path / "arm.urdf").write_text(ARM_URDF)
    return tmp_path


def test_a_xacro_with_macros_properties_includes_and_args_equals_its_urdf(arm):
    xacro_file = arm / "arm_description/urdf/arm.urdf.xacro"
    robot = nedyn.load(xacro_file, package_path=[arm / "common"])
    assert_same_robot(robot, nedyn.load(arm / "arm.urdf"))
    assert robot.path == str(xacro_file) and robot.description.expansion.urdf.count("<link") == 4
    q = np.array([0.3, -0.7, 0.05])
    assert np.allclose(nedyn.ne(robot, q, q, q), nedyn.ne(nedyn.load(arm / "arm.urdf"), q, q, q), rtol=1e-14)


def test_arguments_change_the_expansion(arm):
    xacro_file = arm / "arm_description/urdf/arm.urdf.xacro"
    short = nedyn.load(xacro_file, args={"links": 1, "tool": "false"}, package_path=[arm / "common"])
    assert short.joint_names == ("l1_joint",)


def test_packages_are_found_on_ros_package_path(arm, monkeypatch):
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(arm / "common"))
    assert nedyn.load(arm / "arm_description/urdf/arm.urdf.xacro").n == 3


def test_a_package_not_found_names_the_file_the_line_and_where_it_looked(arm, monkeypatch):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    with pytest.raises(nedyn.ModelError) as e:
        nedyn.load(arm / "arm_description/urdf/arm.urdf.xacro")
    message = str(e.value)
    assert message.startswith(f"{arm / 'arm_description/urdf/arm.urdf.xacro'}: line 7: xacro: package 'common_parts' "
                              "not found")
    assert "--package-path" in message and "\n" not in message


@pytest.mark.parametrize("files, where, phrase", [
    ({"a.xacro": "<robot name='r' xmlns:xacro='http://www.ros.org/wiki/xacro'>\n\n"
                 "  <xacro:include filename='missing.xacro'/>\n</robot>"},
     "a.xacro: line 3", "no such file to include"),
    ({"a.xacro": "<robot name='r' xmlns:xacro='http://www.ros.org/wiki/xacro'>\n<link name='a'>\n"
                 "<inertial><mass value='${m1}'/></inertial></link>\n</robot>"},
     "a.xacro: line 3", "name 'm1' is not defined"),
    ({"a.xacro": "<robot name='r' xmlns:xacro='http://www.ros.org/wiki/xacro'>\n<link name='$(arg side)'/>\n</robot>"},
     "a.xacro: line 2", "undefined argument 'side'"),
    ({"a.xacro": "<robot name='r' xmlns:xacro='http://www.ros.org/wiki/xacro'>\n"
                 "<xacro:include filename='b.xacro'/>\n</robot>",
      "b.xacro": "<robot xmlns:xacro='http://www.ros.org/wiki/xacro'>\n<link name='a'>\n</robot>"},
     "b.xacro: line 3", "invalid XML: mismatched tag"),
])
def test_bad_xacro_is_one_line_naming_the_file_and_line(tmp_path, files, where, phrase):
    _write(tmp_path, files)
    with pytest.raises(nedyn.ModelError) as e:
        nedyn.load(tmp_path / "a.xacro")
    message = str(e.value)
    assert message.startswith(str(tmp_path / where)) and phrase in message and "\n" not in message


def test_an_argument_the_file_does_not_declare_is_refused(arm):
    with pytest.raises(nedyn.ModelError, match=r"xacro argument 'link' given, and the file declares no such "
                                               r"<xacro:arg> \(its arguments: links, tool\)"):
        nedyn.load(arm / "arm_description/urdf/arm.urdf.xacro", args={"link": 1}, package_path=[arm / "common"])
    with pytest.raises(ValueError, match="args and package_path are for xacro files"):
        nedyn.load("puma560", args={"x": 1})


def test_the_command_line_takes_xacro_arguments_and_refuses_bad_xacro_with_exit_status_2(arm, tmp_path):
    xacro_file = str(arm / "arm_description/urdf/arm.urdf.xacro")
    common = ["--package-path", str(arm / "common")]
    run = subprocess.run([sys.executable, "-m", "nedyn", "info", xacro_file, "--xacro-arg", "links=1",
                          "--xacro-arg", "tool=false", *common], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("arm: 1 joints (1R), chain")
    check = subprocess.run([sys.executable, "-m", "nedyn", "check", xacro_file, *common, "--engines", "pinocchio",
                            "--samples", "1"], capture_output=True, text=True)
    assert check.returncode == 0, check.stdout + check.stderr
    assert "nedyn-fails 0" in check.stdout
    bad = tmp_path / "bad.urdf.xacro"
    bad.write_text("<robot name='r' xmlns:xacro='http://www.ros.org/wiki/xacro'>\n<xacro:include filename='no.xacro'/>"
                   "\n</robot>")
    for command in (["info", str(bad)], ["check", str(bad)], ["info", xacro_file, "--xacro-arg", "links"]):
        run = subprocess.run([sys.executable, "-m", "nedyn", *command], capture_output=True, text=True)
        assert run.returncode == 2 and run.stderr.count("\n") == 1, run.stderr


def test_native_engines_read_the_expansion(arm):
    import reference
    robot = nedyn.load(arm / "arm_description/urdf/arm.urdf.xacro", package_path=[arm / "common"])
    q = np.array([0.3, -0.7, 0.05])
    for name in ("pinocchio", "mujoco", "pybullet"):
        with reference.engine(name).load(robot, "native") as instance:
            assert np.allclose(instance.gravity(q), nedyn.gravity(robot, q), rtol=1e-9, atol=1e-12), name


# -- the xacro sources installed packages ship ------------------------------------------------

def _rtbdata() -> Path:
    import rtbdata
    return Path(rtbdata.__file__).parent


def _packages(path: Path) -> dict:
    """The rtbdata package folders above a file (rtbdata ships them without package.xml):
    name -> folder, as robotics-toolbox-python registers them with xacrodoc."""
    return {folder.name: folder for folder in path.parents if folder.name.endswith(("_description", "_descriptions"))
            or folder.parent.name.endswith("_description")}


def _xacrodoc_robot(path: Path, tmp_path: Path):
    """nedyn's reading of xacrodoc's expansion of the file (another expander: it compiles the
    text, so relative includes are looked for in the working directory)."""
    from xacrodoc import XacroDoc, packages
    packages.reset()
    packages.update_package_cache({name: str(folder) for name, folder in _packages(path).items()})
    cwd = os.getcwd()
    os.chdir(path.parent)
    try:
        urdf = XacroDoc.from_file(str(path), resolve_packages=False).to_urdf_string()
    finally:
        os.chdir(cwd)
        packages.reset()
    out = tmp_path / (path.name.removesuffix(".xacro").removesuffix(".urdf") + ".urdf")
    out.write_text(urdf)
    return nedyn.load(out)


def test_the_toolboxs_xacro_robots_load_and_equal_xacrodocs_expansion(tmp_path):
    """rtbdata (robotics-toolbox-python's data) ships real-world xacro files: every one that
    xacrodoc expands, nedyn expands to the same robot; the table goes to the figures."""
    rows, same = [], 0
    for path in sorted(_rtbdata().rglob("*.xacro")):
        text = path.read_text(errors="replace")
        if "<xacro:macro" in text and "<link" not in text.split("</xacro:macro>")[-1] and \
                "xacro:include" not in text.split("</xacro:macro>")[-1]:
            continue                          # a file of macros only, included by the others
        try:
            theirs = _xacrodoc_robot(path, tmp_path)
        except Exception as e:                # xacrodoc or the URDF reader refuses it
            theirs = e
        try:
            ours = nedyn.load(path, package_path=[f"{name}={folder}" for name, folder in _packages(path).items()])
        except nedyn.ModelError as e:
            ours = e
        relative = path.relative_to(_rtbdata())
        if isinstance(theirs, Exception) or isinstance(ours, Exception):
            rows.append(f"  {relative}: nedyn {_outcome(ours)}; xacrodoc {_outcome(theirs)}")
            if not isinstance(theirs, Exception):
                pytest.fail(f"{relative}: xacrodoc expands it, nedyn refuses it: {ours}")
            continue
        assert_same_robot(dataclasses.replace(ours, name=theirs.name), theirs)
        same += 1
        rows.append(f"  {relative}: {ours.n} joints, the same robot")
    assert same >= 5
    findings.LINES.append(f"rtbdata's xacro files: {same} expand to the robot xacrodoc's expansion reads as")
    findings.LINES.extend(rows)


def _outcome(result) -> str:
    return f"refuses it ({' '.join(str(result).split())[:120]})" if isinstance(result, Exception) else "expands it"


def test_example_robot_datas_xacro_sources_are_refused_naming_the_file_and_line():
    """The wheel ships hector's quadrotor as xacro too: quadrotor_base.xacro includes its macro
    file through package:// (which xacro does not resolve in an include, and at a path the
    wheel does not have), and quadrotor_base.urdf.xacro only defines the macro."""
    folder = erd_robots_dir() / "hector_description" / "robots"
    with pytest.raises(nedyn.ModelError) as e:
        nedyn.load(folder / "quadrotor_base.xacro")
    assert str(e.value).startswith(f"{folder / 'quadrotor_base.xacro'}: line 3: xacro: no such file to include")
    assert "not package://" in str(e.value)
    with pytest.raises(nedyn.ModelError, match=r"quadrotor_base.urdf.xacro \(expanded by xacro\): <robot> \(line \d+\) "
                                               "has no 'name' attribute"):
        nedyn.load(folder / "quadrotor_base.urdf.xacro")


def test_an_unexpanded_xacro_urdf_is_still_refused(arm):
    """A .urdf holding xacro constructs is refused, with the advice to expand it."""
    urdf = arm / "unexpanded.urdf"
    urdf.write_text((arm / "arm_description/urdf/arm.urdf.xacro").read_text())
    with pytest.raises(nedyn.ModelError, match=r"unexpanded xacro: <xacro:arg> \(line 3\)"):
        nedyn.load(urdf)
