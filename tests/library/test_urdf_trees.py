"""Random kinematic trees written as URDF: the physics identities, and Pinocchio reading
the same text."""

import numpy as np
import pytest
from hypothesis import given

import findings
import physics_identities as identities
import nedyn
import pinocchio_reference
from strategies import random_states, seeds
from tolerances import ROUNDING, scaled_error
from urdf_trees import to_urdf, tree_model, trees


def load_tree(tmp_path_factory, tree):
    path = tmp_path_factory.mktemp("tree") / "tree.urdf"
    path.write_text(to_urdf(tree))
    return nedyn.load(path)


@pytest.mark.parametrize("check", identities.CHECKS)
@given(tree=trees(), seed=seeds)
def test_identity_on_random_urdf_trees(tmp_path_factory, check, tree, seed):
    robot = load_tree(tmp_path_factory, tree)
    model = tree_model(tree, robot.joint_names)
    q, qd, qdd = random_states(robot.n, seed, batch=3)
    kwargs = {}
    if check == "wrench_adds_jacobian_transpose_times_wrench":
        kwargs = {"frame_index": int(robot.ee_frame.removeprefix("link")), "frame": robot.ee_frame}
    identities.CHECKS[check](robot, model, q, qd, qdd, **kwargs)


@given(tree=trees(), seed=seeds)
def test_random_urdf_tree_agrees_with_pinocchio(tmp_path_factory, tree, seed):
    robot = load_tree(tmp_path_factory, tree).rigid_body()
    model = pinocchio_reference.load_text(to_urdf(tree))
    for q, qd, qdd in zip(*random_states(robot.n, seed, batch=3)):
        u, M, g = pinocchio_reference.terms(model, robot, q, qd, qdd)
        for key, ours, theirs in (("u", nedyn.ne(robot, q, qd, qdd), u), ("M", nedyn.inertia(robot, q), M),
                                  ("g", nedyn.gravity(robot, q), g)):
            error = scaled_error(ours, theirs)
            findings.record_worst("nedyn vs Pinocchio on random trees", key, error, f"n={robot.n}")
            assert error < ROUNDING, key


@given(tree=trees())
def test_random_urdf_tree_joint_order_is_depth_first_in_declaration_order(tmp_path_factory, tree):
    robot = load_tree(tmp_path_factory, tree)
    declared = [tree.joints[k] for k in tree.joint_order]
    expected = []

    def visit(link):
        for j in declared:
            if j.parent == link:
                if j.type != "fixed":
                    expected.append(j.name)
                visit(j.child)

    visit(0)
    assert list(robot.joint_names) == expected
    assert all(p < i for i, p in enumerate(robot.parent))


@given(tree=trees())
def test_random_urdf_tree_friction_comes_from_dynamics(tmp_path_factory, tree):
    robot = load_tree(tmp_path_factory, tree)
    by_name = {j.name: j for j in tree.joints}
    assert robot.viscous.tolist() == [by_name[n].damping for n in robot.joint_names]
    assert robot.coulomb[:, 0].tolist() == [by_name[n].friction for n in robot.joint_names]
    assert np.all(robot.gear_ratio == 1)
