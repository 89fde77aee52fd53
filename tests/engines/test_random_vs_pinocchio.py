"""Random robots (DH chains and URDF trees) drawn by hypothesis and compared with
Pinocchio's canonical model on every quantity, through the harness's own comparison.
A failure shrinks to a small robot and state and prints the robot as a file."""

from hypothesis import given, note

import nedyn
import reference
from nedyn.quantities import QUANTITIES
from reference.check.compare import UNDEFINED, compare
from reference.check.sampling import sample
from robot_texts import dh_toml
from strategies import dh_tables, seeds
from urdf_trees import to_urdf, trees


def agree_with_pinocchio(robot, seed):
    states = sample(robot, 2, seed)
    with reference.engine("pinocchio").load(robot, "canonical") as instance:
        for quantity in QUANTITIES:
            record = compare(instance, quantity, states, robot.name)
            if record.status == "unsupported":
                # only what the robot does not define: forward dynamics where M(q) is singular (a
                # massless moving body), the Cartesian inertia where fewer than six directions move
                # the end effector
                assert quantity in ("forward_dynamics", "cartesian_inertia") and UNDEFINED in record.evidence, \
                    record.cause
                continue
            assert not record.disagrees, (f"{quantity}: {record.max_rel_err:.2e} at {record.worst_state}, "
                                          f"joint {record.worst_joint}")


def load_noted(folder_factory, text: str, suffix: str):
    """Load a drawn robot from its file text, which hypothesis prints if the test fails."""
    note(f"the robot, as a file nedyn loads (save as robot{suffix}):\n{text}")
    path = folder_factory.mktemp("robot") / f"robot{suffix}"
    path.write_text(text)
    return nedyn.load(path)


@given(table=dh_tables(), seed=seeds)
def test_random_dh_robot_agrees_with_pinocchio_on_every_quantity(tmp_path_factory, table, seed):
    agree_with_pinocchio(load_noted(tmp_path_factory, dh_toml(table), ".toml"), seed)


@given(tree=trees(), seed=seeds)
def test_random_urdf_tree_agrees_with_pinocchio_on_every_quantity(tmp_path_factory, tree, seed):
    agree_with_pinocchio(load_noted(tmp_path_factory, to_urdf(tree), ".urdf"), seed)
