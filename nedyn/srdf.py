"""Named poses from a robot's SRDF (``<group_state>``), as Pinocchio's
``loadReferenceConfigurations`` reads them.

example-robot-data ships an SRDF beside most URDFs (``PACKAGE/srdf/NAME.srdf``), with
poses such as TALOS's ``half_sitting``. ``find_srdf`` picks the SRDF of a URDF: the one of
its package with the URDF's name (without a trailing ``_robot``), else the one whose name
is the longest start of it (``talos.srdf`` for ``talos_reduced.urdf``, ``solo.srdf`` for
``solo12.urdf``).

A pose sets the joints it names and leaves the others at zero (Pinocchio starts from the
neutral configuration); names the robot does not have are ignored (``talos.srdf``'s
half_sitting for the left arm of TALOS alone). A pose that names joints the robot does
not have and fewer than half of those it has is another robot's (``romeo.srdf`` beside
``romeo_laas_small.urdf`` names 1 of its 33 joints and 60 others): not read, with a lint
line. A pose of a group (PR2's tuck_right_arm, 7 of its 30 joints) is read. A
``root_joint`` of seven values is the free flyer's pose (x, y, z, qx, qy, qz, qw), kept in
``Robot.root_poses`` for a floating base. A continuous joint's value is its angle, or
(cos, sin) as Pinocchio writes it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .robot import CONTINUOUS, Robot

ROOT_JOINT = "root_joint"


def find_srdf(urdf: Path) -> Path | None:
    """The SRDF of a URDF in example-robot-data's layout, or None."""
    folder = Path(urdf).parent.parent / "srdf"
    if not folder.is_dir():
        return None
    stem = Path(urdf).stem
    stem = stem[: -len("_robot")] if stem.endswith("_robot") else stem
    candidates = sorted(folder.glob("*.srdf"))
    exact = [s for s in candidates if s.stem == stem]
    if exact:
        return exact[0]
    prefixes = sorted((s for s in candidates if stem.startswith(s.stem)), key=lambda s: -len(s.stem))
    return prefixes[0] if prefixes else None


def read_poses(robot: Robot, srdf: Path) -> tuple:
    """(poses name -> (n,), root poses name -> (7,), lint lines) of the SRDF's group states."""
    from lxml import etree

    try:
        root = etree.parse(str(srdf)).getroot()
    except (OSError, etree.XMLSyntaxError) as e:
        return {}, {}, [f"SRDF {srdf.name}: not read ({e})"]
    index = {name: i for i, name in enumerate(robot.joint_names)}
    poses, root_poses, lint = {}, {}, []
    for state in root.iter("group_state"):
        name = state.get("name")
        if not name or name in poses:
            continue
        q = np.zeros(robot.n)
        named, unknown, base = 0, 0, None
        for joint in state.iter("joint"):
            values = (joint.get("value") or "").split()
            try:
                numbers = [float(v) for v in values]
            except ValueError:
                numbers = []
            if joint.get("name") == ROOT_JOINT and len(numbers) == 7:
                base = np.array(numbers)
                continue
            i = index.get(joint.get("name"))
            if i is None:
                unknown += 1
                continue
            if not numbers:
                continue
            if len(numbers) == 2 and robot.joint_types[i] == CONTINUOUS:      # (cos, sin)
                q[i] = np.arctan2(numbers[1], numbers[0])
            else:
                q[i] = numbers[0]
            named += 1
        if unknown and 2 * named < robot.n:
            lint.append(f"SRDF {srdf.name}: pose {name!r} names {named} of the robot's {robot.n} joints and {unknown} "
                        "it does not have: another robot's pose, not read")
            continue
        poses[name] = q
        if base is not None and np.isfinite(base).all() and abs(np.linalg.norm(base[3:]) - 1) < 1e-6:
            base[3:] /= np.linalg.norm(base[3:])        # the file's digits: a unit quaternion to 1e-6
            root_poses[name] = base
    return poses, root_poses, lint
