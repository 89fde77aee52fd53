"""The engines on MJCF files: Pinocchio's own MJCF reader (the independent witness) and
MuJoCo's model of the file as written. Each of Pinocchio's quirks (reference/pinocchio_mjcf.py)
is shown on a file written to have it alone, and its ablation takes the disagreement away;
MuJoCo's native records say that it shares nedyn's reading."""

import math

import numpy as np
import pytest

import nedyn
import reference
from reference import pinocchio_mjcf
from reference.check import build_case, check_case
from reference.check.compare import SHARED_READING

SPHERE_ARM = """<mujoco model="quirk">{head}
  <worldbody>
    <body name="upper" pos="0 0 1">
      <joint name="shoulder" axis="0 1 0"/>
      {geoms}
      <body name="lower" pos="0.5 0 0">
        <joint name="elbow" axis="0 1 0"/>
        <geom name="lower" type="capsule" fromto="0 0 0 0.4 0 0" size="0.04"/>
      </body>
    </body>
  </worldbody>
</mujoco>"""
CAPSULE = '<geom name="upper" type="capsule" fromto="0 0 0 0.5 0 0" size="0.05"{extra}/>'


def _robot(tmp_path, head="", geoms=CAPSULE.format(extra="")):
    path = tmp_path / "quirk.xml"
    path.write_text(SPHERE_ARM.format(head=head, geoms=geoms))
    return nedyn.load(path)


QUIRKS = {
    "settotalmass": dict(head='<compiler settotalmass="7"/>'),
    "default mass": dict(head='<default><geom mass="1.5"/></default>'),
    "decorations": dict(geoms=CAPSULE.format(extra="") + '<geom name="shade" type="sphere" size="0.2" pos="0.3 0 0" '
                                                          'contype="0" conaffinity="0"/>'),
    "gravity": dict(head='<option gravity="0 0 -3"/>'),
    "gravity flag": dict(head='<option><flag gravity="disable"/></option>'),
}
CAUSES = {"settotalmass": "settotalmass", "default mass": "default class", "decorations": "contype = conaffinity",
          "gravity": "<option gravity>", "gravity flag": "<flag gravity>"}


@pytest.mark.parametrize("quirk", QUIRKS)
def test_each_pinocchio_quirk_alone_and_its_ablation(tmp_path, quirk):
    robot = _robot(tmp_path, **QUIRKS[quirk])
    q = np.array([0.4, -0.9])
    with reference.engine("pinocchio").load(robot, "native") as pin:
        theirs = pin.gravity(q)
    ours = nedyn.gravity(robot, q)
    assert np.abs(theirs - ours).max() > 1e-3 * max(1.0, np.abs(ours).max())      # Pinocchio reads it otherwise
    found = pinocchio_mjcf.ablations(robot)
    assert len(found) == 1 and CAUSES[quirk] in found[0].cause
    as_pinocchio_reads_it = found[0].variant(robot)
    assert np.abs(theirs - nedyn.gravity(as_pinocchio_reads_it, q)).max() < 1e-12 * max(1.0, np.abs(ours).max())


def test_the_check_blames_pinocchio_for_its_quirk_and_names_it(tmp_path):
    robot = _robot(tmp_path, head='<compiler settotalmass="7"/>')
    result = check_case(build_case(robot.path, 4, 0), ("pinocchio", "mujoco"), ("native", "canonical"))
    gravity = next(r for r in result.records if (r.engine, r.mode, r.quantity) == ("pinocchio", "native", "gravity"))
    assert gravity.status == "engine-outlier"
    assert gravity.cause.startswith("Pinocchio's MJCF reader ignores <compiler settotalmass>: settotalmass 7 kg")
    assert all(r.status in ("agree", "unsupported") for r in result.records if r.engine == "mujoco")


def test_a_file_without_quirks_agrees_with_pinocchio(tmp_path):
    robot = _robot(tmp_path)
    assert pinocchio_mjcf.ablations(robot) == []
    result = check_case(build_case(robot.path, 4, 0), ("pinocchio",), ("native",))
    assert {r.status for r in result.records} <= {"agree", "unsupported"}
    assert any(r.status == "agree" and r.quantity == "inverse_dynamics" for r in result.records)


def test_pinocchios_coriolis_matrix_on_a_composite_joint_is_not_its_own_bias(tmp_path):
    """Pinocchio issue 2053: with a composite joint (cheetah's rootx, rootz, rooty), C v + g
    differs from nonLinearEffects in Pinocchio itself; by Kawasaki's formula over its bias
    forces, it is nedyn's Christoffel matrix."""
    robot = nedyn.load("cheetah")
    rng = np.random.default_rng(3)
    q, qd = rng.uniform(-1, 1, robot.n), rng.uniform(-1, 1, robot.n)
    with reference.engine("pinocchio").load(robot, "native") as pin:
        C, c = pin.coriolis_matrix(q, qd), pin.coriolis(q, qd)
    assert np.abs(C @ qd - c).max() > 0.1
    with reference.engine("pinocchio", kawasaki_coriolis=True).load(robot, "native") as pin:
        kawasaki = pin.coriolis_matrix(q, qd)
    as_read = pinocchio_mjcf.ablations(robot)[0].variant(robot)        # settotalmass, as Pinocchio reads it
    assert np.abs(kawasaki - nedyn.coriolis_matrix(as_read, q, qd)).max() < 1e-10


def test_pinocchio_reads_only_the_first_body_of_the_world(tmp_path):
    robot = nedyn.load("gymnasium_reacher")     # the arm, and the target on two slides
    with pytest.raises(reference.Unsupported, match=r"gives 'reacher' 2 degrees of freedom, the file 4: it reads "
                                                    r"only the first body under <worldbody>, and leaves out 'target'"):
        reference.engine("pinocchio").load(robot, "native")


def test_mujocos_native_records_share_nedyns_reading_and_do_not_vouch_for_it():
    from reference.check.verdict import witnesses_parsing

    result = check_case(build_case("pendulum", 2, 0), ("mujoco",), ("native",))
    records = [r for r in result.records if r.status == "agree" and r.engine == "mujoco"]
    assert records and all(SHARED_READING in r.evidence for r in records)
    assert not any(witnesses_parsing(r) for r in records)


def test_a_welded_free_joint_is_compared_in_the_canonical_mode_only():
    robot = nedyn.load("ant", base="fixed")
    for name in ("pinocchio", "mujoco"):
        with pytest.raises(reference.Unsupported, match="welded the free joint 'root'"):
            reference.engine(name).load(robot, "native")
        with reference.engine(name).load(robot, "canonical") as instance:
            q = np.zeros(robot.n)
            assert np.allclose(instance.gravity(q), nedyn.gravity(robot.without_friction(), q), atol=1e-12)


def test_floating_mjcf_models_agree_with_pinocchio_natively():
    """The free joint is Pinocchio's free flyer, its coordinates nedyn's: the dm_control
    humanoid's u at random states."""
    robot = nedyn.load("dm_control_humanoid")
    assert robot.floating
    rng = np.random.default_rng(5)
    q = np.concatenate([rng.uniform(-1, 1, 3), [0.1, -0.2, 0.3, math.sqrt(1 - 0.14)], rng.uniform(-1, 1, robot.n)])
    v, a = rng.uniform(-1, 1, robot.nv), rng.uniform(-1, 1, robot.nv)
    with reference.engine("pinocchio").load(robot, "native") as pin:
        theirs = pin.inverse_dynamics(q, v, a)
    ours = nedyn.ne(robot.without_friction(), q, v, a)
    assert np.abs(theirs - ours).max() < 1e-12 * max(1.0, np.abs(ours).max())


@pytest.mark.parametrize("name", ["humanoid_CMU", "dm_control_humanoid", "ant", "fish"])
def test_pinocchios_free_flyer_is_placed_where_the_file_floats_the_body(name):
    """Pinocchio's MJCF free flyer has the body's pose in the file as its joint placement
    (humanoid_CMU: a translation (0, 1, 1) with 4.1.0, the body's rotation too with 3.9.0)
    and its q relative to it; the instance composes nedyn's root pose with its inverse, so
    that every body is where nedyn (and MuJoCo) put it."""
    robot = nedyn.load(name)
    rng = np.random.default_rng(2)
    quaternion = rng.normal(size=4)
    q = np.concatenate([rng.uniform(-1, 1, 3), quaternion / np.linalg.norm(quaternion), rng.uniform(-1, 1, robot.n)])
    with reference.engine("pinocchio").load(robot, "native") as pin:
        shared = [f for f in robot.description.frames_in_bodies if pin.frame_id(f) is not None]
        assert robot.base_link in shared and len(shared) > robot.n // 2
        for frame in shared:
            assert np.abs(pin.frame_pose(q, frame) - nedyn.frame_pose(robot, q, frame)).max() < 1e-12, frame
