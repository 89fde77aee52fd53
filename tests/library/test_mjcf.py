"""MJCF through MuJoCo's compiler (nedyn/mjcf.py): every model of the dm_control suite and of
gymnasium's MuJoCo environments loads or is refused with its reason (the table is printed in
the "nedyn figures" section), nedyn's kinematics put every MuJoCo body where MuJoCo does,
armature and damping are the drive terms, and bad files are one-line errors."""

import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import findings
import nedyn
from nedyn.catalogue import catalogue
from nedyn.mjcf import MJCFDescription, read_spec

MJCF = {name: entry for name, entry in catalogue().items() if entry.format == "mjcf"}

# the files nedyn refuses, and why (a phrase of the reason)
REFUSED = {
    "dog": "2 free joints ('root', 'ball_root')",
    "dm_control_quadruped": "2 free joints ('root', 'ball_root')",
    "lqr": "has no hinge or slide joint",
}


def test_the_catalogue_has_the_mjcf_models_of_both_packages():
    origins = {entry.origin.split()[0] for entry in MJCF.values()}
    assert origins == {"dm-control", "gymnasium"}
    assert len([e for e in MJCF.values() if e.origin.startswith("dm-control")]) == 19
    assert len([e for e in MJCF.values() if e.origin.startswith("gymnasium")]) == 14
    assert {e.licence for e in MJCF.values()} == {"Apache-2.0", "MIT License"}
    # a short name an earlier collection has keeps its file: example-robot-data's quadruped
    assert catalogue()["quadruped"].format == "urdf"
    assert {"dm_control_hopper", "gymnasium_hopper", "dm_control_quadruped"} <= set(MJCF)


def test_every_model_mujoco_compiles_loads_or_is_refused_with_a_reason():
    rows, loaded = [], {}
    for name, entry in MJCF.items():
        model = mujoco.MjModel.from_xml_path(str(entry.path))      # MuJoCo compiles every one
        try:
            robot = nedyn.load(name)
        except nedyn.ModelError as e:
            assert name in REFUSED, f"{name} refused: {e}"
            assert REFUSED[name] in str(e) and str(entry.path) in str(e) and "\n" not in str(e)
            rows.append(f"  {name:26s} refused: {str(e).split(': ', 1)[1]}")
            continue
        assert name not in REFUSED
        assert robot.nv == model.nv, name         # every degree of freedom, the free joint's too
        loaded[name] = robot
        base = "floating (free joint)" if robot.floating else "fixed"
        rows.append(f"  {name:26s} loads: {robot.n} joints ({robot.joint_summary}), {base}, "
                    f"{len(robot.lint)} lint")
    assert len(loaded) == len(MJCF) - len(REFUSED) == 30
    findings.LINES.append(f"MJCF models of dm_control and gymnasium: {len(loaded)} load, {len(REFUSED)} refused")
    findings.LINES.extend(rows)


def _mujoco_state(robot, model, q):
    """MuJoCo's qpos of nedyn's q (a free joint's quaternion scalar first)."""
    qpos = model.qpos0.copy()
    ids = robot.description.joint_ids
    joints = q[7:] if robot.floating else q
    qpos[[model.jnt_qposadr[j] for j in ids]] = joints
    if robot.floating:
        free = model.joint(robot.description.free_joint)
        a = model.jnt_qposadr[free.id]
        qpos[a:a + 3], qpos[a + 3:a + 7] = q[:3], (q[6], q[3], q[4], q[5])
    return qpos


@pytest.mark.parametrize("name", sorted(set(MJCF) - set(REFUSED)))
def test_every_body_and_site_is_where_mujoco_puts_it(name):
    """nedyn's frame poses (the MuJoCo bodies and sites) against MuJoCo's own kinematics,
    at random states: anchors, several joints on a body, ref (qpos0), welded bodies and
    the free joint's coordinates."""
    robot = nedyn.load(name)
    model = mujoco.MjModel.from_xml_path(str(MJCF[name].path))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    for _ in range(3):
        q = rng.uniform(-1.5, 1.5, robot.nq)
        if robot.floating:
            q[3:7] /= np.linalg.norm(q[3:7])
        data.qpos[:] = _mujoco_state(robot, model, q)
        mujoco.mj_kinematics(model, data)
        for frame, (body, T) in robot.description.frames_in_bodies.items():
            world = np.eye(4)
            world[:3, :3], world[:3, 3] = data.xmat[body].reshape(3, 3), data.xpos[body]
            expected = world @ T
            assert np.abs(nedyn.frame_pose(robot, q, frame) - expected).max() < 1e-12, (name, frame)


@given(st.integers(0, 2**32 - 1))
def test_armature_and_damping_are_motor_inertia_and_viscous_friction(seed):
    """u of the robot with its drives equals mj_inverse with MuJoCo's dampers on (springs and
    constraints off): armature in M, damping qd in u."""
    robot = nedyn.load("cheetah")          # armature 0.1 and damping on six joints, springs too
    assert np.abs(robot.motor_inertia).max() > 0 and np.abs(robot.viscous).max() > 0
    model = mujoco.MjModel.from_xml_path(str(MJCF["cheetah"].path))
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_SPRING | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
                                  | mujoco.mjtDisableBit.mjDSBL_ACTUATION)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    q, qd, qdd = (rng.uniform(-2, 2, robot.n) for _ in range(3))
    data.qpos[:], data.qvel[:], data.qacc[:] = _mujoco_state(robot, model, q), qd, qdd
    mujoco.mj_inverse(model, data)
    ours = nedyn.ne(robot, q, qd, qdd)
    assert np.abs(ours - data.qfrc_inverse).max() < 1e-12 * max(1.0, np.abs(ours).max())


def test_what_nedyn_does_not_model_is_in_the_lint():
    lint = " | ".join(nedyn.load("cheetah").lint)
    assert "joint stiffness" in lint and "bthigh 240" in lint
    assert "settotalmass" in lint           # the compiler's own deprecation warning
    assert "fluid density 5000" in " | ".join(nedyn.load("fish").lint)
    assert "equality constraint" in " | ".join(nedyn.load("manipulator").lint)


def _file(tmp_path, body: str, name="m.xml", head="") -> str:
    path = tmp_path / name
    path.write_text(f"<mujoco model='t'>{head}<worldbody>{textwrap.dedent(body)}</worldbody></mujoco>")
    return str(path)


def test_a_body_with_several_joints_gets_a_massless_body_per_joint(tmp_path):
    path = _file(tmp_path, """
        <body name="b" pos="0 0 1">
          <joint name="x" type="slide" axis="1 0 0"/>
          <joint name="h" type="hinge" axis="0 1 0" pos="0.1 0 0.2" range="-1 1"/>
          <geom type="sphere" size="0.1" pos="0.5 0 0"/>
        </body>""")
    robot = nedyn.load(path)
    assert robot.joint_names == ("x", "h") and robot.joint_types == ("prismatic", "revolute")
    assert robot.mass[0] == 0 and robot.mass[1] > 0
    assert robot.parent == (-1, 0)
    assert np.allclose(robot.p_parent_joint[1], [0.1, 0, 0.2])      # the second anchor, in the moved frame
    assert np.allclose(robot.frames["b"][1][:3, 3], [-0.1, 0, -0.2])
    assert isinstance(robot.description, MJCFDescription)
    assert robot.description.joint_bodies == ("b", "b")


def test_a_free_joint_is_the_floating_base_and_base_fixed_welds_it(tmp_path):
    path = _file(tmp_path, """
        <body name="torso" pos="0 0 1.5" euler="0 0 90">
          <freejoint name="root"/>
          <geom type="sphere" size="0.1"/>
          <body name="arm"><joint name="j" axis="0 1 0"/><geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.05"/></body>
        </body>""")
    floating = nedyn.load(path)
    assert floating.floating and floating.base_link == "torso" and floating.root_mass > 0
    fixed = nedyn.load(path, base="fixed")
    assert not fixed.floating and np.allclose(fixed.base[:3, 3], [0, 0, 1.5])
    assert any("free joint 'root' welded" in line for line in fixed.lint)
    assert np.allclose(nedyn.frame_pose(fixed, [0.3], "arm"),
                       nedyn.frame_pose(floating, [0, 0, 1.5, 0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4), 0.3], "arm"))


@pytest.mark.parametrize("body, phrase", [
    ("<body name='b'><joint name='s' type='ball'/><geom size='0.1'/></body>",
     "joint 's' of body 'b' is a ball joint (nedyn has no spherical joint)"),
    ("<body name='a'><freejoint name='f1'/><geom size='0.1'/></body>"
     "<body name='b' pos='1 0 0'><freejoint name='f2'/><geom size='0.1'/></body>", "2 free joints ('f1', 'f2')"),
    ("<body name='a'><joint name='j'/><geom size='0.1'/><body name='b'><freejoint name='f'/><geom size='0.1'/>"
     "</body></body>", "MuJoCo's compiler rejects it: Error: free joint can only be used on top level"),
    ("<body name='a'><freejoint name='f'/><geom size='0.1'/></body>"
     "<body name='b' pos='1 0 0'><joint name='j'/><geom size='0.1'/></body>", "beside other moving bodies"),
    ("<body name='a'><geom size='0.1'/></body>", "has no hinge or slide joint"),
    ("<body name='a'><joint name='j' axis='0 0 0'/><geom size='0.1'/></body>",
     "MuJoCo's compiler rejects it: Error: axis too small in joint"),
    ("<body name='a'><joint name='j' type='hing'/></body>", "MuJoCo's compiler rejects it: XML Error: invalid keyword"),
])
def test_bad_mjcf_is_one_line_naming_the_file(tmp_path, body, phrase):
    path = _file(tmp_path, body)
    with pytest.raises(nedyn.ModelError) as e:
        nedyn.load(path)
    assert str(e.value).startswith(path) and phrase in str(e.value) and "\n" not in str(e.value)


def test_a_missing_include_and_a_foreign_root_are_refused(tmp_path):
    path = tmp_path / "inc.xml"
    path.write_text("<mujoco>\n<include file='nothere.xml'/>\n</mujoco>\n")
    with pytest.raises(nedyn.ModelError, match=r"inc.xml: MuJoCo's compiler rejects it: XML Error: Error opening "
                                               r"file 'nothere.xml'; Element 'include', line 2"):
        nedyn.load(path)
    sdf = tmp_path / "world.xml"
    sdf.write_text("<sdf version='1.6'><model name='m'/></sdf>")
    with pytest.raises(nedyn.ModelError, match=r"world.xml: the root element is <sdf>: neither MJCF"):
        nedyn.load(sdf)
    with pytest.raises(nedyn.ModelError, match="asks for the file.s free joint, and it has none"):
        nedyn.load("cartpole", base="floating")


def test_the_command_line_refuses_an_mjcf_mujoco_rejects_with_exit_status_2(tmp_path):
    path = _file(tmp_path, "<body name='a'><joint name='j' axis='0 0 0'/><geom size='0.1'/></body>")
    for command in (["info", path], ["check", path]):
        run = subprocess.run([sys.executable, "-m", "nedyn", *command], capture_output=True, text=True)
        assert run.returncode == 2, run.stderr
        assert run.stderr.count("\n") == 1 and path in run.stderr and "axis too small" in run.stderr


def test_an_xml_urdf_reads_as_urdf(tmp_path):
    from robot_texts import BRANCHY
    path = tmp_path / "arm.xml"
    path.write_text(BRANCHY)
    assert nedyn.load(path).joint_names == ("shoulder", "elbow", "slide")


def test_read_spec_keeps_the_file_as_written():
    spec = read_spec(MJCF["cheetah"].path)
    assert spec.compiler.settotalmass == 14


def test_the_command_line_evaluates_a_floating_mjcf_model_with_its_base_coordinates(capsys):
    from nedyn.cli import main

    q = ["0", "0", "0.5", "0", "0", "0", "1"] + ["0.1"] * 8           # ant: 7 base coordinates, 8 joints
    assert main(["eval", "ant", "gravity", "--q", *q]) == 0
    out = capsys.readouterr().out.splitlines()
    robot = nedyn.load("ant")
    assert out[0] == "ant: gravity term g(q)" and [line.split()[0] for line in out[1:4]] == ["base", "base", "base"]
    expected = nedyn.gravity(robot, np.array(q, dtype=float))
    assert np.allclose([float(line.split()[-1]) for line in out[1:]], expected, rtol=1e-6, atol=1e-12)
    assert main(["eval", "ant", "gravity", "--base", "fixed", "--q", *q[7:]]) == 0
    assert capsys.readouterr().out.splitlines()[1].startswith("hip_1")
    assert main(["eval", "ant", "gravity", "--q", *q[7:]]) == 2
    assert "expected 15 numbers, got 8" in capsys.readouterr().err
    assert main(["plot", "ant", "--quintic", ",".join("0" * 8), ",".join("1" * 8), "--out", "unused"]) == 2
    assert "give --base fixed" in capsys.readouterr().err
