"""Bad input to the library and its command line: every malformed file refused by
nedyn.load with a ModelError, and by `nedyn info` with exit status 2 and one line;
hypothesis mutating real files. (The harness's own: tests/harness/test_check_bad_input.py.)"""

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lxml import etree

import nedyn
from bad_files import ALL_BAD, VALID_TOML, WRONG_PATHS, assert_refused_in_one_line, wrong_path
from nedyn.cli import main
from robot_texts import BRANCHY



@pytest.mark.parametrize("text,suffix", [c[1:] for c in ALL_BAD], ids=[c[0] for c in ALL_BAD])
def test_bad_file_exits_2_with_one_line(tmp_path, capsys, text, suffix):
    path = tmp_path / f"robot{suffix}"
    path.write_text(text)
    assert_refused_in_one_line("info", path, capsys)


@pytest.mark.parametrize("name,message", WRONG_PATHS)
def test_missing_or_wrong_paths_exit_2(tmp_path, capsys, name, message):
    assert main(["info", str(wrong_path(tmp_path, name))]) == 2
    assert message in capsys.readouterr().err


# -- fuzzing: mutate real files; loading either succeeds with a valid Robot or raises ModelError

URDF_SOURCES = [BRANCHY] + [nedyn.catalogue.catalogue()[name].path.read_text() for name in ("ur5", "double_pendulum")]
CORRUPT = ["", "nan", "inf", "-1", "abc", "1e308", "0 0", "1 2 3 4", "-0", "1e-320", "true", "revolute", "fixed"]
TOML_VALUES = ["nan", "-inf", "-1.0", '"x"', "true", "[1, 2]", "[[1]]", ""]
FUZZ_EXAMPLES = max(300, settings().max_examples)


def valid(robot) -> None:
    import numpy as np
    assert isinstance(robot, nedyn.Robot) and robot.n >= 1
    for field in ("mass", "com", "inertia_com", "R_parent_joint", "p_parent_joint", "axis"):
        assert np.all(np.isfinite(getattr(robot, field))), field


@st.composite
def mutated_urdfs(draw):
    root = etree.fromstring(draw(st.sampled_from(URDF_SOURCES)).encode())
    for _ in range(draw(st.integers(1, 3))):
        elements = [e for e in root.iter() if isinstance(e.tag, str)]   # not comments
        el = draw(st.sampled_from(elements))
        action = draw(st.sampled_from(["delete", "duplicate", "corrupt", "drop attribute", "rename"]))
        if action == "delete" and el is not root:
            el.getparent().remove(el)
        elif action == "duplicate" and el is not root:
            el.getparent().append(etree.fromstring(etree.tostring(el)))
        elif action == "corrupt" and el.attrib:
            key = draw(st.sampled_from(sorted(el.attrib)))
            el.set(key, draw(st.sampled_from(CORRUPT) | st.floats().map(repr)))
        elif action == "drop attribute" and el.attrib:
            del el.attrib[draw(st.sampled_from(sorted(el.attrib)))]
        elif action == "rename":
            el.tag = draw(st.sampled_from(["link", "joint", "inertial", "origin", "bogus"]))
    return etree.tostring(root, encoding="unicode")


@st.composite
def mutated_tomls(draw):
    lines = draw(st.sampled_from([VALID_TOML, nedyn.builtin_models()["puma560"].read_text()])).splitlines()
    for _ in range(draw(st.integers(1, 3))):
        k = draw(st.integers(0, len(lines) - 1))
        action = draw(st.sampled_from(["delete", "duplicate", "corrupt"]))
        if action == "delete":
            del lines[k]
        elif action == "duplicate":
            lines.insert(k, lines[k])
        elif "=" in lines[k]:
            key = lines[k].split("=", 1)[0]
            lines[k] = key + "= " + draw(st.sampled_from(TOML_VALUES))
    return "\n".join(lines) + "\n"


def loads_or_is_refused(folder, text: str, suffix: str) -> None:
    path = folder / f"fuzz{suffix}"
    path.write_text(text)
    try:
        robot = nedyn.load(path)
    except nedyn.ModelError as e:
        assert str(e).startswith(str(path))
        return
    valid(robot)


FUZZ = settings(max_examples=FUZZ_EXAMPLES,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@FUZZ
@given(text=mutated_urdfs())
def test_fuzzed_urdf_loads_or_is_refused(tmp_path, text):
    loads_or_is_refused(tmp_path, text, ".urdf")


@FUZZ
@given(text=mutated_tomls())
def test_fuzzed_dh_file_loads_or_is_refused(tmp_path, text):
    loads_or_is_refused(tmp_path, text, ".toml")
