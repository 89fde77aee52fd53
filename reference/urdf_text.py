"""URDF text for the engines: stripped copies of a robot's file, and a URDF written
from a nedyn Robot (the canonical route for engines that only read files)."""

from __future__ import annotations

import numpy as np
from lxml import etree


def file_format(robot) -> str | None:
    """What the robot was read from: "urdf", "mjcf", "dh", or None (a robot built in code)."""
    from nedyn.dh import DHTable
    from nedyn.mjcf import MJCFDescription
    from nedyn.urdf import URDFDescription

    kinds = ((URDFDescription, "urdf"), (MJCFDescription, "mjcf"), (DHTable, "dh"))
    return next((kind for cls, kind in kinds if isinstance(robot.description, cls)), None)


_FROM = {"dh": "a DH table", "mjcf": "an MJCF file", "urdf": "a URDF file", None: "no file (it is built in code)"}


def urdf_refusal(robot, engine: str, reads: tuple = ("urdf",)) -> str | None:
    """Why engine cannot read the robot's own file in native mode (it reads only the formats
    ``reads``), or None."""
    kind = file_format(robot)
    if kind not in reads:
        return (f"native mode has {engine} read the robot's {' or '.join(k.upper() for k in reads)}, and "
                f"{robot.name!r} comes from {_FROM[kind]}: use the canonical mode")
    return None


def robot_urdf_path(robot, engine: str) -> str:
    """The URDF file a robot was loaded from (a xacro file's expansion, written to a
    temporary file: engines read URDF files), or Unsupported for a robot of another format."""
    from .base import Unsupported

    reason = urdf_refusal(robot, engine)
    if reason is not None:
        raise Unsupported(reason)
    expansion = getattr(robot.description, "expansion", None)
    return _expanded_file(expansion) if expansion is not None else str(robot.path)


_EXPANDED: dict = {}        # (xacro file, its arguments) -> the temporary URDF file of its expansion


def _expanded_file(expansion) -> str:
    """A temporary URDF file holding a xacro file's expansion (one per expansion and
    process, removed at exit)."""
    import atexit
    import os
    import shutil
    import tempfile

    key = (expansion.path, tuple(sorted(expansion.args.items())), expansion.package_path)
    if key not in _EXPANDED:
        folder = tempfile.mkdtemp(prefix="nedyn-xacro-")
        atexit.register(shutil.rmtree, folder, True)
        name = os.path.basename(expansion.path).removesuffix(".xacro")
        path = os.path.join(folder, name if name.endswith(".urdf") else f"{name}.urdf")
        with open(path, "w") as f:
            f.write(expansion.urdf)
        _EXPANDED[key] = path
    return _EXPANDED[key]


def stripped(path: str) -> etree._Element:
    """The URDF's XML tree without <visual> and <collision>: no mesh is needed, and
    no engine computes masses from geometry. Whitespace before the XML declaration and NUL
    bytes at the end, which the engines read past and lxml does not, go as nedyn drops
    them (``nedyn.urdf.tolerated``): they carry nothing."""
    from nedyn.urdf import tolerated

    with open(path, "rb") as f:
        data, _ = tolerated(f.read())
    root = etree.fromstring(data, etree.XMLParser(remove_blank_text=True), base_url=path)
    for tag in ("visual", "collision"):
        for el in list(root.iter(tag)):
            el.getparent().remove(el)
    return root


def to_text(root: etree._Element) -> str:
    return etree.tostring(root, encoding="unicode", pretty_print=True)


def rpy(R: np.ndarray) -> tuple:
    """URDF roll, pitch, yaw of a rotation R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    if np.hypot(R[0, 0], R[1, 0]) < 1e-12:            # pitch = +-pi/2: roll and yaw share an axis
        return 0.0, float(pitch), float(np.arctan2(-R[0, 1], R[1, 1]))
    return float(np.arctan2(R[2, 1], R[2, 2])), float(pitch), float(np.arctan2(R[1, 0], R[0, 0]))


def body_names(robot) -> list:
    """A name for each body: its link (the URDF child link, DH 'link<i>')."""
    names = [f"link_{joint}" for joint in robot.joint_names]
    for name, (body, T) in reversed(list(robot.frames.items())):
        if body >= 0 and abs(T - np.eye(4)).max() == 0:
            names[body] = name
    return names


def _numbers(x) -> str:
    return " ".join(repr(float(v)) for v in np.atleast_1d(x))


def inertial_element(mass: float, com, inertia) -> str:
    """An <inertial> at com, axes of the link, with the full tensor about the com."""
    I = np.asarray(inertia, dtype=float)
    entries = " ".join(f'{key}="{float(I[r, c])!r}"' for key, r, c in (
        ("ixx", 0, 0), ("ixy", 0, 1), ("ixz", 0, 2), ("iyy", 1, 1), ("iyz", 1, 2), ("izz", 2, 2)))
    return (f'<inertial><origin xyz="{_numbers(com)}" rpy="0 0 0"/><mass value="{float(mass)!r}"/>'
            f'<inertia {entries}/></inertial>')


def from_robot(robot) -> str:
    """A URDF of the Robot: link 'base' and one link per body (its body frame), joint
    names kept; joint offsets are not representable and are left to the caller
    (q + offset). Continuous joints stay continuous; limits are not written."""
    bodies = body_names(robot)
    base = robot.base_link if robot.base_link not in bodies else "base"
    links = [f'  <link name="{base}"/>']
    joints = []
    for i, name in enumerate(robot.joint_names):
        links.append(f'  <link name="{bodies[i]}">'
                     f'{inertial_element(robot.mass[i], robot.com[i], robot.inertia_com[i])}</link>')
        parent = base if robot.parent[i] < 0 else bodies[robot.parent[i]]
        kind = robot.joint_types[i]
        limit = '<limit lower="-1e9" upper="1e9" effort="0" velocity="0"/>' if kind != "continuous" else ""
        joints.append(
            f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{bodies[i]}"/>'
            f'<origin xyz="{_numbers(robot.p_parent_joint[i])}" rpy="{_numbers(rpy(robot.R_parent_joint[i]))}"/>'
            f'<axis xyz="{_numbers(robot.axis[i])}"/>{limit}</joint>')
    return "\n".join([f'<robot name="{robot.name}">'] + links + joints + ["</robot>"])
