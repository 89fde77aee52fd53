"""The nedyn command line: ``nedyn models``, ``nedyn info MODEL``, ``nedyn eval MODEL QUANTITY``,
``nedyn plot MODEL --quintic Q0 Q1``, and the commands of installed plugins (the harness in
``reference/`` adds ``nedyn check`` and ``nedyn report``: entry points of the group
``nedyn.commands``, each a function that adds its subparser and returns its handler).

Bad input (unknown model, broken file, wrong vector size, a number that is not finite,
an output folder that cannot be written) prints one line on stderr and exits with
status 2; no traceback.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import math
import sys

import numpy as np

from .errors import ModelError
from .frames import TWIST
from .info import format_info, format_models
from .loading import load
from .quantities import EXPRESSED, FRAME_QUANTITIES, FRAMED, QUANTITIES, by_name

PLUGINS = "nedyn.commands"
_STATE_HELP = {"q": "joint positions, rad or m (a floating base: its position x y z and unit quaternion x y z w "
                    "first, nq numbers)",
               "qd": "joint velocities (default 0; a floating base: its twist v w in its frame first, nv numbers)",
               "qdd": "joint accelerations (default 0)", "u": "joint forces, N m or N (default 0)"}


class UsageError(Exception):
    """Bad command-line input: reported in one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """argparse with its errors in one line, like nedyn's own (no usage block); exit status 2.
    Subcommand parsers, the plugins' too, are of this class."""

    def error(self, message):
        self.exit(2, f"nedyn: error: {message} (see '{self.prog} --help')\n")


def add_file_options(parser) -> None:
    """The options of a model file that needs more than its path: a xacro file's arguments
    and package path (``nedyn.load``'s args and package_path). nedyn check uses them too."""
    parser.add_argument("--xacro-arg", metavar="NAME=VALUE", action="append", default=[],
                        help="a xacro file's <xacro:arg> value (xacro's NAME:=VALUE); repeat for more")
    parser.add_argument("--package-path", metavar="DIR", action="append", default=[],
                        help="a folder to find the ROS packages of a xacro file's $(find PKG) in (searched with "
                             "the file's own package and ROS_PACKAGE_PATH), or NAME=DIR: DIR is the package NAME; "
                             "repeat for more")


def _add_base(parser) -> None:
    parser.add_argument("--base", choices=("fixed", "floating"),
                        help="the robot's base (default: as the file says: fixed, but an MJCF's free joint floats)")


def file_options(args) -> dict:
    """nedyn.load's keyword arguments from ``add_file_options``' options (ValueError for a
    --xacro-arg that is not NAME=VALUE)."""
    values = {}
    for text in getattr(args, "xacro_arg", None) or []:
        name, sep, value = text.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--xacro-arg {text!r}: expected NAME=VALUE")
        values[name.strip()] = value
    paths = tuple(getattr(args, "package_path", None) or ())
    return {k: v for k, v in (("args", values), ("package_path", paths)) if v}


def _load(args):
    """The robot of ``nedyn info``, ``eval`` or ``plot``: the file's options, and --base."""
    robot = load(args.model, base=getattr(args, "base", None), **file_options(args))
    if args.command == "plot" and robot.floating:
        raise UsageError(f"{robot.name!r} has a floating base, and plot draws fixed-base motions: give --base fixed")
    return robot


def _parser() -> tuple:
    """The parser, and the handlers of the plugin commands by name."""
    parser = _Parser(
        prog="nedyn", description="Recursive Newton-Euler robot dynamics (De Luca's NE routine).")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    info = sub.add_parser("info", help="print a model's DH table, dynamic parameters and poses")
    info.add_argument("model", metavar="MODEL",
                      help="a name that 'nedyn models' lists, or a path to a .toml, .urdf, .xacro or MJCF .xml file")
    add_file_options(info)
    _add_base(info)
    ev = sub.add_parser("eval", help="evaluate one term of the dynamic model at one state")
    ev.add_argument("model", metavar="MODEL", help="a built-in name or a path")
    add_file_options(ev)
    _add_base(ev)
    ev.add_argument("quantity", metavar="QUANTITY",
                    help="; ".join(f"{q.name} ({q.call}): {q.description}"
                                   for q in [*QUANTITIES.values(), *FRAME_QUANTITIES.values()]))
    ev.add_argument("--pose", metavar="NAME", help="take q from the model's named pose")
    for name, what in _STATE_HELP.items():
        ev.add_argument(f"--{name}", metavar="X", nargs="+", help=f"{what}, n numbers")
    ev.add_argument("--wrench", metavar="X", nargs=6,
                    help="for inverse_dynamics: wrench (fx fy fz mx my mz) the end effector exerts on the "
                         "environment, in the last link frame, N and N m")
    ev.add_argument("--wrench-frame", metavar="FRAME",
                    help="for inverse_dynamics: the frame (a link) the wrench acts at and is expressed in "
                         "(default: the robot's end-effector frame)")
    ev.add_argument("--no-gravity", action="store_true", help="for inverse_dynamics: NE_0, without gravity")
    ev.add_argument("--frame", metavar="FRAME",
                    help="for the frame quantities (jacobian, ...): the frame, a link (default: the end effector)")
    ev.add_argument("--expressed", choices=("world", "frame"),
                    help="for jacobian, jacobian_dot and frame_velocity: world axes (default) or the frame's")
    sub.add_parser("models", help="list every model nedyn loads by name, with its joints and source")
    pl = sub.add_parser("plot", help="the lecture's figures of a rest-to-rest quintic motion (PNG files)")
    pl.add_argument("model", metavar="MODEL", help="a name or a path")
    add_file_options(pl)
    _add_base(pl)
    pl.add_argument("--quintic", metavar=("Q0", "Q1"), nargs=2, required=True,
                    help='start and end positions, comma separated, degrees for revolute joints and '
                         'm for prismatic ones, e.g. --quintic "90,-180" "0,90"')
    pl.add_argument("--T", type=float, default=1.0, help="duration of the motion, s (default 1)")
    pl.add_argument("--out", metavar="DIR", required=True, help="folder for the PNG files")
    pl.add_argument("--samples", type=int, default=201, help="samples over the motion (default 201)")
    plugins = {}
    for entry in sorted(importlib.metadata.entry_points(group=PLUGINS), key=lambda e: e.name):
        plugins[entry.name] = entry.load()(sub)
    return parser, plugins


def _numbers(values, n: int, option: str) -> np.ndarray:
    """Parse '--q 0 0.5 ...' or '--q 0,0.5,...' into n finite floats."""
    text = " ".join(values).replace(",", " ").split()
    try:
        x = np.array([float(v) for v in text])
    except ValueError as e:
        raise UsageError(f"--{option}: {e}") from None
    if x.shape != (n,):
        raise UsageError(f"--{option}: expected {n} numbers, got {len(text)}")
    for word, value in zip(text, x):
        if not math.isfinite(value):        # nan, inf, and 1e400 (which overflows to inf)
            raise UsageError(f"--{option}: {word!r} is not a finite number")
    return x


def _state(robot, quantity, args) -> dict:
    """The state arrays the quantity takes, from --pose/--q and the other options (default 0):
    q of nq numbers, the others of nv (a floating base's coordinates first)."""
    nq, nv = robot.nq, robot.nv
    given = [name for name in ("qd", "qdd", "u") if getattr(args, name) is not None]
    extra = [name for name in given if name not in quantity.inputs]
    if extra:
        raise UsageError(f"--{extra[0]} does not apply to {quantity.name} (it takes {', '.join(quantity.inputs)})")
    if args.pose is not None and args.q is not None:
        raise UsageError("give either --pose or --q, not both")
    if args.pose is not None:
        if args.pose not in robot.poses:
            raise UsageError(f"model {robot.name!r} has no pose {args.pose!r} "
                             f"(poses: {', '.join(robot.poses) or 'none'})")
        q = np.array(robot.poses[args.pose])
        if robot.floating:          # the root's pose in the pose, else at the origin, unrotated
            q = np.concatenate([robot.root_poses.get(args.pose, (0, 0, 0, 0, 0, 0, 1)), q])
    elif args.q is not None:
        q = _numbers(args.q, nq, "q")
    else:
        raise UsageError("give the joint positions with --pose NAME or --q ...")
    state = {"q": q}
    for name in quantity.inputs[1:]:
        values = getattr(args, name)
        state[name] = _numbers(values, nv, name) if values else np.zeros(nv)
    return state


def _evaluate(robot, args) -> tuple:
    """(quantity, value) of ``nedyn eval``."""
    try:
        quantity = by_name(args.quantity)
    except ValueError as e:
        raise UsageError(str(e)) from None
    state = _state(robot, quantity, args)
    if quantity.name != "inverse_dynamics" and (args.wrench or args.no_gravity or args.wrench_frame):
        raise UsageError("--wrench, --wrench-frame and --no-gravity apply to the quantity 'inverse_dynamics' only")
    if args.wrench_frame and not args.wrench:
        raise UsageError("--wrench-frame needs --wrench")
    framed = quantity.name in FRAMED
    if (args.frame or args.expressed) and not framed:
        raise UsageError(f"--frame and --expressed apply to the frame quantities ({', '.join(sorted(FRAMED))})")
    if args.expressed and quantity.name not in EXPRESSED:
        raise UsageError(f"--expressed applies to {', '.join(sorted(EXPRESSED))} only")
    if framed:
        options = {"frame": args.frame} | ({"expressed": args.expressed} if args.expressed else {})
        try:
            return quantity, quantity.function(robot, *state.values(), **options)
        except ValueError as e:           # an unknown frame names the robot's frames; a singular J
            raise UsageError(str(e)) from None
    if quantity.name == "inverse_dynamics":
        wrench = _numbers(args.wrench, 6, "wrench") if args.wrench else None
        return quantity, quantity.function(robot, *state.values(), gravity=not args.no_gravity, wrench=wrench,
                                           wrench_frame=args.wrench_frame)
    return quantity, quantity.evaluate(robot, **state)


def _plot(robot, args) -> list:
    from .plot import quintic_figures

    revolute = np.array([kind != "prismatic" for kind in robot.joint_types])
    to_si = np.where(revolute, np.pi / 180.0, 1.0)
    q0, q1 = (_numbers([text], robot.n, "quintic") * to_si for text in args.quintic)
    if not (args.T > 0 and math.isfinite(args.T)) or args.samples < 2:
        raise UsageError("--T must be positive and finite, and --samples at least 2")
    return quintic_figures(robot, q0, q1, args.T, args.out, args.samples)


def _writable_out(out: str) -> None:
    """Refuse an --out folder the figures cannot be written into, before any work."""
    from .plot import writable_folder

    try:
        writable_folder(out)
    except ValueError as e:
        raise UsageError(f"--out {e}") from None


def _print_result(robot, quantity, value: np.ndarray) -> None:
    print(f"{robot.name}: {quantity.description}")
    rows, columns = robot.dof_names, robot.dof_names
    if quantity.name in FRAMED:
        rows = ("x", "y", "z", "") if quantity.name == "frame_pose" else TWIST
        columns = {"frame_pose": ("", "", "", "p"), "cartesian_inertia": TWIST}.get(quantity.name, robot.dof_names)
    width = max(len(s) for s in rows)
    if value.ndim == 2:
        print(" " * width + "".join(f"{s:>14}" for s in columns))
    for name, row in zip(rows, value if value.ndim == 2 else value[:, None]):
        print(f"{name:<{width}}" + "".join(f"{x:14.7g}" for x in row))


def main(argv=None) -> int:
    """Run the command line; returns the exit status."""
    parser, plugins = _parser()
    args = parser.parse_args(argv)
    if args.command == "models":
        print(format_models())
        return 0
    if args.command in plugins:
        return plugins[args.command](args, list(sys.argv[1:] if argv is None else argv))
    try:
        if args.command == "plot":
            _writable_out(args.out)
        robot = _load(args)
        if args.command == "info":
            print(format_info(robot))
        elif args.command == "plot":
            for path in _plot(robot, args):
                print(path)
        else:
            _print_result(robot, *_evaluate(robot, args))
    except (ModelError, UsageError, ValueError) as e:
        print(f"nedyn: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:             # nedyn ... | head
        sys.stderr.close()
        return 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
