"""M(q), the Christoffel C(q, qd) and forward dynamics from composite rigid bodies.

The lecture builds M column by column from n NE calls (``nedyn.inertia(...,
method="ne")``), and the Christoffel C from 2n + 1 (Kawasaki's polarisation of c,
``nedyn.coriolis_matrix(..., method="christoffel_ne")``): O(n^2) NE work per state. Here the same quantities come from one pass over the bodies
and one over the ancestor pairs, O(n d) for a tree of depth d (O(n^2) on a chain):

- M by the composite-rigid-body algorithm (Featherstone, *Rigid Body Dynamics
  Algorithms*, 2008, ch. 6): with S_i the motion subspace of joint i and Ic_i the
  composite inertia of the subtree of body i,

      M_ij = S_j . (Ic_i S_i)   for j = i or an ancestor of i (0 for unrelated joints),

  plus the reflected motor inertia G^2 Jm on the diagonal.
- The Christoffel C (Echeandia and Wensing, "Numerical methods to compute the Coriolis
  matrix and Christoffel symbols for rigid-body systems", J. Comput. Nonlinear Dynam.
  16, 2021): C = sum over bodies k of J_k^T (I_k Jdot_k + B_k J_k), with
  B_k = 1/2 (v_k x* I_k - I_k v_k x + (I_k v_k) xbar*), (f xbar*) m = m x* f. Summed over
  a subtree, the first two terms of B are the rate of change of the composite inertia,
  Icdot_i, and the last one acts through the subtree's momentum kc_i = sum I_k v_k, so
  with Sdot_i = v_i x S_i, G_i = Ic_i S_i, P_i = 1/2 Icdot_i S_i, X_i = 1/2 S_i x* kc_i:

      C_ij = Sdot_j . G_i + S_j . (P_i - X_i)       (j = i or an ancestor of i)
      C_ji = S_j . (Ic_i Sdot_i + P_i + X_i)

  It equals Kawasaki's polarisation of c to rounding (C qd = c, Mdot = C + C^T).
- Forward dynamics qdd = M^-1 b by Featherstone's LTL factorisation M = L^T L, which
  keeps M's tree sparsity (no fill-in: L_ij != 0 only for j an ancestor of i), then two
  triangular solves.
- A floating base is a six-axis joint at the root origin whose axes move with the root
  body (Sdot = v_root x S_a): its block of M is the whole robot's composite inertia, its
  rows of C follow from the same formulas, and the LTL factor takes its six coordinates
  as a chain ahead of the joints (``coordinate_parent``). C is then Pinocchio's
  computeCoriolisMatrix with a free flyer.

Every spatial quantity of body i has the axes of the base frame and is taken about the
body origin p_i (``nedyn.spatial``; Pinocchio's LOCAL_WORLD_ALIGNED frames): a subtree's
composite inertia joins its parent's by a translation (no rotation), and each entry of
M or C is a 6-D dot product after a translation of S_j (and Sdot_j) from p_j to p_i. No
inertia is taken about a far-away point, so the rounding stays that of the inertia
about the joint. (About the base origin, a first version's choice, the m |p|^2 terms
cancel: a 3 kg link 1 m out along its own axis got M_11 = 0.003 kg m^2 with a relative
error of 1.3e-13, and accel's backward error with it.) The body poses come from
the body frames of ``nedyn.robot`` (R_parent_joint, p_parent_joint, axis, joint_offset).

The per-state algorithm is written once (``_terms``, ``factor``, ``solve``) on arrays
indexed ``a[i, k]``: numba compiles it for one state's scalars (the compiled driver,
real float64 states), and numpy runs the same source on arrays whose last axis is the
batch (the batch driver: no numba, or complex states for complex-step derivatives).
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import numpy as np

from . import spatial, trig, vec3 as v3
from .jit import AVAILABLE as COMPILED, compiled, jitable
from .robot import PRISMATIC, Robot

_IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
_ZERO_6 = (v3.ZERO, v3.ZERO)

# scratch columns, per body i; spatial quantities with base-frame axes, about the body origin p_i
_POSE = 15            # pose[i]: rows of R (base <- body) 0..8; p_i 9..11; p_i - p_parent 12..14 (base frame)
_MOTION = 18          # motion[i]: S_i 0..5, Sdot_i 6..11, the body's velocity v_i 12..17 (each (w, v))
_COMPOSITE = 25       # composite[i], the subtree's: inertia m 0, h 1..3, I 4..9; with the Christoffel
                      # terms, its rate h_rate 10..12, I_rate 13..18, and its momentum kc 19..24


class CompositeConstants(NamedTuple):
    """The per-body constants the composite algorithms read, as arrays (cached per Robot)."""

    parent: np.ndarray         # (n,) int64, -1 for the base
    prismatic: np.ndarray      # (n,) bool
    matrices: np.ndarray       # (n, 4, 3, 3): R_parent_joint, R_parent_joint [z]x, R_parent_joint [z]x^2 (z the
                               # joint axis: R_parent_body = R_parent_joint (1 + sin [z]x + (1 - cos) [z]x^2)),
                               # I_body = I_c + m (|c|^2 1 - c c^T) (kg m^2, about the body origin, body frame)
    vectors: np.ndarray        # (n, 3, 3): p_parent_joint (m), R_parent_joint z, h_body = m c (kg m, body frame)
    mass: np.ndarray           # (n,) kg
    joint_offset: np.ndarray   # (n,) rad or m
    armature: np.ndarray       # (n,) G^2 Jm, kg m^2 or kg
    floating: bool             # the root link a free body: six more coordinates, first
    root_mass: float           # kg, the root link's (floating base)
    root_vectors: np.ndarray   # (1, 1, 3): h_root = m c, root frame
    root_matrices: np.ndarray  # (1, 1, 3, 3): the root link's rotational inertia about its origin, root frame


_CONSTANTS: "weakref.WeakKeyDictionary[Robot, CompositeConstants]" = weakref.WeakKeyDictionary()


def constants(robot: Robot) -> CompositeConstants:
    """The robot's CompositeConstants (cached: a Robot never changes)."""
    found = _CONSTANTS.get(robot)
    if found is None:
        contiguous = np.ascontiguousarray
        z = robot.axis
        zero = np.zeros(robot.n)
        z_cross = np.stack([np.stack([zero, -z[:, 2], z[:, 1]], -1), np.stack([z[:, 2], zero, -z[:, 0]], -1),
                            np.stack([-z[:, 1], z[:, 0], zero], -1)], -2)           # [z]x, (n, 3, 3)
        R_z = robot.R_parent_joint @ z_cross
        m, c = robot.mass, robot.com
        I_body = robot.inertia_com + m[:, None, None] * (np.einsum("ni,ni->n", c, c)[:, None, None] * np.eye(3)
                                                         - np.einsum("ni,nj->nij", c, c))
        m_root, c_root = robot.root_mass, robot.root_com
        I_root = robot.root_inertia_com + m_root * (c_root @ c_root * np.eye(3) - np.outer(c_root, c_root))
        found = _CONSTANTS[robot] = CompositeConstants(
            np.array(robot.parent, dtype=np.int64), robot.is_prismatic,
            contiguous(np.stack([robot.R_parent_joint, R_z, R_z @ z_cross, I_body], axis=1), dtype=float),
            contiguous(np.stack([robot.p_parent_joint, np.einsum("nij,nj->ni", robot.R_parent_joint, z),
                                 m[:, None] * c], axis=1), dtype=float),
            contiguous(robot.mass, dtype=float), contiguous(robot.joint_offset, dtype=float),
            contiguous(robot.reflected_motor_inertia, dtype=float), bool(robot.floating), float(m_root),
            contiguous((m_root * c_root).reshape(1, 1, 3), dtype=float), contiguous(I_root.reshape(1, 1, 3, 3),
                                                                                   dtype=float))
    return found


# -- array access, the same for one state's scalars and a batch's trailing axis -------

@jitable
def _get3(a, i, k):
    """(a[i, k], a[i, k + 1], a[i, k + 2]) as a 3-vector."""
    return (a[i, k], a[i, k + 1], a[i, k + 2])


@jitable
def _put3(a, i, k, v):
    """a[i, k..k + 2] = the 3-vector v."""
    a[i, k] = v[0]
    a[i, k + 1] = v[1]
    a[i, k + 2] = v[2]


@jitable
def _add3(a, i, k, v):
    """a[i, k..k + 2] += the 3-vector v."""
    a[i, k] = a[i, k] + v[0]
    a[i, k + 1] = a[i, k + 1] + v[1]
    a[i, k + 2] = a[i, k + 2] + v[2]


@jitable
def _get6(a, i, k):
    """A motion or force stored at a[i, k..k + 5]."""
    return (_get3(a, i, k), _get3(a, i, k + 3))


@jitable
def _put6(a, i, k, x):
    _put3(a, i, k, x[0])
    _put3(a, i, k + 3, x[1])


@jitable
def _sym(a, i, k):
    """A symmetric 3x3 matrix stored as its six entries at a[i, k..k + 5]."""
    return (a[i, k], a[i, k + 1], a[i, k + 2], a[i, k + 3], a[i, k + 4], a[i, k + 5])


@jitable
def _put_sym(a, i, k, s):
    """a[i, k..k + 5] = the six entries of a symmetric 3x3 matrix."""
    for e in range(6):
        a[i, k + e] = s[e]


@jitable
def _add_sym(a, i, k, s):
    """a[i, k..k + 5] += the six entries of a symmetric 3x3 matrix."""
    for e in range(6):
        a[i, k + e] = a[i, k + e] + s[e]


@jitable
def _constant_matrix(m, i, k):
    """m[i, k], a 3x3 matrix of an (n, K, 3, 3) array, as three row 3-vectors."""
    return ((m[i, k, 0, 0], m[i, k, 0, 1], m[i, k, 0, 2]), (m[i, k, 1, 0], m[i, k, 1, 1], m[i, k, 1, 2]),
            (m[i, k, 2, 0], m[i, k, 2, 1], m[i, k, 2, 2]))


@jitable
def _constant_vector(m, i, k):
    """m[i, k], a 3-vector of an (n, K, 3) array."""
    return (m[i, k, 0], m[i, k, 1], m[i, k, 2])


@jitable
def _rodrigues_row(R_row, A_row, B_row, s, versine):
    """A row of R_parent_joint Rot(z, theta) from the rows of R_parent_joint, A = R_parent_joint [z]x
    and B = R_parent_joint [z]x^2: R + sin A + (1 - cos) B."""
    return v3.add(R_row, v3.add(v3.scale(s, A_row), v3.scale(versine, B_row)))


# -- the algorithm, one state (or a batch on the trailing axis) ----------------------

@jitable
def _root_axis(a):
    """The free root's coordinate a (0..5: linear x, y, z, angular x, y, z) as a unit motion
    at the root origin, root axes, (w, v)."""
    e = (1.0 if a % 3 == 0 else 0.0, 1.0 if a % 3 == 1 else 0.0, 1.0 if a % 3 == 2 else 0.0)
    return (v3.ZERO, e) if a < 3 else (e, v3.ZERO)


@jitable
def _terms(parent, prismatic, matrices, vectors, mass, joint_offset, armature, floating, root_mass, root_vectors,
           root_matrices, q, sin_theta, cos_theta, qd, v_root, want_m, want_c, M, C, pose, motion, composite):
    """M(q) (if want_m) and the Christoffel C(q, qd) (if want_c) of one state, into M, C (nv, nv).

    q, qd: the joints' state, indexed q[i] (rad or m, per second); sin_theta, cos_theta: the
    sine and cosine of q + joint_offset (``nedyn.trig``, computed for the batch beforehand,
    vectorised); v_root: a floating root's body twist (v, w), indexed v_root[a] (unused for
    a fixed base); pose (n, 15), motion (n, 18), composite (n + 1, 25): scratch (row n the
    root's). M in kg m^2 (kg, kg m), C in kg m^2 / s (and so on); a floating root's six
    coordinates come first.

    Spatial quantities of body i: base-frame axes, about the body origin p_i
    (``nedyn.spatial``). A floating root is a six-degree-of-freedom joint at the base
    origin, its axes fixed in the root body (so Sdot = v_root x S); the base frame is the
    inertial frame that coincides with the root frame at this instant (M and C do not
    depend on the root's pose).
    """
    n = parent.shape[0]
    base = 6 if floating else 0
    v_base = _ZERO_6
    if floating:
        v_base = ((v_root[3], v_root[4], v_root[5]), (v_root[0], v_root[1], v_root[2]))
    # forward pass, base to leaves: poses, motion subspaces, velocities, body inertias
    for i in range(n):
        p = parent[i]
        if p < 0:
            R_base_parent, origin_parent, v_parent = _IDENTITY, v3.ZERO, v_base
        else:
            R_base_parent = (_get3(pose, p, 0), _get3(pose, p, 3), _get3(pose, p, 6))
            origin_parent, v_parent = _get3(pose, p, 9), _get6(motion, p, 12)
        z = v3.matvec(R_base_parent, _constant_vector(vectors, i, 1))          # the joint axis, base frame
        offset = v3.matvec(R_base_parent, _constant_vector(vectors, i, 0))     # p_i - p_parent
        theta = q[i] + joint_offset[i]
        R_parent_body = _constant_matrix(matrices, i, 0)
        if prismatic[i]:
            offset = v3.add(offset, v3.scale(theta, z))
            S = (v3.ZERO, z)
        else:                       # R_parent_joint Rot(z, theta), Rodrigues: 1 + sin [z]x + (1 - cos) [z]x^2
            s, versine = sin_theta[i], 1.0 - cos_theta[i]
            A, B = _constant_matrix(matrices, i, 1), _constant_matrix(matrices, i, 2)
            R_parent_body = (_rodrigues_row(R_parent_body[0], A[0], B[0], s, versine),
                             _rodrigues_row(R_parent_body[1], A[1], B[1], s, versine),
                             _rodrigues_row(R_parent_body[2], A[2], B[2], s, versine))
            S = (z, v3.ZERO)        # the axis passes through p_i
        R_base_body = (v3.matTvec(R_parent_body, R_base_parent[0]), v3.matTvec(R_parent_body, R_base_parent[1]),
                       v3.matTvec(R_parent_body, R_base_parent[2]))
        for r in range(3):
            _put3(pose, i, 3 * r, R_base_body[r])
        _put3(pose, i, 9, v3.add(origin_parent, offset))
        _put3(pose, i, 12, offset)
        _put6(motion, i, 0, S)
        h, I = spatial.rotated_inertia(R_base_body, _constant_vector(vectors, i, 2), _constant_matrix(matrices, i, 3))
        composite[i, 0] = mass[i]
        _put3(composite, i, 1, h)
        _put_sym(composite, i, 4, I)
        if want_c:
            v_parent = spatial.motion_at(v_parent, offset)               # the parent's motion, at p_i
            v = spatial.add(v_parent, spatial.scale(qd[i], S))
            _put6(motion, i, 6, spatial.cross_motion(v_parent, S))     # Sdot = v_parent x S = v x S
            _put6(motion, i, 12, v)
            h_rate, I_rate = spatial.rate(mass[i], h, I, v)
            _put3(composite, i, 10, h_rate)
            _put_sym(composite, i, 13, I_rate)
            _put6(composite, i, 19, spatial.inertia_times(mass[i], h, I, v))
    if floating:                    # the root's own inertia, into row n, where the bodies hanging from it add theirs
        h, I = spatial.rotated_inertia(_IDENTITY, _constant_vector(root_vectors, 0, 0),
                                       _constant_matrix(root_matrices, 0, 0))
        composite[n, 0] = root_mass
        _put3(composite, n, 1, h)
        _put_sym(composite, n, 4, I)
        if want_c:
            h_rate, I_rate = spatial.rate(root_mass, h, I, v_base)
            _put3(composite, n, 10, h_rate)
            _put_sym(composite, n, 13, I_rate)
            _put6(composite, n, 19, spatial.inertia_times(root_mass, h, I, v_base))
    # backward pass, leaves to base: each body's subtree is complete when it is reached
    if want_m:
        M[:, :] = 0.0
    if want_c:
        C[:, :] = 0.0
    for i in range(n - 1, -1, -1):
        m, h, I = composite[i, 0], _get3(composite, i, 1), _sym(composite, i, 4)
        S = _get6(motion, i, 0)
        G = spatial.inertia_times(m, h, I, S)                # Ic_i S_i
        ii = i + base
        if want_m:
            M[ii, ii] = spatial.dot(S, G) + armature[i]
        H, F = _ZERO_6, _ZERO_6
        if want_c:
            h_rate, I_rate, momentum = _get3(composite, i, 10), _sym(composite, i, 13), _get6(composite, i, 19)
            P = spatial.scale(0.5, spatial.rate_times(h_rate, I_rate, S))
            X = spatial.scale(0.5, spatial.cross_force(S, momentum))
            H = spatial.add(P, spatial.scale(-1.0, X))       # Bc_i^T S_i
            F = spatial.add(spatial.inertia_times(m, h, I, _get6(motion, i, 6)), spatial.add(P, X))  # Ic Sdot + Bc S
            C[ii, ii] = spatial.dot(S, F)
        origin = _get3(pose, i, 9)
        j = parent[i]
        while j >= 0:               # the ancestors j of i: their S_j (and Sdot_j) at p_i
            d = v3.add(origin, v3.scale(-1.0, _get3(pose, j, 9)))
            S_j = spatial.motion_at(_get6(motion, j, 0), d)
            jj = j + base
            if want_m:
                M[ii, jj] = spatial.dot(S_j, G)
                M[jj, ii] = M[ii, jj]
            if want_c:
                C[ii, jj] = spatial.dot(spatial.motion_at(_get6(motion, j, 6), d), G) + spatial.dot(S_j, H)
                C[jj, ii] = spatial.dot(S_j, F)
            j = parent[j]
        for a in range(base):       # a floating root, the ancestor of every body: its six axes at p_i
            S_a = _root_axis(a)
            S_j = spatial.motion_at(S_a, origin)
            if want_m:
                M[ii, a] = spatial.dot(S_j, G)
                M[a, ii] = M[ii, a]
            if want_c:
                Sdot_j = spatial.motion_at(spatial.cross_motion(v_base, S_a), origin)
                C[ii, a] = spatial.dot(Sdot_j, G) + spatial.dot(S_j, H)
                C[a, ii] = spatial.dot(S_j, F)
        p = parent[i]
        if p < 0 and floating:
            p = n                   # the root's row of composite
        if p >= 0:                  # the subtree of i joins its parent's, moved from p_i to p_parent
            offset = _get3(pose, i, 12)
            h_p, I_p = spatial.inertia_at(m, h, I, offset)
            composite[p, 0] = composite[p, 0] + m
            _add3(composite, p, 1, h_p)
            _add_sym(composite, p, 4, I_p)
            if want_c:
                _add3(composite, p, 10, h_rate)
                _add_sym(composite, p, 13, spatial.inertia_at(0.0, h_rate, I_rate, offset)[1])
                momentum_p = spatial.force_at(momentum, offset)
                _add3(composite, p, 19, momentum_p[0])
                _add3(composite, p, 22, momentum_p[1])
    if floating:                    # the root's block: the whole robot's composite inertia, about the root origin
        m, h, I = composite[n, 0], _get3(composite, n, 1), _sym(composite, n, 4)
        for a in range(6):
            S_a = _root_axis(a)
            G = spatial.inertia_times(m, h, I, S_a)
            if want_m:
                for b in range(6):
                    M[b, a] = spatial.dot(_root_axis(b), G)
            if want_c:              # C_ba = S_b . (Ic Sdot_a + Bc S_a), Sdot_a = v_root x S_a
                h_rate, I_rate, momentum = _get3(composite, n, 10), _sym(composite, n, 13), _get6(composite, n, 19)
                P = spatial.scale(0.5, spatial.rate_times(h_rate, I_rate, S_a))
                X = spatial.scale(0.5, spatial.cross_force(S_a, momentum))
                F = spatial.add(spatial.inertia_times(m, h, I, spatial.cross_motion(v_base, S_a)), spatial.add(P, X))
                for b in range(6):
                    C[b, a] = spatial.dot(_root_axis(b), F)


@jitable
def factor(parent, M):
    """Featherstone's LTL factorisation in place: M (n, n) symmetric becomes L, lower
    triangular with M's tree sparsity, M = L^T L (the upper triangle is left as it was).

    Returns True if a pivot was not positive (M not positive definite; the entries are
    then not finite). A NaN pivot is not flagged: NaN states give NaN accelerations.
    Divisions are np.divide, which gives inf or nan on a zero pivot in both drivers
    (numba's ``/`` would raise ZeroDivisionError).
    """
    n = parent.shape[0]
    failed = False
    for k in range(n - 1, -1, -1):
        failed = failed | (M[k, k].real <= 0.0)
        d = np.sqrt(M[k, k])
        M[k, k] = d
        i = parent[k]
        while i >= 0:
            M[k, i] = np.divide(M[k, i], d)
            i = parent[i]
        i = parent[k]
        while i >= 0:
            L_ki = M[k, i]
            j = i
            while j >= 0:
                M[i, j] = M[i, j] - L_ki * M[k, j]
                j = parent[j]
            i = parent[i]
    return failed


@jitable
def solve(parent, L, b, x):
    """x = (L^T L)^-1 b, L from ``factor``; b (n,) is overwritten."""
    n = parent.shape[0]
    for i in range(n - 1, -1, -1):       # L^T y = b, y into b
        b[i] = np.divide(b[i], L[i, i])
        j = parent[i]
        while j >= 0:
            b[j] = b[j] - L[i, j] * b[i]
            j = parent[j]
    for i in range(n):                   # L x = y
        y = b[i]
        j = parent[i]
        while j >= 0:
            y = y - L[i, j] * x[j]
            j = parent[j]
        x[i] = np.divide(y, L[i, i])


# -- drivers ------------------------------------------------------------------------

def _compiled_path(*arrays) -> bool:
    """True if the compiled driver takes these arrays: numba is there and they are float64."""
    return COMPILED and all(a.dtype == np.float64 for a in arrays)


def _scratch(n: int, batch: tuple, dtype) -> tuple:
    """The scratch arrays of ``_terms`` (pose, motion, composite), with the batch axes last."""
    return (np.empty((n, _POSE) + batch, dtype), np.empty((n, _MOTION) + batch, dtype),
            np.empty((n + 1, _COMPOSITE) + batch, dtype))


def _batch_terms(c: CompositeConstants, q, qd, want_m: bool, want_c: bool):
    """The batch driver: ``_terms`` once, on arrays whose last axis is the batch.

    q (B, nq), qd (B, nv): the robot's coordinates (a floating root's first)."""
    B, n = q.shape[0], c.parent.shape[0]
    nv = n + 6 if c.floating else n
    dtype = np.result_type(q, qd, float)
    M = np.empty((B, nv, nv) if want_m else (1, nv, nv), dtype)
    C = np.empty((B, nv, nv) if want_c else (1, nv, nv), dtype)
    q_joint, qd_joint = q[:, q.shape[1] - n:].T, qd[:, qd.shape[1] - n:].T
    sin_theta, cos_theta = trig.sincos(q_joint + c.joint_offset[:, None])
    _terms(*c, q_joint, sin_theta, cos_theta, qd_joint, qd[:, :6].T, want_m, want_c, M.transpose(1, 2, 0),
           C.transpose(1, 2, 0), *_scratch(n, (B,), dtype))
    return M, C


@jitable(inline=True)
def _joint_sincos(Q, joint_offset):
    """sin and cos of Q + joint_offset, shape (B, n) each, in one vectorised pass (compiled code)."""
    theta = Q + joint_offset
    SIN, COS = np.empty_like(theta), np.empty_like(theta)
    trig.sincos_into(theta.ravel(), SIN.ravel(), COS.ravel())
    return SIN, COS


if COMPILED:
    @compiled(v3, spatial, trig)
    def _terms_over_states(parent, prismatic, matrices, vectors, mass, joint_offset, armature, floating, root_mass,
                           root_vectors, root_matrices, Q, QD, want_m, want_c, M, C):
        """The compiled driver: ``_terms`` on scalars, one state after the other; Q (B, nq),
        QD (B, nv), a floating root's coordinates first."""
        B, n = Q.shape[0], parent.shape[0]
        pose, motion, composite = np.empty((n, _POSE)), np.empty((n, _MOTION)), np.empty((n + 1, _COMPOSITE))
        Q_joint, QD_joint = Q[:, Q.shape[1] - n:], QD[:, QD.shape[1] - n:]
        SIN, COS = _joint_sincos(Q_joint, joint_offset)
        for k in range(B):
            _terms(parent, prismatic, matrices, vectors, mass, joint_offset, armature, floating, root_mass,
                   root_vectors, root_matrices, Q_joint[k], SIN[k], COS[k], QD_joint[k], QD[k],
                   want_m, want_c, M[k] if want_m else M[0], C[k] if want_c else C[0], pose, motion, composite)

    @compiled(v3, spatial, trig)
    def _accel_over_states(parent, prismatic, matrices, vectors, mass, joint_offset, armature, floating, root_mass,
                           root_vectors, root_matrices, coordinate_parent, Q, RHS, out, failed):
        """The compiled forward dynamics: M by ``_terms``, ``factor``, ``solve``, state by state."""
        B, n, nv = Q.shape[0], parent.shape[0], RHS.shape[1]
        pose, motion, composite = np.empty((n, _POSE)), np.empty((n, _MOTION)), np.empty((n + 1, _COMPOSITE))
        M, b = np.empty((nv, nv)), np.empty(nv)
        Q_joint = Q[:, Q.shape[1] - n:]
        SIN, COS = _joint_sincos(Q_joint, joint_offset)
        for k in range(B):
            _terms(parent, prismatic, matrices, vectors, mass, joint_offset, armature, floating, root_mass,
                   root_vectors, root_matrices, Q_joint[k], SIN[k], COS[k], Q_joint[k], Q[k], True, False, M, M,
                   pose, motion, composite)
            failed[k] = factor(coordinate_parent, M)
            b[:] = RHS[k]
            solve(coordinate_parent, M, b, out[k])


_COORDINATE_PARENTS: "weakref.WeakKeyDictionary[Robot, np.ndarray]" = weakref.WeakKeyDictionary()


def coordinate_parent(robot: Robot) -> np.ndarray:
    """The parent of each of the nv coordinates, for the LTL factorisation: the joints'
    tree; a floating root's six coordinates as a chain before them (its 6 x 6 block is
    dense), the joints on the root hanging from its last (cached)."""
    found = _COORDINATE_PARENTS.get(robot)
    if found is None:
        parent = np.array(robot.parent, dtype=np.int64)
        if robot.floating:
            parent = np.concatenate([np.arange(-1, 5), np.where(parent < 0, 5, parent + 6)])
        found = _COORDINATE_PARENTS[robot] = parent
    return found


def mass_matrix(robot: Robot, q: np.ndarray) -> np.ndarray:
    """M(q) by the composite-rigid-body algorithm, with G^2 Jm on the diagonal.

    q: shape (B, nq), float64 (compiled driver) or complex128 (batch driver; complex-step
    derivatives). Returns M, shape (B, nv, nv), kg m^2 (kg m, kg), symmetric.
    """
    c = constants(robot)
    if _compiled_path(q):
        M = np.empty((q.shape[0], robot.nv, robot.nv))
        q = np.ascontiguousarray(q)
        _terms_over_states(*c, q, q, True, False, M, np.empty((1, robot.nv, robot.nv)))
        return M
    return _batch_terms(c, q, q, True, False)[0]


def christoffel_matrix(robot: Robot, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The Christoffel C(q, qd) (C_ij = sum_k Gamma_ijk qd_k, C qd = c, Mdot = C + C^T),
    from composite inertias, their rates and momenta (module docstring); with a floating
    base, Pinocchio's computeCoriolisMatrix (the same sum, the root's axes fixed in the
    root body: C v = c and Mdot - 2C skew, Mdot along the joints).

    q, qd: shape (B, nq) and (B, nv), float64 or complex128. Returns C, shape (B, nv, nv),
    N m s/rad (or the matching units of prismatic joints); rigid-body part (motor inertia
    is constant).
    """
    c = constants(robot)
    if _compiled_path(q, qd):
        C = np.empty((q.shape[0], robot.nv, robot.nv))
        _terms_over_states(*c, np.ascontiguousarray(q), np.ascontiguousarray(qd), False, True,
                           np.empty((1, robot.nv, robot.nv)), C)
        return C
    return _batch_terms(c, q, qd, False, True)[1]


def solve_inertia(robot: Robot, q: np.ndarray, rhs: np.ndarray) -> tuple:
    """x = M(q)^-1 rhs through CRBA and the sparse LTL factorisation, state by state.

    q (B, nq), rhs (B, nv): float64 or complex128 (rhs in N m or N). Returns (x, failed):
    x shape (B, nv) (rad/s^2 or m/s^2 when rhs = u - n), failed shape (B,) bool, True
    where M(q) is not positive definite (x is then not finite there).
    """
    c = constants(robot)
    parent = coordinate_parent(robot)
    B, nv = rhs.shape
    if _compiled_path(q, rhs):
        x, failed = np.empty((B, nv)), np.empty(B, dtype=np.bool_)
        _accel_over_states(*c, parent, np.ascontiguousarray(q), np.ascontiguousarray(rhs), x, failed)
        return x, failed
    dtype = np.result_type(q, rhs, float)
    with np.errstate(all="ignore"):          # a failed pivot is reported through failed
        M = _batch_terms(c, q, q, True, False)[0].transpose(1, 2, 0)
        failed = np.asarray(factor(parent, M)) | np.zeros(B, dtype=bool)
        x = np.empty((B, nv), dtype)
        solve(parent, M, rhs.T.astype(dtype), x.T)
    return x, failed
