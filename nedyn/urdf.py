"""Reader of URDF files into a plain description, with yourdfpy doing the parsing.

XML is parsed strictly (yourdfpy alone would silently "recover" a broken file), then
each <link> and <joint> element is handed to yourdfpy's element parsers, so that
every problem can be reported with the file, the element and its line. Only the
dynamics-relevant parts are read: links' <inertial>, and joints. Visual and
collision geometry is never parsed and no mesh file is ever opened.

Every number is checked here (count, and finite), and so are the attributes that
the URDF specification requires and yourdfpy would silently default (the six
<inertia> entries, <mass value>): the builder gets only well-formed numbers.

- Unexpanded xacro (an element or attribute of the xacro namespace or prefix, ``${...}``
  or ``$(...)`` in an attribute value) is refused, naming the first such construct: it
  would otherwise read as a robot with its macros missing and its names unexpanded.
  The declaration ``xmlns:xacro`` alone is not refused: xacro's own output keeps it.
- Empty link and joint names are refused: frames and joints are looked up by name.
- Linted, naming the link or joint ("ignored", "only the first is used"): elements or
  attributes inside <link> and <joint> that URDF does not define (a misspelt <orgin>
  or ``xzy=``), and a second <inertial>, <origin>, <mass>, <inertia>, <axis>, <limit>, ...
  where URDF has one. URDF elements nedyn does not read (<visual>, <collision>,
  <calibration>, <safety_controller>, top-level <transmission>, <gazebo>, <material>,
  ...), common extensions (PyBullet's <contact>, Pinocchio's <collision_checking>) and
  elements or attributes of other XML namespaces are not reported.
- Whitespace before the XML declaration and NUL bytes at the end of the file (which
  some editors and generators leave) are accepted, with a lint warning: XML forbids
  both, but they carry nothing, so reading the file without them is no guess about
  what it says; PyBullet, Pinocchio and MuJoCo read such files. Any other NUL byte is
  refused with its offset and line (the file is not text). Lines in messages stay
  those of the file.
"""

from __future__ import annotations

import codecs
import dataclasses
import math
import re
from pathlib import Path

from lxml import etree
from yourdfpy import Link
from yourdfpy import URDF as _YourdfpyURDF

from .errors import ModelError, element, where
from .urdf_lint import INERTIA_KEYS, lint_structure, unknown_lint


XACRO_NAMESPACES = {"http://www.ros.org/wiki/xacro", "http://ros.org/wiki/xacro", "http://wiki.ros.org/xacro"}
RUN_XACRO = "run xacro first (xacro robot.urdf.xacro > robot.urdf)"
_XML_WHITESPACE = b" \t\r\n"


@dataclasses.dataclass(frozen=True)
class URDFDescription:
    """A URDF robot as read: yourdfpy Link and Joint records in file order.

    lines maps ("link" | "joint", name) to the element's line in the file.
    """

    path: str           # the file as messages name it ("arm.urdf.xacro (expanded by xacro)" for a xacro file)
    name: str
    links: tuple
    joints: tuple
    lines: dict
    lint: tuple = ()    # warnings about the file as read (see the module docstring)
    file: str | None = None         # the file read, if not path (a xacro file)
    expansion: object = None        # a xacro file's nedyn.xacro.Expansion (its arguments and URDF text)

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


def read_urdf(path: str | Path, expansion=None) -> URDFDescription:
    """Read a URDF file, or the URDF text a xacro file expanded into (``nedyn.xacro.Expansion``:
    messages then name the xacro file and the lines of its expansion). Raises ModelError
    naming the file, the element and its line."""
    file = str(path)
    if expansion is not None:
        path, (data, lint) = f"{file} (expanded by xacro)", tolerated(expansion.urdf.encode())
    else:
        path = file
        with open(path, "rb") as f:
            data, lint = tolerated(f.read())
    root = _parse(path, data)
    construct = _xacro_construct(root)
    if construct:
        raise ModelError(f"{path}: unexpanded xacro: {construct}: {RUN_XACRO}")
    if root.tag != "robot":
        raise ModelError(f"{path}: the root element is <{root.tag}>, expected <robot>")
    if root.get("name") is None:
        raise ModelError(f"{path}: <robot> (line {root.sourceline}) has no 'name' attribute")
    lines, links, joints, unknown = {}, [], [], {}
    for kind, reader, out in (("link", _read_link, links), ("joint", _read_joint, joints)):
        for el in root.findall(kind):
            if el.get("name") is None:
                raise ModelError(f"{path}: <{kind}> at line {el.sourceline} has no 'name' attribute")
            if el.get("name") == "":
                raise ModelError(f"{path}: <{kind}> at line {el.sourceline} has an empty 'name' "
                                 "(links and joints are looked up by name)")
            if (kind, el.get("name")) in lines:
                raise ModelError(f"{_where(path, el, kind)}: duplicated {kind} name (first at line "
                                 f"{lines[(kind, el.get('name'))]})")
            lines[(kind, el.get("name"))] = el.sourceline
            lint_structure(kind, el, lint, unknown)
            out.append(reader(path, el))
    lint.extend(unknown_lint(unknown))
    return URDFDescription(path=path, name=root.get("name"), links=tuple(links), joints=tuple(joints), lines=lines,
                           lint=tuple(lint), file=file if expansion is not None else None, expansion=expansion)


def tolerated(data: bytes) -> tuple:
    """(data, lint): the file's bytes with what XML forbids but carries nothing moved out of
    the way: whitespace before the XML declaration goes after it (so every element keeps
    its line), NUL bytes at the end are dropped. Files in UTF-16 or UTF-32 are left alone."""
    lint = []
    if data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)) or b"\x00" in data[:2]:
        return data, lint
    body = data.rstrip(_XML_WHITESPACE + b"\x00")
    tail = data[len(body):]
    nuls = tail.count(b"\x00")
    if nuls:
        offset = len(body) + tail.index(b"\x00")
        lint.append(f"{nuls} NUL byte{'s' if nuls > 1 else ''} at the end of the file (offset {offset}), which "
                    f"XML does not allow; read without {'them' if nuls > 1 else 'it'}")
        data = body + tail.replace(b"\x00", b"")
    start = len(data) - len(data.lstrip(_XML_WHITESPACE))
    end = data.find(b"?>", start) + 2
    if start and data.startswith(b"<?xml", start) and end > 1:
        last = data.count(b"\n", 0, start) + 1
        lint.insert(0, f"whitespace before the XML declaration ({f'lines 1..{last}' if last > 1 else 'line 1'}), "
                       "which XML does not allow; read without it")
        data = data[start:end] + data[:start] + data[end:]
    return data, lint


def _parse(path: str, data: bytes):
    """The root element of the file's XML, parsed strictly; ModelError in one line."""
    try:
        return etree.fromstring(data, etree.XMLParser(resolve_entities=False, no_network=True), base_url=path)
    except etree.XMLSyntaxError as e:
        message = " ".join(str(e).split())            # libxml2's messages may hold newlines
        xacro = re.match(r"Namespace prefix xacro (?:for (\S+) )?on (\S+) is not defined", message)
        if xacro:
            construct = f"attribute xacro:{xacro[1]} of <{xacro[2]}>" if xacro[1] else f"<xacro:{xacro[2]}>"
            raise ModelError(f"{path}: unexpanded xacro: {construct} (line {e.lineno}): {RUN_XACRO}") from None
        nul = data.find(b"\x00")
        if nul >= 0:
            line, column = data.count(b"\n", 0, nul) + 1, nul - data.rfind(b"\n", 0, nul)
            raise ModelError(f"{path}: a NUL byte at offset {nul} (line {line}, column {column}): "
                             "not a text file") from None
        raise ModelError(f"{path}: invalid XML: {message}") from None


def _xacro_construct(root) -> str | None:
    """The first construct of unexpanded xacro in the document, with its line, as in
    "<xacro:macro> (line 3)" or "<mass value='${m1}'> (line 5)"; None if there is none."""
    for el in root.iter():
        if not isinstance(el.tag, str):
            continue                                  # comments, processing instructions
        tag = etree.QName(el)
        shown = f"{el.prefix}:{tag.localname}" if el.prefix else tag.localname
        if el.prefix == "xacro" or tag.namespace in XACRO_NAMESPACES:
            return f"<{shown}> (line {el.sourceline})"
        for key, value in el.attrib.items():
            name = etree.QName(key)
            if name.namespace is not None and (name.namespace in XACRO_NAMESPACES
                                               or name.namespace == el.nsmap.get("xacro")):
                return f"attribute xacro:{name.localname} of <{shown}> (line {el.sourceline})"
            if "${" in value or "$(" in value:
                return f"<{shown} {key}={value!r}> (line {el.sourceline})"
    return None
