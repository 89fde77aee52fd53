"""Expansion of xacro files into URDF (``pip install nedyn[xacro]``).

The expansion is ROS's own xacro (the ``xacro`` package on PyPI, the ros/xacro code):
macros, properties, ``<xacro:include>`` (relative to the including file, as ROS does),
``<xacro:arg>`` with the values given (``args``, as ``name:=value`` on xacro's command
line), ``<xacro:if>``, ``${...}`` expressions and ``$(find PKG)``. xacrodoc, the other
registry library, was not chosen: version 2.0.1 expands a file from its text, so a
relative ``<xacro:include>`` is looked for in the working directory instead of beside
the including file (its ``from_file`` fails on rtbdata's xarm6.xacro).

``$(find PKG)`` is the folder of the package PKG, found the way ROS finds it: a
``package.xml`` naming PKG in the xacro file's folder or one above it (its own
package), then in the folders of ``package_path`` and of ``ROS_PACKAGE_PATH`` (ROS 1,
searched recursively), then ``<prefix>/share/PKG`` of ``AMENT_PREFIX_PATH`` (ROS 2).
A ``package_path`` entry ``NAME=DIR`` says that DIR is the package NAME, for package
folders shipped without their package.xml (robotics-toolbox-python's rtbdata).

An argument given that the file never declares nor reads is refused (xacro itself
ignores it, so a misspelt name would silently take the default). Errors are ModelError
in one line naming the xacro file being expanded (an included
one, when the error is there) and, where it can be found, the line: an XML syntax
error's own, or the first line of that file holding what the error names (the missing
include, the undefined property or argument, the package). xacro's warnings go to the
robot's lint.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import os
import re
from pathlib import Path
from xml.dom import minidom
from xml.parsers.expat import ExpatError

from .errors import ModelError

#: how deep a search-path folder is searched for package.xml files
SEARCH_DEPTH = 6


def _xacro():
    try:
        import xacro
        from xacro import substitution_args
    except ImportError:
        raise ModelError("expanding xacro needs ROS's xacro: pip install 'nedyn[xacro]' (the xacro package)") from None
    return xacro, substitution_args


def _package_name(package_xml: Path) -> str | None:
    try:
        names = minidom.parse(str(package_xml)).getElementsByTagName("name")
    except (ExpatError, OSError):
        return None
    return names[0].firstChild.data.strip() if names and names[0].firstChild else None


class PackageFinder:
    """ROS packages by name (the module docstring says where it looks)."""

    def __init__(self, xacro_file: Path, package_path=()):
        self.start = xacro_file.resolve().parent
        #: NAME=DIR entries: the package NAME is DIR (a package folder without a package.xml)
        self.named = dict(str(p).split("=", 1) for p in package_path if "=" in str(p))
        self.roots = [Path(p) for p in package_path if "=" not in str(p)]
        self.roots += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
        self.prefixes = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
        self.searched: list = []

    def find(self, name: str) -> str:
        if name in self.named:
            return str(Path(self.named[name]).resolve())
        for folder in [self.start, *self.start.parents]:
            if (folder / "package.xml").is_file() and _package_name(folder / "package.xml") == name:
                return str(folder)
        for root in self.roots:
            found = self._crawl(root, name, SEARCH_DEPTH)
            if found:
                return str(found)
        for prefix in self.prefixes:
            if (prefix / "share" / name / "package.xml").is_file():
                return str(prefix / "share" / name)
        where = ["the xacro file's folder and those above it"] + [str(r) for r in self.roots] + \
            [f"{p}/share" for p in self.prefixes]
        raise PackageNotFound(f"package {name!r} not found (a package.xml naming it, searched in: "
                              f"{'; '.join(where)}); give its folder's parent with package_path or --package-path")

    def _crawl(self, root: Path, name: str, depth: int) -> Path | None:
        if not root.is_dir() or depth < 0:
            return None
        if (root / "package.xml").is_file() and _package_name(root / "package.xml") == name:
            return root
        try:
            children = sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))
        except OSError:
            return None
        return next((found for child in children if (found := self._crawl(child, name, depth - 1))), None)


@dataclasses.dataclass(frozen=True)
class Expansion:
    """A xacro file expanded: the arguments and package path it was expanded with, and the
    URDF text (what engines that read URDF files are given)."""

    path: str
    args: dict
    package_path: tuple
    urdf: str


class PackageNotFound(Exception):
    """$(find PKG) of a package the finder does not find."""


@contextlib.contextmanager
def _finding(substitution_args, finder: PackageFinder):
    """xacro's $(find) and ${find()} answered by finder, for the duration of one expansion."""
    saved = substitution_args._eval_find, substitution_args._eval_dict.get("find")
    substitution_args._eval_find = finder.find
    substitution_args._eval_dict["find"] = finder.find
    try:
        yield
    finally:
        substitution_args._eval_find = saved[0]
        substitution_args._eval_dict["find"] = saved[1]


class _Arguments(dict):
    """xacro's argument table, which remembers the names the file asks about (``<xacro:arg>``
    checks its name is in the table before it sets the default, $(arg) reads it)."""

    def __init__(self, given: dict):
        super().__init__(given)
        self.asked: set = set()

    def __contains__(self, name):
        self.asked.add(name)
        return super().__contains__(name)

    def __getitem__(self, name):
        self.asked.add(name)
        return super().__getitem__(name)


def expand(path, args: dict | None = None, package_path=()) -> tuple:
    """(Expansion, lint) of a xacro file expanded with the arguments args (name -> value).
    Raises ModelError naming the file and line (the module docstring)."""
    xacro, substitution_args = _xacro()
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: no such file")
    finder = PackageFinder(path, package_path)
    told = io.StringIO()
    given = _Arguments({str(k): str(v) for k, v in (args or {}).items()})
    try:
        with _finding(substitution_args, finder), contextlib.redirect_stderr(told):
            doc = xacro.process_file(str(path), mappings=given)
    except ExpatError as e:
        raise ModelError(f"{_current(xacro, path)}: line {e.lineno}: invalid XML: {e}") from None
    except Exception as e:       # xacro raises XacroException, NameError, ArgException, ...
        raise ModelError(_located(xacro, path, e)) from None
    finally:                     # xacro keeps its file stack in a global: leave none for its next user
        xacro.filestack, xacro.macrostack = None, None
    unknown = sorted(set(args or {}) - given.asked)
    if unknown:                         # xacro itself ignores them: a misspelt name would go unnoticed
        declared = sorted(given.asked)
        raise ModelError(f"{path}: xacro argument{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))} "
                         f"given, and the file declares no such <xacro:arg> (its arguments: "
                         f"{', '.join(declared) or 'none'})")
    lint = [f"xacro: {line.strip()}" for line in told.getvalue().splitlines()
            if line.strip() and not line.startswith(("when processing", "included from", "in file"))]
    expansion = Expansion(str(path), {str(k): str(v) for k, v in (args or {}).items()},
                          tuple(str(p) for p in package_path), doc.toprettyxml(indent="  "))
    return expansion, lint


def _current(xacro, path: Path) -> str:
    """The file xacro was expanding when it stopped (an included one, or path)."""
    stack = [f for f in (xacro.filestack or []) if f]
    return stack[-1] if stack else str(path)


def _located(xacro, path: Path, error: Exception) -> str:
    """The one-line message of an expansion error: the file, the line, what is wrong."""
    inner = getattr(error, "exc", None)         # xacro wraps what it caught: XacroException(exc=...)
    if isinstance(inner, PackageNotFound):
        error = inner
    message = " ".join(str(error).split()) or type(error).__name__
    argument = re.search(r"Undefined substitution argument (\S+)", message)
    if argument:
        message = (f"undefined argument {argument.group(1)!r} (give it: args={{{argument.group(1)!r}: ...}} or "
                   f"--xacro-arg {argument.group(1)}=VALUE)")
    missing = re.match(r"No such file or directory: (\S+)", message)
    if missing:
        message = f"no such file to include: {missing.group(1)}" + (
            " (xacro resolves $(find PKG) in an include, not package://)" if "package://" in missing.group(1) else "")
    current = _current(xacro, path)
    line = _line_of(current, message)
    return f"{current}: {f'line {line}: ' if line else ''}xacro: {message}"


def _line_of(file: str, message: str) -> int | None:
    """The first line of the file holding what the message names, or None."""
    try:
        lines = Path(file).read_text(errors="replace").splitlines()
    except OSError:
        return None
    patterns = ((r"no such file to include: (\S+)", lambda m: [os.path.basename(m.group(1)), "include"]),
                (r"name '([^']+)' is not defined", lambda m: [m.group(1)]),
                (r"undefined argument '([^']+)'", lambda m: [f"arg {m.group(1)}"]),
                (r"package '([^']+)' not found", lambda m: [m.group(1)]))
    for pattern, wanted in patterns:
        found = re.search(pattern, message)
        if found:
            return next((k for k, text in enumerate(lines, 1) if all(w in text for w in wanted(found))), None)
    return None
