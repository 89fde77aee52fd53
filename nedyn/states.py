"""Checking and broadcasting of joint-space inputs shaped (..., n)."""

from __future__ import annotations

import numpy as np

from . import floating
from .robot import Robot


def as_vectors(x, size: int, name: str, robot_name: str) -> np.ndarray:
    """x as a numeric array of shape (..., size), in double precision: real numbers of any
    dtype (integers, float32, float16, longdouble) become float64, complex ones complex128
    (nedyn computes in double precision; complex states give complex-step derivatives).

    Raises ValueError naming the expected shape for a wrong shape, and for
    non-numeric input (booleans, strings, objects).
    """
    a = np.asarray(x)
    if a.dtype.kind not in "iufc":
        raise ValueError(f"{name} must be real or complex numbers, got dtype {a.dtype}")
    double = np.complex128 if a.dtype.kind == "c" else np.float64
    if a.dtype != double:
        a = a.astype(double)
    if a.ndim == 0 or a.shape[-1] != size:
        raise ValueError(f"{name} must have shape (..., {size}) for robot {robot_name!r}, "
                         f"got shape {a.shape}")
    return a


def size(robot: Robot, name: str) -> int:
    """The last axis of the array called name: robot.nq for a configuration ("q"),
    robot.nv for velocities, accelerations and forces (n and n for a fixed base)."""
    return robot.nq if name == "q" else robot.nv


def broadcast(robot: Robot, **named) -> tuple:
    """Check joint arrays (..., nq) for q and (..., nv) for the others (both n for a fixed
    base) and broadcast them over their leading axes; a floating base's quaternion in q
    is checked (``nedyn.floating.check_quaternions``).

    named: name -> array-like, e.g. q=..., qd=...
    Returns (leading_shape, [arrays flattened to shape (B, size), in the given order]).
    """
    arrays = {k: as_vectors(v, size(robot, k), k, robot.name) for k, v in named.items()}
    lead, flat = broadcast_arrays(arrays)
    if robot.floating and "q" in arrays:        # a floating base's orientation: a unit quaternion, checked
        floating.check_quaternions(robot, flat[list(arrays).index("q")])
    return lead, flat


def broadcast_arrays(arrays: dict) -> tuple:
    """Broadcast checked arrays (..., size_k) over their leading axes and flatten
    each to (B, size_k). Returns (leading_shape, [flat arrays])."""
    try:
        lead = np.broadcast_shapes(*(a.shape[:-1] for a in arrays.values()))
    except ValueError:
        shapes = ", ".join(f"{k} {a.shape}" for k, a in arrays.items())
        raise ValueError(f"leading axes do not broadcast: {shapes}") from None
    flat = [np.broadcast_to(a, lead + a.shape[-1:]).reshape(-1, a.shape[-1])
            for a in arrays.values()]
    return lead, flat
