"""nedyn.load: a robot from a built-in model name or from a file path."""

from __future__ import annotations

import dataclasses
import difflib
from pathlib import Path

from .catalogue import catalogue
from .dh import robot_from_dh
from .dh_toml import read_dh_toml
from .errors import ModelError
from .robot import BASE_TYPES, FIXED, Robot


def _read_urdf(path: Path, source: str = "", base: str | None = None) -> Robot:
    # imported here: yourdfpy takes half a second to import, DH users need not pay it
    from .srdf import find_srdf, read_poses
    from .urdf import read_urdf
    from .urdf_tree import robot_from_urdf
    robot = robot_from_urdf(read_urdf(path), source=source, base=base or FIXED)
    srdf = find_srdf(path)
    if srdf is None:
        return robot
    poses, root_poses, lint = read_poses(robot, srdf)
    return dataclasses.replace(robot, poses={**robot.poses, **poses}, root_poses=root_poses,
                               srdf_poses=tuple(poses), lint=robot.lint + tuple(lint))


def _read_dh(path: Path, source: str = "", base: str | None = None) -> Robot:
    """A DH table's robot; with a floating base, its base frame (link 0, massless in a DH
    table) is the free root."""
    return robot_from_dh(read_dh_toml(path)).with_base_type(base or FIXED)


def _read_xacro(path: Path, source: str = "", base: str | None = None, args: dict | None = None,
                package_path=()) -> Robot:
    """A xacro file expanded (``nedyn.xacro``), then read as URDF."""
    from .urdf import read_urdf
    from .urdf_tree import robot_from_urdf
    from .xacro import expand
    expansion, lint = expand(path, args, package_path)
    robot = robot_from_urdf(read_urdf(path, expansion), source=source, base=base or FIXED)
    return dataclasses.replace(robot, lint=tuple(lint) + robot.lint) if lint else robot


def _read_mjcf(path: Path, source: str = "", base: str | None = None) -> Robot:
    from .mjcf import read_mjcf
    return read_mjcf(path, source=source, base=base)


def _read_xml(path: Path, source: str = "", base: str | None = None) -> Robot:
    """An .xml file: MJCF (root <mujoco>) or URDF (root <robot>), by its root element."""
    root = _root_tag(path)
    if root == "mujoco":
        return _read_mjcf(path, source, base)
    if root == "robot":
        return _read_urdf(path, source, base)
    raise ModelError(f"{path}: the root element is <{root}>: neither MJCF (<mujoco>) nor URDF (<robot>)")


def _root_tag(path: Path) -> str:
    """The tag of the file's root element, read without parsing the rest."""
    from lxml import etree
    try:
        for _, element in etree.iterparse(str(path), events=("start",), resolve_entities=False, no_network=True):
            return etree.QName(element).localname
    except etree.XMLSyntaxError as e:
        raise ModelError(f"{path}: invalid XML: {' '.join(str(e).split())}") from None
    raise ModelError(f"{path}: no XML element")


_READERS = {
    ".toml": _read_dh,
    ".urdf": _read_urdf,
    ".xml": _read_xml,
    ".mjcf": _read_mjcf,
    ".xacro": _read_xacro,
}


def builtin_models() -> dict:
    """Built-in DH model names (the files of models/, shipped as nedyn.models) -> path."""
    return {e.name: e.path for e in catalogue().values() if e.origin == "nedyn"}


def load(model: str | Path, base: str | None = None, args: dict | None = None, package_path=()) -> Robot:
    """Load a robot by name or from a file path (``.toml`` DH file, ``.urdf``, ``.xacro``,
    MJCF ``.xml``).

    base: ``"fixed"`` (the root link welded to the world) or ``"floating"`` (the root link
    a free body: q has 7 + n entries, velocities 6 + n; ``nedyn.robot`` has the
    coordinates); None (the default) is what the file says: fixed, but for an MJCF
    with a free joint (``nedyn.mjcf``).

    args and package_path are a xacro file's: the values of its ``<xacro:arg>`` (name ->
    value, xacro's ``name:=value``) and folders to find the packages of its ``$(find PKG)``
    in (``nedyn.xacro``).

    Names are those of ``nedyn models``: the built-in DH models, the URDFs of the
    installed example-robot-data package and the MJCF models of the installed dm_control
    and gymnasium packages (``"puma560"``, ``"ur5"``, ``"talos_reduced"``, ``"cheetah"``).

    Raises ModelError, naming the file, element and value, for anything it cannot load.
    """
    if base is not None and base not in BASE_TYPES:
        raise ValueError(f"base must be one of {', '.join(map(repr, BASE_TYPES))}, got {base!r}")
    text = str(model)
    path = Path(text)
    known = catalogue()
    entry = None
    if text in known and not path.exists():
        entry = known[text]
        path = entry.path
    elif not (path.suffix or "/" in text or "\\" in text):
        close = difflib.get_close_matches(text, known, n=3)
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        raise ModelError(f"unknown model {text!r}{hint}: not a file, and not one of the "
                         f"{len(known)} names 'nedyn models' lists")
    if path.is_dir():
        raise ModelError(f"{path}: is a directory, not a robot file")
    if not path.exists():
        raise ModelError(f"{path}: no such file")
    reader = _READERS.get(path.suffix.lower())
    xacro = {"args": args, "package_path": tuple(package_path)} if reader is _read_xacro else {}
    if reader is not _read_xacro and (args or package_path):
        raise ValueError(f"{path}: args and package_path are for xacro files (.xacro), not {path.suffix!r} files")
    if reader is None:
        raise ModelError(f"{path}: unknown file type {path.suffix!r} (nedyn reads: {', '.join(_READERS)})")
    try:
        if entry is None:
            return reader(path, base=base, **xacro)
        return reader(path, source=f"{entry.origin}: {entry.relative}", base=base, **xacro)
    except OSError as e:
        raise ModelError(f"{path}: cannot read: {e.strerror}") from None
    except ValueError as e:
        if isinstance(e, ModelError):
            raise
        raise ModelError(f"{path}: {e}") from None
