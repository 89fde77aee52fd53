"""Hypothesis strategies: random, physically valid DH robots and random states."""

import numpy as np
from hypothesis import strategies as st

from nedyn import DHJoint, DHTable

finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def rotations(draw) -> np.ndarray:
    """A random rotation matrix, from a random unit quaternion."""
    q = np.array(draw(st.lists(st.floats(-1, 1, **finite), min_size=4, max_size=4)))
    if np.linalg.norm(q) < 1e-3:
        q = np.array([1.0, 0.0, 0.0, 0.0])
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


@st.composite
def inertias(draw) -> np.ndarray:
    """A physically valid inertia about the centre of mass: from positive second
    moments (sx, sy, sz) the principal moments (sy+sz, sx+sz, sx+sy), which always
    satisfy the triangle inequality, turned by a random rotation. Positive definite,
    and never isotropic (sx < sy < sz), so that a frame error cannot hide in it."""
    base = draw(st.floats(1e-3, 1.0, **finite))
    s = base * np.array([1.0, 2.0 + draw(st.floats(0, 1, **finite)), 4.0 + draw(st.floats(0, 1, **finite))])
    R = draw(rotations())
    return R @ np.diag([s[1] + s[2], s[0] + s[2], s[0] + s[1]]) @ R.T


@st.composite
def dh_joints(draw, joint_type=None) -> DHJoint:
    jtype = joint_type or draw(st.sampled_from(["revolute", "revolute", "prismatic"]))
    length = st.floats(-1.0, 1.0, **finite)
    angle = st.floats(-np.pi, np.pi, **finite)
    constant = {"d": draw(length)} if jtype == "revolute" else {"theta": draw(angle)}
    tc_plus, tc_minus = draw(st.floats(0, 0.5, **finite)), draw(st.floats(-0.5, 0, **finite))
    return DHJoint(
        type=jtype, a=draw(length), alpha=draw(angle), offset=draw(st.floats(-1, 1, **finite)),
        mass=draw(st.floats(0.1, 10.0, **finite)),
        com=tuple(draw(st.lists(st.floats(-0.5, 0.5, **finite), min_size=3, max_size=3))),
        inertia=tuple(map(tuple, draw(inertias()))),
        motor_inertia=draw(st.floats(0, 1e-3, **finite)),
        gear_ratio=draw(st.sampled_from([1.0, -1.0])) * draw(st.floats(1.0, 100.0, **finite)),
        viscous=draw(st.floats(0, 1e-3, **finite)),
        coulomb=(tc_plus, tc_minus),
        **constant,
    )


@st.composite
def dh_tables(draw, convention="standard", max_joints=6) -> DHTable:
    """A random DH robot: 1..max_joints revolute or prismatic joints, random base and gravity."""
    n = draw(st.integers(1, max_joints))
    joints = tuple(draw(dh_joints()) for _ in range(n))
    base = np.eye(4)
    base[:3, :3] = draw(rotations())
    base[:3, 3] = draw(st.lists(st.floats(-1, 1, **finite), min_size=3, max_size=3))
    gravity = tuple(draw(st.lists(st.floats(-10, 10, **finite), min_size=3, max_size=3)))
    return DHTable(name=f"random{n}", convention=convention, joints=joints, gravity=gravity,
                   base=tuple(map(tuple, base)))


def random_states(n: int, seed: int, batch: int = 4, scale: float = 2.0) -> tuple:
    """q, qd, qdd, each shape (batch, n), uniform in [-scale, scale]."""
    rng = np.random.default_rng(seed)
    return tuple(rng.uniform(-scale, scale, (batch, n)) for _ in range(3))


seeds = st.integers(0, 2**32 - 1)
