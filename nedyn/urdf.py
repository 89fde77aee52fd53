"""Reader of URDF files into a plain description, with yourdfpy doing the parsing.

XML is parsed strictly (yourdfpy alone would silently "recover" a broken file), then
each <link> and <joint> element is handed to yourdfpy's element parsers, so that
every problem can be reported with the file, the element and its line. Only the
dynamics-relevant parts are read: links' <inertial>, and joints. Visual and
collision geometry is never parsed and no mesh file is ever opened.

Every number is checked here (count, and finite), and so are the attributes that
the URDF specification requires and yourdfpy would silently default (the six
<inertia> entries, <mass value>): the builder gets only well-formed numbers.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from lxml import etree
from yourdfpy import Link
from yourdfpy import URDF as _YourdfpyURDF

from .errors import ModelError, element, where

INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


@dataclasses.dataclass(frozen=True)
class URDFDescription:
    """A URDF robot as read: yourdfpy Link and Joint records in file order.

    lines maps ("link" | "joint", name) to the element's line in the file.
    """

    path: str
    name: str
    links: tuple
    joints: tuple
    lines: dict

    def where(self, kind: str, name: str) -> str:
        """'file: joint 'x' (line N)', the prefix of error messages."""
        return where(self.path, element(kind, name), self.lines.get((kind, name)))


def _where(path: str, el, kind: str) -> str:
    return where(path, element(kind, el.get("name")), el.sourceline)


def _check_numbers(where: str, el, attr: str, count: int, required: bool = False) -> None:
    """An attribute that must hold `count` numbers (parsed later by yourdfpy)."""
    text = el.get(attr)
    if text is None:
        if required:
            raise ModelError(f"{where}: <{el.tag}> has no '{attr}' attribute")
        return
    parts = text.split()
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ModelError(f"{where}: <{el.tag} {attr}={text!r}>: not {count} numbers") from None
    if len(parts) != count:
        raise ModelError(f"{where}: <{el.tag} {attr}={text!r}>: expected {count} numbers, got {len(parts)}")
    if not all(math.isfinite(v) for v in values):
        raise ModelError(f"{where}: <{el.tag} {attr}={text!r}>: numbers must be finite")


def _check_origin(where: str, el) -> None:
    origin = el.find("origin")
    if origin is not None:
        _check_numbers(where, origin, "xyz", 3)
        _check_numbers(where, origin, "rpy", 3)


def _read_link(path: str, el) -> Link:
    where = _where(path, el, "link")
    inertial = el.find("inertial")
    if inertial is not None:
        mass, inertia = inertial.find("mass"), inertial.find("inertia")
        if mass is None or inertia is None:
            raise ModelError(f"{where}: <inertial> needs both <mass> and <inertia>")
        _check_numbers(where, mass, "value", 1, required=True)
        for key in INERTIA_KEYS:
            _check_numbers(where, inertia, key, 1, required=True)
        _check_origin(where, inertial)
    return Link(name=el.get("name"), inertial=_YourdfpyURDF._parse_inertial(inertial))


def _read_joint(path: str, el):
    where = _where(path, el, "joint")
    if el.get("type") is None:
        raise ModelError(f"{where}: <joint> has no 'type' attribute")
    for tag in ("parent", "child"):
        sub = el.find(tag)
        if sub is None or sub.get("link") is None:
            raise ModelError(f"{where}: missing <{tag} link=\"...\"/>")
    _check_origin(where, el)
    axis = el.find("axis")
    if axis is not None:
        _check_numbers(where, axis, "xyz", 3)
    for tag, attrs in (("limit", ("lower", "upper", "effort", "velocity")),
                       ("dynamics", ("damping", "friction")), ("mimic", ("multiplier", "offset"))):
        sub = el.find(tag)
        for attr in attrs if sub is not None else ():
            _check_numbers(where, sub, attr, 1)
    mimic = el.find("mimic")
    if mimic is not None and mimic.get("joint") is None:
        raise ModelError(f"{where}: <mimic> has no 'joint' attribute")
    return _YourdfpyURDF._parse_joint(el)


def read_urdf(path: str | Path) -> URDFDescription:
    """Read a URDF file. Raises ModelError naming the file, the element and its line."""
    path = str(path)
    try:
        root = etree.parse(path, etree.XMLParser(resolve_entities=False, no_network=True)).getroot()
    except etree.XMLSyntaxError as e:
        raise ModelError(f"{path}: invalid XML: {e}") from None
    if root.tag != "robot":
        raise ModelError(f"{path}: the root element is <{root.tag}>, expected <robot>")
    if root.get("name") is None:
        raise ModelError(f"{path}: <robot> (line {root.sourceline}) has no 'name' attribute")
    lines, links, joints = {}, [], []
    for kind, reader, out in (("link", _read_link, links), ("joint", _read_joint, joints)):
        for el in root.findall(kind):
            if el.get("name") is None:
                raise ModelError(f"{path}: <{kind}> at line {el.sourceline} has no 'name' attribute")
            if (kind, el.get("name")) in lines:
                raise ModelError(f"{_where(path, el, kind)}: duplicated {kind} name (first at line "
                                 f"{lines[(kind, el.get('name'))]})")
            lines[(kind, el.get("name"))] = el.sourceline
            out.append(reader(path, el))
    return URDFDescription(path=path, name=root.get("name"), links=tuple(links),
                           joints=tuple(joints), lines=lines)
