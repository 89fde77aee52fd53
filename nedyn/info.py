"""The text of ``nedyn info``: a model's kinematics, dynamic parameters and poses."""

from __future__ import annotations

import numpy as np

from .dh import DHTable
from .robot import PRISMATIC, Robot

_DH_FORMULA = {
    "standard": "T(i-1, i) = Rz(theta) Tz(d) Tx(a) Rx(alpha)",
    "modified": "T(i-1, i) = Rx(alpha) Tx(a) Rz(theta) Tz(d), alpha and a of the previous link",
}


def _g(x: float) -> str:
    return f"{x:.6g}"


def _table(header: list, rows: list) -> list:
    widths = [max(len(str(r[k])) for r in [header] + rows) for k in range(len(header))]
    return ["  ".join(f"{str(c):<{w}}" for c, w in zip(r, widths)).rstrip() for r in [header] + rows]


def _dh_lines(table: DHTable, robot: Robot) -> list:
    rows = []
    for name, j in zip(robot.joint_names, table.joints):
        prismatic = j.type == PRISMATIC
        rows.append([name, j.type, _g(j.a), _g(j.alpha),
                     "q" if prismatic else _g(j.d), _g(j.theta) if prismatic else "q",
                     _g(j.offset)])
    return ([f"DH table ({table.convention}: {_DH_FORMULA[table.convention]}; "
             "the joint variable is q + offset)"]
            + _table(["joint", "type", "a [m]", "alpha [rad]", "d [m]", "theta [rad]", "offset"], rows))


def _tree_lines(robot: Robot) -> list:
    """The kinematic tree of a robot without a DH table (URDF): one row per joint."""
    fused = {}
    for name, (body, T) in robot.frames.items():
        fused.setdefault(body, []).append(name)
    rows = []
    for i, name in enumerate(robot.joint_names):
        parent = robot.joint_names[robot.parent[i]] if robot.parent[i] >= 0 else "(base)"
        xyz = " ".join(_g(x) for x in robot.p_parent_joint[i])
        mimic = robot.mimic.get(name)
        rows.append([name, robot.joint_types[i], parent, " ".join(_g(x) for x in robot.axis[i]), xyz,
                     ", ".join(fused.get(i, [])),
                     f"{mimic[1]:g} * {mimic[0]} + {mimic[2]:g}" if mimic else ""])
    if _is_mjcf(robot):
        order = "MuJoCo's body order, as in the file; a body's joints in their order, each at its anchor"
        return ([f"Kinematic tree ({order}; base: {robot.base_link!r})"]
                + _table(["joint", "type", "parent joint", "axis", "anchor xyz [m]", "MuJoCo bodies on this body",
                          "mimics (loaded as independent)"], rows))
    order = "joints depth first from the root link, children in declaration order"
    return ([f"Kinematic tree ({order}; base: link {robot.base_link!r})"]
            + _table(["joint", "type", "parent joint", "axis", "origin xyz [m]", "links on this body",
                      "mimics (loaded as independent)"], rows))


def _is_mjcf(robot: Robot) -> bool:
    return type(robot.description).__name__ == "MJCFDescription"


def _link_frame_inertials(robot: Robot, i: int) -> tuple:
    """Centre of mass and inertia of body i in its file link frame."""
    R, p = robot.T_body_link[i, :3, :3], robot.T_body_link[i, :3, 3]
    return R.T @ (robot.com[i] - p), R.T @ robot.inertia_com[i] @ R


def _dynamics_lines(robot: Robot) -> list:
    rows = []
    for i, name in enumerate(robot.joint_names):
        c, I = _link_frame_inertials(robot, i)
        I = np.where(np.abs(I) < 1e-15 * max(1.0, np.abs(I).max()), 0.0, I)  # hide rotation rounding
        c = np.where(np.abs(c) < 1e-15, 0.0, c)
        rows.append([name, _g(robot.mass[i]), " ".join(_g(x) for x in c),
                     " ".join(_g(x) for x in (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[1, 2], I[0, 2])),
                     _g(robot.motor_inertia[i]), _g(robot.gear_ratio[i]), _g(robot.viscous[i]),
                     f"{_g(robot.coulomb[i, 0])} {_g(robot.coulomb[i, 1])}"])
    frame = ("link frame i" if isinstance(robot.description, DHTable) else
             "the MuJoCo body's frame, welded bodies included; joints before a body's last: massless" if _is_mjcf(robot)
             else "child link frame, fused links included")
    return ([f"Dynamic parameters ({frame}; inertia about the centre of mass; drives on the motor side)"]
            + _table(["joint", "mass [kg]", "com [m]", "Ixx Iyy Izz Ixy Iyz Ixz [kg m^2]",
                      "Jm [kg m^2]", "G", "B [N m s/rad]", "Tc+ Tc- [N m]"], rows))


def _limits_line(robot: Robot) -> str:
    parts = [f"{name} [{_g(lo)}, {_g(hi)}]" for name, (lo, hi) in zip(robot.joint_names, robot.limits)
             if np.isfinite(lo) or np.isfinite(hi)]
    return "Joint limits: " + (", ".join(parts) if parts else "none")


def format_info(robot: Robot) -> str:
    """A human-readable description of the robot, as ``nedyn info`` prints it."""
    table = robot.description if isinstance(robot.description, DHTable) else None
    kind = f", {table.convention} DH" if table else ""
    shape = "chain" if robot.is_chain else "tree"
    lines = [f"{robot.name}: {robot.n} joints ({robot.joint_summary}), {shape}{kind}"]
    if robot.source:
        lines.append(f"source: {robot.source}")
    if robot.path:
        lines.append(f"file: {robot.path}")
    lines.append(f"gravity (world): {np.array2string(robot.gravity)} m/s^2")
    base = "identity" if np.array_equal(robot.base, np.eye(4)) else \
        np.array2string(robot.base, precision=6, suppress_small=True).replace("\n", "\n      ")
    lines.append(f"base: {base}")
    lines.append("")
    lines += (_dh_lines(table, robot) if table else _tree_lines(robot)) + [""]
    lines += _dynamics_lines(robot) + ["", _limits_line(robot), ""]
    lines.append("Poses" + ("" if robot.poses else ": none"))
    width = max((len(k) for k in robot.poses), default=0)
    for name, q in robot.poses.items():
        lines.append(f"  {name:<{width}}  " + " ".join(_g(x) for x in q))
    if robot.lint:
        lines += ["", "Lint (loaded as written)"] + [f"  - {m}" for m in robot.lint]
    return "\n".join(lines)




def format_models() -> str:
    """The text of ``nedyn models``: every model known by name, loaded, one line each."""
    from .catalogue import catalogue
    from .errors import ModelError
    from .loading import load

    rows, refused = [], []
    for name, entry in catalogue().items():
        try:
            robot = load(name)
        except ModelError as e:
            refused.append(f"  {name}: {str(e).replace(str(entry.path), entry.relative)}")
            continue
        base = "free joint" if robot.floating else (entry.mobile or "-")
        rows.append([name, str(robot.n), robot.joint_summary, "chain" if robot.is_chain else "tree", base,
                     entry.licence, f"{entry.origin}: {entry.relative}"])
    lines = _table(["name", "joints", "types", "shape", "mobile", "licence", "source"], rows)
    mobile = sum(row[4] not in ("-", "free joint") for row in rows)
    free = sum(row[4] == "free joint" for row in rows)
    lines.append(f"\n{len(rows)} models load, {mobile} of them mobile (nedyn check checks those floating too), "
                 f"{free} MJCF models with a free joint (floating, as their files say)"
                 + (f"; {len(refused)} files are refused:" if refused else "."))
    return "\n".join(lines + refused)
