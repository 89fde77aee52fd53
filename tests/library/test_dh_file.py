"""The DH file format: every built-in model loads; every malformed file is refused
with a ModelError naming the file, the joint and the key."""

import math

import numpy as np
import pytest

import nedyn

from bad_files import BAD_FILES, VALID_TOML as VALID


def write(tmp_path, text, name="robot.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("model", sorted(nedyn.builtin_models()))
def test_builtin_model_loads(model):
    robot = nedyn.load(model)
    assert robot.name == model
    assert robot.source
    for pose in robot.poses.values():
        assert np.all(np.isfinite(nedyn.ne(robot, pose, np.zeros(robot.n), np.zeros(robot.n))))


def test_valid_file_loads_every_key(tmp_path):
    robot = nedyn.load(write(tmp_path, VALID))
    assert robot.joint_names == ("shoulder", "slide")
    assert robot.joint_types == ("revolute", "prismatic")
    assert robot.gear_ratio.tolist() == [50.0, 1.0]
    assert robot.coulomb.tolist() == [[0.1, -0.1], [0.0, 0.0]]
    assert robot.limits[0].tolist() == [-3.0, 3.0] and math.isinf(robot.limits[1, 1])
    assert robot.poses["home"].tolist() == [0.0, 0.1]
    assert robot.description.joints[0].d == 0.1




@pytest.mark.parametrize("text,fragments", [c[1:] for c in BAD_FILES], ids=[c[0] for c in BAD_FILES])
def test_bad_file_is_refused_with_file_joint_and_key(tmp_path, text, fragments):
    path = write(tmp_path, text)
    with pytest.raises(nedyn.ModelError) as info:
        nedyn.load(path)
    message = str(info.value)
    assert message.startswith(str(path))
    for fragment in fragments:
        assert fragment in message, (fragment, message)


def test_missing_file(tmp_path):
    with pytest.raises(nedyn.ModelError, match="no such file"):
        nedyn.load(tmp_path / "absent.toml")


def test_directory_instead_of_file(tmp_path):
    (tmp_path / "dir.toml").mkdir()
    with pytest.raises(nedyn.ModelError, match="is a directory"):
        nedyn.load(tmp_path / "dir.toml")


def test_unknown_suffix(tmp_path):
    with pytest.raises(nedyn.ModelError, match="unknown file type '.yaml'"):
        nedyn.load(write(tmp_path, "x: 1", "robot.yaml"))


def test_unknown_model_name_lists_the_known_ones():
    with pytest.raises(nedyn.ModelError, match="unknown model 'puma561'.*puma560"):
        nedyn.load("puma561")


def test_binary_file(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(nedyn.ModelError, match=str(path)):
        nedyn.load(path)
