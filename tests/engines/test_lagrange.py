"""The Euler-Lagrange witness (reference/lagrange.py): agreement with nedyn on random DH
chains (its own reading of the file, and nedyn's Robot), on random URDF trees and on the
catalogue, through the harness's own comparison; and its independence of nedyn's
Newton-Euler code, by its imports, at run time, and by reading the DH file itself."""

import ast
import dataclasses
import pathlib
import sys

import numpy as np
import pytest
from hypothesis import given, note

import findings
import nedyn
import reference
from reference.base import DYNAMICS_QUANTITIES
from nedyn.quantities import QUANTITIES
from reference.check.compare import compare
from reference.check.sampling import States, sample
from robot_texts import dh_toml
from strategies import dh_tables, random_states, seeds
from tolerances import scaled_error
from urdf_trees import to_urdf, trees

ENGINE = reference.engine("lagrange")
SOURCE = pathlib.Path(reference.__file__).parent / "lagrange.py"

DH_MODELS = ["planar2r", "puma560", "puma560akb", "stanford"]
# chains, trees with mimic joints and prismatic fingers (baxter, panda), continuous joints
# (pr2, tiago), humanoids of 32 and 44 joints, and the largest tree of the catalogue
URDF_MODELS = ["ur5", "panda", "baxter", "pr2", "talos_reduced", "talos_full_v2", "tiago", "tiago_dual"]


def load_noted(folder_factory, text: str, suffix: str):
    """Load a drawn robot from its file text, which hypothesis prints if the test fails."""
    note(f"the robot, as a file nedyn loads (save as robot{suffix}):\n{text}")
    path = folder_factory.mktemp("robot") / f"robot{suffix}"
    path.write_text(text)
    return nedyn.load(path)


def assert_agrees(robot, mode, states, label):
    """Every quantity of the engine in mode within its budget of nedyn's on
    robot.without_friction() (the harness's comparison: forward dynamics by its backward
    error in nedyn's equations of motion); returns quantity -> error."""
    with ENGINE.load(robot, mode) as instance:
        assert instance.compared_robot.viscous.max() == 0 == np.abs(instance.compared_robot.coulomb).max()
        records = [compare(instance, quantity, states, label) for quantity in QUANTITIES
                   if quantity in ENGINE.quantities]         # the joint-space dynamics: no frames
    errors = {}
    for r in records:
        if r.status == "unsupported":      # only where M(q) is singular: a massless moving body
            assert r.quantity == "forward_dynamics" and "M(q) is singular" in r.cause, (r.quantity, r.cause)
            continue
        assert not r.disagrees, (f"{mode} {r.quantity}: {r.max_rel_err:.2e} > {ENGINE.budget:g} at "
                                 f"{r.worst_state}, joint {r.worst_joint}")
        errors[r.quantity] = r.max_rel_err
    return errors


def harness_states(robot, seed):
    """Random states as the harness takes them, the forces u those of (q, qd, qdd) in nedyn."""
    q, qd, qdd = random_states(robot.n, seed, batch=4)
    u = nedyn.ne(robot.without_friction(), q, qd, qdd)
    return States(tuple(f"state #{k}" for k in range(len(q))), q, qd, qdd, u)


# -- 1, 2: random robots --------------------------------------------------------------------


@pytest.mark.parametrize("convention", ["standard", "modified"])
@given(data=dh_tables(), seed=seeds)
def test_random_dh_chain_native_and_canonical_agree_with_nedyn(tmp_path_factory, convention, data, seed):
    table = dataclasses.replace(data, convention=convention)
    robot = load_noted(tmp_path_factory, dh_toml(table), ".toml")
    assert robot.path.endswith(".toml")                  # native reads this file
    states = harness_states(robot, seed)
    for mode in ("native", "canonical"):
        for quantity, error in assert_agrees(robot, mode, states, robot.name).items():
            findings.record_worst(f"lagrange {mode} vs nedyn (random DH)", quantity, error, convention)


@given(tree=trees(), seed=seeds)
def test_random_urdf_tree_canonical_agrees_with_nedyn(tmp_path_factory, tree, seed):
    robot = load_noted(tmp_path_factory, to_urdf(tree), ".urdf")
    for quantity, error in assert_agrees(robot, "canonical", harness_states(robot, seed), robot.name).items():
        findings.record_worst("lagrange canonical vs nedyn (random trees)", quantity, error, "random tree")


@given(data=dh_tables(max_joints=4), seed=seeds)
def test_a_dh_table_built_in_code_is_read_from_the_table(data, seed):
    robot = nedyn.robot_from_dh(data)
    assert robot.path is None
    assert_agrees(robot, "native", harness_states(robot, seed), robot.name)


# -- 3: the catalogue -------------------------------------------------------------------------


@pytest.mark.parametrize("model", DH_MODELS)
@pytest.mark.parametrize("mode", ["native", "canonical"])
def test_builtin_dh_models_agree(model, mode):
    robot = nedyn.load(model)
    for quantity, error in assert_agrees(robot, mode, sample(robot, 8, 0), model).items():
        findings.record_worst(f"lagrange {mode} vs nedyn (DH catalogue)", quantity, error, model)


@pytest.mark.parametrize("model", URDF_MODELS)
def test_urdf_catalogue_models_agree_canonical(model):
    robot = nedyn.load(model)
    for quantity, error in assert_agrees(robot, "canonical", sample(robot, 4, 0), model).items():
        findings.record_worst("lagrange canonical vs nedyn (URDF catalogue)", quantity, error, model)


def test_a_moved_base_and_other_gravity_are_the_robots():
    """The base pose and the world gravity come from the Robot, not from the file."""
    robot = nedyn.load("puma560")
    T = np.eye(4)
    T[:3, :3] = nedyn.dh.rotx(2.0)[:3, :3] @ nedyn.dh.rotz(-0.7)[:3, :3]
    T[:3, 3] = (0.3, -1.0, 2.0)
    moved = robot.with_base(T).with_gravity((1.0, -2.0, -9.0))
    for mode in ("native", "canonical"):
        assert_agrees(moved, mode, sample(moved, 4, 1), "moved puma560")


def test_christoffel_matrix_is_consistent_with_nedyns_mdot():
    """C + C^T = Mdot (the skew-symmetry of Mdot - 2C), Mdot from nedyn."""
    robot = nedyn.load("stanford")
    q, qd, _ = random_states(robot.n, 3)
    with ENGINE.load(robot, "native") as instance:
        C = instance.coriolis_matrix(q, qd)
    Mdot = nedyn.inertia_derivative(robot, q, qd)
    assert scaled_error(C + np.swapaxes(C, -1, -2), Mdot) <= ENGINE.budget


def test_every_state_is_computed_once():
    """The harness asks 7 quantities at the same states: M and g once per q, C once per (q, qd)."""
    robot = nedyn.load("puma560")
    s = sample(robot, 4, 0)
    with ENGINE.load(robot, "native") as instance:
        for quantity in ENGINE.quantities:
            instance.answer(quantity, s)
        distinct_q = len({q.tobytes() for q in s.q})
        distinct = len({q.tobytes() + qd.tobytes() for q, qd in zip(s.q, s.qd)})
        assert len(instance._at_q) == distinct_q and len(instance._at_state) == distinct


def test_a_robot_stripped_of_its_motor_inertia_is_stripped_in_native_mode_too():
    robot = nedyn.load("puma560").rigid_body()
    assert_agrees(robot, "native", sample(robot, 2, 0), "puma560 rigid body")


# -- 4: independence --------------------------------------------------------------------------

ALLOWED_IMPORTS = {"__future__", "dataclasses", "tomllib", "typing", "numpy", "nedyn.quantities", "nedyn.dh",
                   "reference.base", "reference.dh_text"}


def _imports(path) -> set:
    imported = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            imported |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            imported.add(f"reference.{module}" if node.level else module)
            if node.module == "nedyn.dh":
                assert {alias.name for alias in node.names} == {"DHTable"}     # the type check only
    return imported


def test_imports_are_only_numpy_tomllib_and_the_interface():
    """The witness and the DH reader it shares with the toolbox's adapter import nothing of
    nedyn's dynamics (nedyn.dh only for the type DHTable)."""
    imported = _imports(SOURCE)
    assert imported <= ALLOWED_IMPORTS, imported - ALLOWED_IMPORTS
    assert "reference.base" in imported and "numpy" in imported
    shared = _imports(SOURCE.parent / "dh_text.py")
    assert shared <= ALLOWED_IMPORTS - {"reference.dh_text"}, shared - ALLOWED_IMPORTS


NE_MODULES = ("newton_euler", "ne_steps", "dynamics", "kinematics", "vec3", "simulation", "factorisation",
              "drives", "jit")


def _forbidden(*args, **kwargs):
    raise AssertionError("the Euler-Lagrange witness called nedyn's Newton-Euler code")


def _answers(robot, mode):
    s = sample(robot, 2, 0)
    with ENGINE.load(robot, mode) as instance:
        return {quantity: instance.answer(quantity, s) for quantity in ENGINE.quantities}, s


@pytest.mark.parametrize("model,mode", [("puma560", "native"), ("stanford", "native"), ("tree", "canonical")])
def test_answers_come_out_with_nedyns_newton_euler_code_disabled(monkeypatch, tmp_path, model, mode):
    if model == "tree":
        from robot_texts import BRANCHY
        path = tmp_path / "branchy.urdf"
        path.write_text(BRANCHY)
        robot = nedyn.load(path)
    else:
        robot = nedyn.load(model)
    expected, s = _answers(robot, mode)
    with monkeypatch.context() as patch:
        import importlib
        for name in NE_MODULES:
            module = importlib.import_module(f"nedyn.{name}")
            for attribute, value in vars(module).items():
                if callable(value) and getattr(value, "__module__", None) == module.__name__:
                    patch.setattr(module, attribute, _forbidden)
        for public in ("ne", "inertia", "gravity", "coriolis", "momentum", "accel", "coriolis_matrix",
                       "inertia_derivative", "kinetic_energy", "body_poses", "link_poses", "potential_energy"):
            patch.setattr(nedyn, public, _forbidden)
        with pytest.raises(AssertionError, match="called nedyn's Newton-Euler"):
            nedyn.newton_euler.ne_alpha(robot, s.q, s.qd, s.qdd)        # the patch bites
        # and every Python function the engine runs, traced: none of nedyn's
        called = set()
        sys.setprofile(lambda frame, event, arg: called.add(frame.f_code.co_filename) if event == "call" else None)
        try:
            answers, _ = _answers(robot, mode)
        finally:
            sys.setprofile(None)
    nedyn_files = {pathlib.Path(f).name for f in called if f.startswith(str(pathlib.Path(nedyn.__file__).parent))}
    # the Robot's own fields and variants (robot.without_friction()), and the input checks of
    # reference.base (nedyn.states.broadcast): nothing else of nedyn runs
    assert nedyn_files <= {"robot.py", "states.py"}, nedyn_files
    for quantity in ENGINE.quantities:
        np.testing.assert_array_equal(answers[quantity], expected[quantity])


def test_native_reads_the_file_canonical_reads_nedyns_robot(tmp_path):
    """Change a link's mass in the file after nedyn has read it: the native answer changes
    (the engine reads the file itself), the canonical one does not (it reads nedyn's Robot)."""
    path = tmp_path / "puma.toml"
    text = pathlib.Path(nedyn.load("puma560").path).read_text()
    path.write_text(text)
    robot = nedyn.load(path)
    q = robot.poses["qn"]
    before = {mode: ENGINE.load(robot, mode).gravity(q) for mode in ("native", "canonical")}
    assert scaled_error(before["native"], nedyn.gravity(robot, q)) <= ENGINE.budget
    assert text.count("mass = 17.4\n") == 1
    path.write_text(text.replace("mass = 17.4\n", "mass = 27.4\n"))         # link 2
    after = {mode: ENGINE.load(robot, mode).gravity(q) for mode in ("native", "canonical")}
    assert scaled_error(after["native"], nedyn.gravity(robot, q)) > 1e-2
    np.testing.assert_array_equal(after["canonical"], before["canonical"])
    assert scaled_error(after["native"], nedyn.gravity(nedyn.load(path), q)) <= ENGINE.budget


def test_native_reads_the_convention_from_the_file(tmp_path):
    """The convention is the file's: the same rows read as the other convention are another robot."""
    text = pathlib.Path(nedyn.load("puma560").path).read_text()
    path = tmp_path / "puma.toml"
    path.write_text(text)
    robot = nedyn.load(path)
    path.write_text(text.replace('convention = "standard"', 'convention = "modified"'))
    with ENGINE.load(robot, "native") as instance:
        q = robot.poses["qn"]
        assert scaled_error(instance.gravity(q), nedyn.gravity(robot, q)) > 1e-2


def test_a_file_with_other_joints_than_nedyns_robot_is_unsupported(tmp_path):
    text = pathlib.Path(nedyn.load("planar2r").path).read_text()
    path = tmp_path / "planar.toml"
    path.write_text(text)
    robot = nedyn.load(path)
    path.write_text(text.split("[[joints]]")[0] + "[[joints]]" + text.split("[[joints]]")[1])
    with pytest.raises(reference.Unsupported, match="reads 1 joints in .*planar.toml, nedyn 2"):
        ENGINE.load(robot, "native")


# -- 5: what it does not do -------------------------------------------------------------------


def test_native_on_a_urdf_robot_is_unsupported_with_the_reason():
    with pytest.raises(reference.Unsupported, match="reads DH tables itself; for a URDF it works from "
                                                    "nedyn's Robot: canonical only"):
        ENGINE.load(nedyn.load("ur5"), "native")


def test_declarations():
    assert reference.engine_class("lagrange") is type(ENGINE)
    assert ENGINE.name == "lagrange" and ENGINE.package is None and ENGINE.requires == ()
    assert ENGINE.version == "nedyn's Euler-Lagrange witness" and ENGINE.import_problem() is None
    assert ENGINE.quantities == DYNAMICS_QUANTITIES and ENGINE.derived == {}
    assert ENGINE.compared_with == "without_friction" and ENGINE.budget_reason
    assert ENGINE.witnesses == {"native": frozenset({reference.base.PARSING, reference.base.DYNAMICS}),
                                "canonical": frozenset({reference.base.DYNAMICS})}


def test_a_dh_file_gone_or_broken_since_nedyn_read_it_is_unsupported_with_the_reason(tmp_path):
    text = pathlib.Path(nedyn.load("planar2r").path).read_text()
    path = tmp_path / "planar.toml"
    path.write_text(text)
    robot = nedyn.load(path)
    path.write_text(text.replace("mass = 5.0\n", ""))
    with pytest.raises(reference.Unsupported, match="cannot read .*planar.toml: KeyError: 'mass'"):
        ENGINE.load(robot, "native")
    path.unlink()
    with pytest.raises(reference.Unsupported, match="cannot read .*planar.toml: FileNotFoundError"):
        ENGINE.load(robot, "native")
    assert ENGINE.load(robot, "canonical").gravity(np.zeros(2)).shape == (2,)
