"""The command line: nedyn info, nedyn eval, exit codes, python -m nedyn."""

import subprocess
import sys

import numpy as np
import pytest

import nedyn
from nedyn.cli import main


@pytest.mark.parametrize("model", sorted(nedyn.builtin_models()))
def test_info_prints_table_parameters_and_poses(model, capsys):
    assert main(["info", model]) == 0
    out = capsys.readouterr().out
    robot = nedyn.load(model)
    assert out.startswith(f"{model}: {robot.n} joints")
    assert "DH table" in out and "Dynamic parameters" in out and "Poses" in out
    for pose in robot.poses:
        assert f"  {pose} " in out


def test_eval_puma560_gravity_at_qn(capsys):
    assert main(["eval", "puma560", "gravity", "--pose", "qn"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "puma560: gravity term g(q)"
    values = {line.split()[0]: float(line.split()[1]) for line in lines[1:]}
    assert values["q2"] == pytest.approx(31.63988, abs=5e-6)
    assert values["q3"] == pytest.approx(6.035138, abs=5e-7)


def test_eval_ne_with_explicit_state_equals_the_library(capsys):
    q, qd, qdd = "0 0.5 1 0 0.3 0", "0.1,0.2,0.3,0.4,0.5,0.6", "1 1 1 1 1 1"
    assert main(["eval", "puma560", "ne", "--q", *q.split(), "--qd", qd, "--qdd", *qdd.split()]) == 0
    printed = [float(line.split()[1]) for line in capsys.readouterr().out.splitlines()[1:]]
    robot = nedyn.load("puma560")
    expected = nedyn.ne(robot, [float(x) for x in q.split()], [float(x) for x in qd.split(",")],
                        np.ones(6))
    assert printed == pytest.approx(expected, rel=1e-6)   # printed with 7 significant digits


def test_eval_inertia_prints_the_matrix(capsys):
    assert main(["eval", "planar2r", "inertia", "--q", "0", "0"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1].split() == ["q1", "q2"]
    # the 2R closed form at q = 0: d11 = I1 + m1 d1^2 + I2 + m2 (l1 + d2)^2, d12 = I2 + m2 (d2^2 + l1 d2)
    d11, d12 = 10 / 12 + 10 * 0.25 + 5 / 12 + 5 * 1.5**2, 5 / 12 + 5 * (0.25 + 0.5)
    assert [float(x) for x in out[2].split()[1:]] == pytest.approx([d11, d12], rel=1e-6)


@pytest.mark.parametrize("argv,message", [
    (["eval", "puma560", "gravity", "--q", "1", "2"], "--q: expected 6 numbers, got 2"),
    (["eval", "puma560", "gravity", "--pose", "qx"], "has no pose 'qx' (poses: qz, qr, qs, qn)"),
    (["eval", "puma560", "gravity"], "--pose NAME or --q"),
    (["eval", "puma560", "gravity", "--pose", "qn", "--no-gravity"], "apply to the quantity 'inverse_dynamics' only"),
    (["eval", "puma560", "ne", "--q", "a", "0", "0", "0", "0", "0"], "--q: could not convert"),
    (["eval", "planar2r", "_christoffel", "--q", "0", "0"], "unknown quantity '_christoffel'"),
    (["info", "nonexistent"], "unknown model 'nonexistent'"),
    (["info", "/no/such/robot.toml"], "/no/such/robot.toml: no such file"),
])
def test_bad_input_exits_2_with_one_line(argv, message, capsys):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and message in captured.err
    assert captured.err.startswith("nedyn: error: ")


def test_python_dash_m_is_the_same_program():
    run = subprocess.run([sys.executable, "-m", "nedyn", "eval", "puma560", "gravity", "--pose", "qn"],
                         capture_output=True, text=True, check=True)
    assert run.stdout.splitlines()[2].split() == ["q2", "31.63988"]
    bad = subprocess.run([sys.executable, "-m", "nedyn", "info", "broken.toml"], capture_output=True, text=True)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


@pytest.mark.parametrize("quantity", ["inverse_dynamics", "ne", "mass_matrix", "inertia", "forward_dynamics",
                                      "accel", "coriolis_matrix", "coriolis", "momentum", "gravity"])
def test_eval_takes_every_quantity_by_its_name_or_its_function(quantity, capsys):
    """The CLI reads the quantity table: every quantity, by its one name or by nedyn's function name."""
    from nedyn.quantities import by_name

    q = by_name(quantity)
    options = {"qd": ["--qd", "0.1", "0.2"], "qdd": ["--qdd", "1", "2"], "u": ["--u", "3", "4"]}
    argv = ["eval", "planar2r", quantity, "--q", "0.3", "0.4"] + [x for k in q.inputs[1:] for x in options[k]]
    assert main(argv) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"planar2r: {q.description}"
    robot = nedyn.load("planar2r")
    state = {"q": [0.3, 0.4], "qd": [0.1, 0.2], "qdd": [1.0, 2.0], "u": [3.0, 4.0]}
    expected = np.atleast_2d(q.evaluate(robot, **{k: np.array(v) for k, v in state.items()}))
    rows = out[2:] if q.matrix else out[1:]
    printed = np.array([[float(x) for x in line.split()[1:]] for line in rows])
    assert printed.reshape(expected.shape) == pytest.approx(expected, rel=1e-6, abs=1e-12)


def test_eval_refuses_an_input_the_quantity_does_not_take(capsys):
    assert main(["eval", "planar2r", "gravity", "--q", "0", "0", "--qdd", "1", "1"]) == 2
    assert "--qdd does not apply to gravity (it takes q)" in capsys.readouterr().err
