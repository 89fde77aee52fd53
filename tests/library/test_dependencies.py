"""Dependencies point down: the library imports nothing of the harness (reference/), and
needs none of the engines; the harness reaches nedyn's command line as a plugin."""

import ast
import importlib.metadata
import pathlib
import subprocess
import sys

import nedyn

LIBRARY = pathlib.Path(nedyn.__file__).parent


def imported_modules(path: pathlib.Path) -> set:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
    return names


def test_no_library_module_imports_the_harness_or_an_engine():
    """Nor MuJoCo, but in the MJCF reader: MuJoCo's compiler is how nedyn reads MJCF (the mjcf
    extra), imported when an MJCF file is read (test_the_library_runs_without_the_harness_loaded)."""
    forbidden = {"reference", "pinocchio", "mujoco", "pybullet", "roboticstoolbox"}
    for path in sorted(LIBRARY.glob("*.py")):
        allowed = {"mujoco"} if path.name == "mjcf.py" else set()
        found = {name.split(".")[0] for name in imported_modules(path)} & forbidden - allowed
        assert not found, f"{path.name} imports {sorted(found)}"


def test_the_library_runs_without_the_harness_loaded():
    code = ("import sys, numpy as np, nedyn; r = nedyn.load('puma560'); nedyn.ne(r, np.zeros(6), np.zeros(6), "
            "np.zeros(6)); nedyn.inertia(r, np.zeros(6)); nedyn.load('ur5'); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('reference', 'pinocchio', 'mujoco')))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == "[]"


def test_check_report_and_merge_are_plugins_of_the_command_line():
    entries = {e.name: e.value for e in importlib.metadata.entry_points(group="nedyn.commands")}
    assert entries == {"check": "reference.check.cli:check_command", "report": "reference.check.cli:report_command",
                       "merge": "reference.check.cli:merge_command"}


def test_without_mujoco_or_xacro_the_formats_say_what_to_install(tmp_path):
    """The core needs numpy and yourdfpy only: MJCF and xacro files name their extras when
    MuJoCo or xacro is not installed, and DH and URDF files load without them."""
    xacro_file = tmp_path / "arm.urdf.xacro"
    xacro_file.write_text("<robot name='arm'/>")
    code = ("import sys; sys.modules['mujoco'] = None; sys.modules['xacro'] = None\n"
            "import nedyn\n"
            "nedyn.load('puma560'); nedyn.load('ur5')\n"
            "for model in ('cartpole', sys.argv[1]):\n"
            "    try:\n"
            "        nedyn.load(model)\n"
            "    except nedyn.ModelError as e:\n"
            "        print(e)\n")
    run = subprocess.run([sys.executable, "-c", code, str(xacro_file)], capture_output=True, text=True, check=True)
    assert run.stdout.splitlines() == [
        "reading MJCF needs MuJoCo's compiler: pip install 'nedyn[mjcf]' (the mujoco package)",
        "expanding xacro needs ROS's xacro: pip install 'nedyn[xacro]' (the xacro package)"]
