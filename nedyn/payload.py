"""Payloads: a rigid body added to the body that carries a frame, and the payload mass
the joint torque limits allow against gravity (Corke's ``payload`` and
``payload_capacity``, the toolbox's ``paycap``)."""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from . import dynamics, frames, states
from .inertia_tensor import combine, inertia_problem, rotate_inertia, triangle_inequality_problem
from .robot import Robot

#: |tau_p| (N m per kg) at or below which a joint takes no part in the capacity (the toolbox's 1e-10)
IRRELEVANT = 1e-10


def with_payload(robot: Robot, mass: float, com=(0.0, 0.0, 0.0), inertia=None, frame: str | None = None) -> Robot:
    """The robot carrying a rigid payload fixed to a named frame (default the end effector).

    mass (kg, >= 0); com (3,), m, the payload's centre of mass in the frame's axes and
    from its origin; inertia (3, 3), kg m^2, about the payload's centre of mass in the
    frame's axes, or None for a point mass. The payload is combined with the body that
    carries the frame, by the parallel-axis theorem, so the robot keeps its joints. A new
    Robot; this one is unchanged. A frame of a fixed base carries nothing that moves:
    ValueError."""
    name, body, T_body_frame = frames.frame_body(robot, frame)
    m = float(mass)
    if not (np.isfinite(m) and m >= 0):
        raise ValueError(f"payload mass must be a finite number >= 0 kg, got {mass!r}")
    c = np.asarray(com, dtype=float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f"payload com must be 3 finite numbers (m, in frame {name!r}), got {com!r}")
    I = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
    if I.shape != (3, 3) or not np.all(np.isfinite(I)):
        raise ValueError(f"payload inertia must be a 3x3 matrix of finite numbers (kg m^2), got {inertia!r}")
    problem = inertia_problem(I) or triangle_inequality_problem(I)       # a payload is a real body
    if problem:
        raise ValueError(f"payload inertia {problem}")
    if body < 0 and not robot.floating:
        raise ValueError(f"frame {name!r} of robot {robot.name!r} is fixed to the base: a payload there moves no joint")
    payload = (m, T_body_frame[:3, :3] @ c + T_body_frame[:3, 3], rotate_inertia(T_body_frame[:3, :3], I))
    if body < 0:
        total, centre, about = combine([(robot.root_mass, robot.root_com, robot.root_inertia_com), payload])
        return dataclasses.replace(robot, root_mass=total, root_com=centre, root_inertia_com=about)
    masses, coms, inertias = robot.mass.copy(), robot.com.copy(), robot.inertia_com.copy()
    masses[body], coms[body], inertias[body] = combine([(masses[body], coms[body], inertias[body]), payload])
    return dataclasses.replace(robot, mass=masses, com=coms, inertia_com=inertias)


class PayloadCapacity(NamedTuple):
    """What ``payload_capacity`` returns, for each state.

    mass (...,) kg: the largest point mass at the frame's origin that the joint torque
    limits allow against gravity (nan where gravity alone already exceeds a limit).
    joint (...,) int: the index of the joint that sets it (the first exceeding one
    where mass is nan). per_joint (..., n) kg: each joint's own limit (inf for a joint
    the payload's weight does not load, nan where gravity alone exceeds its limits)."""

    mass: np.ndarray
    joint: np.ndarray
    per_joint: np.ndarray


def payload_capacity(robot: Robot, q, torque_limits, frame: str | None = None) -> PayloadCapacity:
    """The payload capacity at q (the toolbox 1.5.0's ``payload_capacity`` for the
    weight of 1 kg, world-fixed; Corke's ``paycap``).

    The joint forces that hold the robot and a point mass m at the frame's origin still
    are g(q) + m tau_p, with tau_p = -J_v(q)^T g_world per kg (J_v: the frame's world
    linear Jacobian, joint columns; at rest, so no friction and no motor inertia).
    torque_limits: (n,) symmetric (|u| <= limit), or (2, n) rows (min, max), N m or N.
    q (..., nq)."""
    lead, (q,) = states.broadcast(robot, q=q)
    n = robot.n
    limits = np.asarray(torque_limits, dtype=float)
    if limits.shape == (n,):
        if np.any(limits < 0):
            raise ValueError(f"symmetric torque limits must be >= 0, got {limits.tolist()}")
        low, high = -limits, limits
    elif limits.shape == (2, n):
        low, high = limits
        if np.any(low > high):
            raise ValueError(f"torque limits (min, max) with min > max at joints {np.flatnonzero(low > high).tolist()}")
    else:
        raise ValueError(f"torque_limits must have shape ({n},) or (2, {n}), got {limits.shape}")
    joints = slice(robot.nv - n, robot.nv)
    tau_g = dynamics.gravity(robot, q)[:, joints]
    J_v = frames.jacobian(robot, q, frame)[:, :3, joints]
    tau_p = -np.einsum("bij,i->bj", J_v, np.asarray(robot.gravity, dtype=float))
    bound = np.where(tau_p > 0, high, low)
    with np.errstate(divide="ignore", invalid="ignore"):
        per_joint = np.where(np.abs(tau_p) > IRRELEVANT, (bound - tau_g) / tau_p, np.inf)
    exceeded = (tau_g > high) | (tau_g < low)
    per_joint[exceeded] = np.nan
    any_exceeded = exceeded.any(axis=1)
    joint = np.where(any_exceeded, np.argmax(exceeded, axis=1),
                     np.argmin(np.where(exceeded, np.inf, per_joint), axis=1))
    mass = np.where(any_exceeded, np.nan, per_joint[np.arange(len(q)), joint])
    return PayloadCapacity(mass.reshape(lead), joint.reshape(lead), per_joint.reshape(lead + (n,)))
