"""The states a check samples, reproducible from the seed.

Kinds: the model's named poses (at rest and moving), random states inside the joint
limits, random states outside them, zero velocity, and near-singular poses (every
joint at zero or at a limit-free multiple of pi/2, where arms line up).
"""

from __future__ import annotations

import zlib
from typing import NamedTuple

import numpy as np

# unlimited joints are sampled in [-pi, pi]; states outside the limits go up to this
# far beyond them (rad or m)
UNLIMITED = np.pi
BEYOND = 0.5


class States(NamedTuple):
    """A batch of states: labels (k,), q (k, nq), qd, qdd, u each (k, nv) (n and n for a
    fixed base)."""

    labels: tuple
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    u: np.ndarray


def seed_for(model: str, seed: int) -> int:
    """A per-model seed: a model's states do not depend on which other models are checked."""
    return (seed * 1_000_003 + zlib.crc32(model.encode())) % 2**32


def sample(robot, samples: int, seed: int, label: str | None = None) -> States:
    """About `samples` states of each random kind, plus the named and special poses.

    label: the name the model's states are seeded by (default the robot's name; a floating
    case passes its own, "solo@floating"). A floating base gets, in every random state, a
    position in [-1, 1]^3 m, an orientation uniform over rotations (a normalised 4-D
    Gaussian), a twist and an acceleration like the joints' and a wrench like their forces;
    in a named pose the SRDF's root pose (``Robot.root_poses``; else the world origin,
    unrotated), and in the special poses the origin.

    Named poses: the model file's own (a DH table's), and for a floating case also the
    SRDF's (``Robot.srdf_poses``, TALOS's half_sitting), with max(1, samples // 4) states
    around each: joints within about 0.1 rad (or m) of the pose, the base within about
    5 cm and 0.1 rad of its pose. A fixed case leaves the SRDF's poses out, so that its
    states (and records) are those it had before floating bases."""
    rng = np.random.default_rng(seed_for(label or robot.name, seed))
    n = robot.n
    lo, hi = robot.limits[:, 0].copy(), robot.limits[:, 1].copy()
    lo[~np.isfinite(lo)], hi[~np.isfinite(hi)] = -UNLIMITED, UNLIMITED
    rows, labels = [], []

    def add(label, q, qd=None, base_at_rest=False, base_pose=None):
        row = (q, rng.uniform(-2, 2, n) if qd is None else qd, rng.uniform(-5, 5, n), rng.uniform(-10, 10, n))
        if robot.floating:
            row = _with_base(rng, row, base_at_rest, moving=qd is None or np.any(qd), pose=base_pose)
        rows.append(row)
        labels.append(label)

    poses = {k: q for k, q in robot.poses.items() if robot.floating or k not in robot.srdf_poses}
    for name, q in poses.items():
        root = robot.root_poses.get(name)
        add(f"pose {name} at rest", np.array(q), np.zeros(n), base_at_rest=True, base_pose=root)
        add(f"pose {name} moving", np.array(q), base_at_rest=True, base_pose=root)
        if robot.floating:
            for k in range(max(1, samples // 4)):
                add(f"around pose {name} #{k}", np.array(q) + rng.normal(0.0, 0.1, n), base_at_rest=True,
                    base_pose=_near(rng, root))
    for k in range(samples):
        add(f"inside limits #{k}", rng.uniform(lo, hi))
    for k in range(samples):
        side = rng.choice([-1.0, 1.0], n)
        add(f"outside limits #{k}", np.where(side > 0, hi, lo) + side * rng.uniform(0.01, BEYOND, n))
    for k in range(max(1, samples // 2)):
        add(f"zero velocity #{k}", rng.uniform(lo, hi), np.zeros(n))
    add("near-singular: all joints zero", np.zeros(n), base_at_rest=True)
    add("near-singular: quarter turns", rng.integers(-2, 3, n) * (np.pi / 2), base_at_rest=True)
    q, qd, qdd, u = (np.array(x) for x in zip(*rows))
    return States(tuple(labels), q, qd, qdd, u)


_ORIGIN = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


def _near(rng, pose) -> np.ndarray:
    """A base pose within about 5 cm and 0.1 rad of pose (default the origin, unrotated)."""
    from nedyn.floating import exp6, quaternion_product

    pose = _ORIGIN if pose is None else np.asarray(pose)
    turn, _ = exp6(np.concatenate([np.zeros(3), rng.normal(0.0, 0.1, 3)]))
    quaternion = quaternion_product(pose[3:], turn)
    return np.concatenate([pose[:3] + rng.normal(0.0, 0.05, 3), quaternion / np.linalg.norm(quaternion)])


def _with_base(rng, row, at_rest: bool, moving: bool, pose=None) -> tuple:
    """A joint state (q, qd, qdd, u) with a floating base's coordinates put first: at rest
    at pose (default the origin, unrotated), else at a random pose."""
    q, qd, qdd, u = row
    if at_rest:
        pose = _ORIGIN if pose is None else np.asarray(pose, dtype=float)
    else:
        quaternion = rng.normal(size=4)
        pose = np.concatenate([rng.uniform(-1, 1, 3), quaternion / np.linalg.norm(quaternion)])
    twist = rng.uniform(-2, 2, 6) if moving else np.zeros(6)
    return (np.concatenate([pose, q]), np.concatenate([twist, qd]), np.concatenate([rng.uniform(-5, 5, 6), qdd]),
            np.concatenate([rng.uniform(-10, 10, 6), u]))
