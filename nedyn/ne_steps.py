"""The body steps of De Luca's Newton-Euler routine, written once.

This is the numeric NE of De Luca's lecture ("Dynamic model of robots: Newton-Euler
approach") for a tree (parent index per body) in moving body frames, revolute and
prismatic joints about any axis. Each
step works on 3-vectors of ``nedyn.vec3`` and is driven two ways by
``nedyn.newton_euler``: with numpy arrays over a batch of states, and compiled by numba
for a loop over states (the same source, so the same operations in the same order).

Forward pass, from the base to the leaves, for body i with parent p:

    w_i   = R^T w_p + qd_i z                                 (revolute)
    wd_i  = R^T wd_p + qdd_i z + qd_i (R^T w_r,p) x z        (revolute)
    a_i   = R^T (a_p + wd_p x r + w_p x (w_r,p x r))
            [+ qd_i (w_r,i x z) + qdr_i (w_i x z) + qdd_i z] (prismatic)
    a_ci  = a_i + wd_i x c_i + w_i x (w_r,i x c_i)

with R, r the rotation and origin of body i in the frame of body p, z the joint axis
and c_i the centre of mass (body frame). Gravity enters as the base acceleration
a_0 = -g, as on the lecture's slide.

Backward pass, from the leaves to the base:

    f_i  = m_i a_ci + sum over children k of R_ik f_k
    mu_i = I_i wd_i + w_r,i x I_i w_i + c_i x m_i a_ci
           + sum over children k of (R_ik mu_k + r_ik x R_ik f_k)
    u_i  = mu_i . z (revolute)   or   f_i . z (prismatic)

where mu_i is the moment about the body origin. w_r is the angular velocity with the
reference velocity qdr of De Luca and Ferrajoli's modified NE (nedyn/factorisation.py);
in the plain NE (``plain``), qdr = qd, w_r is w itself and every product is the plain
NE's (prismatic: 2 qd_i w_i x z). An end-effector wrench enters the backward pass as
the initial child force of the body it acts on (``wrench_in_body``).
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import numpy as np

from . import trig, vec3 as v3
from .jit import jitable
from .robot import PRISMATIC, Robot


class Body(NamedTuple):
    """Constants of one body as Python floats (3-vectors and 3x3 row tuples), for the batch driver."""

    parent: int
    prismatic: bool
    R_parent_joint: tuple   # 3x3, joint frame in the parent body frame
    p_parent_joint: tuple   # 3, m, joint origin in the parent body frame
    axis: tuple             # 3, joint axis, joint frame = body frame
    axis_in_parent: tuple   # 3, R_parent_joint axis: the direction a prismatic joint slides along
    mass: float             # kg
    com: tuple              # 3, m, centre of mass, body frame
    inertia_com: tuple      # 3x3, kg m^2, about the centre of mass, body frame


class Constants(NamedTuple):
    """The per-body constants of a Robot, computed once: as floats for the batch driver
    (``bodies``) and as arrays for the compiled one (the same numbers)."""

    bodies: tuple              # Body per body
    parent: np.ndarray         # (n,) int64, -1 for the base
    prismatic: np.ndarray      # (n,) bool
    matrices: np.ndarray       # (n, 2, 3, 3): R_parent_joint, inertia_com
    vectors: np.ndarray        # (n, 4, 3): p_parent_joint, axis, axis_in_parent, com
    mass: np.ndarray           # (n,) kg
    joint_offset: np.ndarray   # (n,) rad or m
    base_acceleration: np.ndarray   # (3,) -g in the base frame, m/s^2
    topology: np.ndarray       # (n, 2) int64: parent (-1 for the base), 1 if prismatic
    packed: np.ndarray         # (n, PACKED) float64: a body's constants in one row (the PACK_* columns)
    root: Body                 # the root link as a body (a floating base's; joint fields unused)
    root_packed: np.ndarray    # (1, PACKED) float64: its constants as a packed row


# the columns of Constants.packed: 3x3 matrices row-major, then 3-vectors, then scalars
PACK_R, PACK_INERTIA, PACK_P, PACK_AXIS, PACK_AXIS_IN_PARENT, PACK_COM = 0, 9, 18, 21, 24, 27
PACK_MASS, PACK_OFFSET = 30, 31
PACKED = 32


_CONSTANTS: "weakref.WeakKeyDictionary[Robot, Constants]" = weakref.WeakKeyDictionary()


def constants(robot: Robot) -> Constants:
    """The per-body constants of a Robot (cached: a Robot never changes)."""
    found = _CONSTANTS.get(robot)
    if found is None:
        found = _CONSTANTS[robot] = _make_constants(robot)
    return found


def _make_constants(robot: Robot) -> Constants:
    axis_in_parent = np.einsum("nij,nj->ni", robot.R_parent_joint, robot.axis)
    matrices = np.ascontiguousarray(np.stack([robot.R_parent_joint, robot.inertia_com], axis=1))
    vectors = np.ascontiguousarray(np.stack([robot.p_parent_joint, robot.axis, axis_in_parent, robot.com], axis=1))
    bodies = tuple(
        Body(parent=robot.parent[i], prismatic=robot.joint_types[i] == PRISMATIC,
             R_parent_joint=v3.const_matrix(matrices[i, 0]), p_parent_joint=v3.const(vectors[i, 0]),
             axis=v3.const(vectors[i, 1]), axis_in_parent=v3.const(vectors[i, 2]), mass=float(robot.mass[i]),
             com=v3.const(vectors[i, 3]), inertia_com=v3.const_matrix(matrices[i, 1]))
        for i in range(robot.n))
    parent, prismatic = np.array(robot.parent, dtype=np.int64), robot.is_prismatic.astype(np.bool_)
    packed = np.ascontiguousarray(np.concatenate(
        [matrices.reshape(robot.n, 18), vectors.reshape(robot.n, 12), robot.mass[:, None], robot.joint_offset[:, None]],
        axis=1), dtype=np.float64)
    root = Body(parent=-1, prismatic=False, R_parent_joint=v3.const_matrix(np.eye(3)), p_parent_joint=v3.ZERO,
                axis=(0.0, 0.0, 1.0), axis_in_parent=(0.0, 0.0, 1.0), mass=robot.root_mass,
                com=v3.const(robot.root_com), inertia_com=v3.const_matrix(robot.root_inertia_com))
    root_packed = np.zeros((1, PACKED))
    root_packed[0, PACK_R:PACK_R + 9] = np.eye(3).ravel()
    root_packed[0, PACK_INERTIA:PACK_INERTIA + 9] = robot.root_inertia_com.ravel()
    root_packed[0, PACK_AXIS + 2] = root_packed[0, PACK_AXIS_IN_PARENT + 2] = 1.0
    root_packed[0, PACK_COM:PACK_COM + 3] = robot.root_com
    root_packed[0, PACK_MASS] = robot.root_mass
    return Constants(bodies, parent, prismatic, matrices, vectors, np.ascontiguousarray(robot.mass),
                     np.ascontiguousarray(robot.joint_offset), np.ascontiguousarray(-robot.gravity_base),
                     np.ascontiguousarray(np.stack([parent, prismatic.astype(np.int64)], axis=1)), packed, root,
                     root_packed)


@jitable
def into_body(prismatic, R_parent_joint, axis, c, s, v):
    """A parent-frame vector expressed in the body frame (c, s: cos and sin of a revolute angle)."""
    v = v3.matTvec(R_parent_joint, v)
    return v if prismatic else v3.rotate_T(axis, c, s, v)


@jitable
def out_of_body(prismatic, R_parent_joint, axis, c, s, v):
    """A body-frame vector expressed in the parent frame."""
    if not prismatic:
        v = v3.rotate(axis, c, s, v)
    return v3.matvec(R_parent_joint, v)


@jitable
def joint_motion(prismatic, p_parent_joint, axis_in_parent, theta):
    """The joint's motion by theta = q + offset: (r, c, s), with r the body origin in the
    parent frame and c, s the cosine and sine of a revolute angle (1 and 0 if prismatic)."""
    if prismatic:
        return v3.add(p_parent_joint, v3.scale(theta, axis_in_parent)), 1.0, 0.0
    s, c = trig.sincos(theta)
    return p_parent_joint, c, s


@jitable
def forward_step(prismatic, R_parent_joint, axis, r, c, s, qd, qdd, qdr, plain, w_p, wr_p, wd_p, a_p):
    """Forward pass, one body: its velocities and accelerations from its parent's.

    r, c, s: the joint's motion (``joint_motion``); qd, qdd, qdr: the joint's values;
    w_p, wr_p, wd_p, a_p: the parent's angular velocity, reference angular velocity,
    angular acceleration and origin acceleration, parent frame. Returns (w, wr, wd, a),
    body frame.
    """
    a_o = v3.add(a_p, v3.add(v3.cross(wd_p, r), v3.cross(w_p, v3.cross(wr_p, r))))
    w_in = into_body(prismatic, R_parent_joint, axis, c, s, w_p)
    wr_in = w_in if plain else into_body(prismatic, R_parent_joint, axis, c, s, wr_p)
    wd_in = into_body(prismatic, R_parent_joint, axis, c, s, wd_p)
    a_in = into_body(prismatic, R_parent_joint, axis, c, s, a_o)
    if prismatic:
        if plain:
            mixed = v3.scale(2.0 * qd, v3.cross(w_in, axis))
        else:
            mixed = v3.add(v3.scale(qd, v3.cross(wr_in, axis)), v3.scale(qdr, v3.cross(w_in, axis)))
        return w_in, wr_in, wd_in, v3.add(a_in, v3.add(mixed, v3.scale(qdd, axis)))
    w = v3.add(w_in, v3.scale(qd, axis))
    wr = w if plain else v3.add(wr_in, v3.scale(qdr, axis))
    wd = v3.add(v3.add(wd_in, v3.scale(qdd, axis)), v3.scale(qd, v3.cross(wr_in, axis)))
    return w, wr, wd, a_in


@jitable
def body_force(prismatic, axis, mass, com, inertia_com, plain, w, wr, wd, a, f_children, mu_children):
    """Backward pass, one body: the force f and moment mu (about the body origin) it
    transmits to its parent, body frame, and the joint's rigid-body force u = (mu or f) . z.

    f_children, mu_children: the sum of its children's (and any wrench's) force and moment,
    body frame. Returns (u, f, mu).
    """
    a_c = v3.add(a, v3.add(v3.cross(wd, com), v3.cross(w, v3.cross(wr, com))))
    m_a_c = v3.scale(mass, a_c)
    f = v3.add(m_a_c, f_children)
    gyroscopic = v3.cross(w if plain else wr, v3.matvec(inertia_com, w))   # w x I w, or w_r x I w
    mu = v3.add(v3.add(v3.matvec(inertia_com, wd), gyroscopic), v3.add(v3.cross(com, m_a_c), mu_children))
    return v3.dot(axis, f if prismatic else mu), f, mu


@jitable
def to_parent(prismatic, R_parent_joint, axis, c, s, r, f, mu):
    """A body's force and moment as the parent receives them: parent frame, moment about
    the parent's origin (r: the body origin in the parent frame)."""
    f_p = out_of_body(prismatic, R_parent_joint, axis, c, s, f)
    return f_p, v3.add(out_of_body(prismatic, R_parent_joint, axis, c, s, mu), v3.cross(r, f_p))


@jitable
def wrench_in_body(R_body_frame, p_body_frame, f, mu):
    """A wrench (f, mu) given in a frame fixed to a body, at that frame's origin, as
    (f, mu about the body origin) in the body frame."""
    f_b = v3.matvec(R_body_frame, f)
    return f_b, v3.add(v3.matvec(R_body_frame, mu), v3.cross(p_body_frame, f_b))
