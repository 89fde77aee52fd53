"""An Euler-Lagrange reference engine: the dynamics by the energy method, written
independently of nedyn's Newton-Euler code (it imports numpy, tomllib and, from the
project, only ``reference.base``, ``reference.dh_text`` (the DH file's rows), ``nedyn.quantities``
and the type ``nedyn.dh.DHTable``).

What it computes, and how:

- the world pose of every body by its own forward kinematics (homogeneous 4x4
  transforms, complex-safe: q may be complex);
- each body's Jacobians in world axes, J_v of its centre of mass and J_w of its
  rotation, with a column only for the joints on its path to the base (a tree's
  branches do not move each other): z_j x (p_c - o_j) and z_j for a revolute joint,
  z_j and 0 for a prismatic one, z_j and o_j the joint's world axis and a point on it;
- the mass matrix from the kinetic energy, M = sum_i m_i J_v,i^T J_v,i +
  J_w,i^T R_i I_i R_i^T J_w,i + diag(G^2 Jm) (the reflected motor inertia, as Corke's
  toolbox);
- gravity from the potential V = -sum_i m_i g0 . p_c,i: g = -sum_i m_i J_v,i^T g0, g0
  the world gravity;
- the Christoffel matrix C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) qd_i,
  summed over i before differentiating: C = 1/2 (Mdot + K - K^T), Mdot = dM/dq . qd and
  K = d(M qd)/dq (K_kj = sum_i dM_ki/dq_j qd_i, K_jk = sum_i dM_ij/dq_k qd_i), both by
  complex step, Im f(q + i h dq) / h with h = 1e-20: no subtractive cancellation, exact
  to rounding. That is one complex M (for Mdot) and n complex M qd per state, M qd
  summed over the Jacobians' nonzero columns only (one per body and joint on its path),
  instead of n full dM/dq_i (O(n^4)): the 101-joint tiago_dual takes 50 ms a state;
- c = C qd, u = M qdd + c + g, and (``Instance``'s own) p = M qd, qdd = solve(M, u - c - g)
  (nan where M(q) is exactly singular: forward dynamics is undefined there).

M and g are cached per q, C per (q, qd): the harness asks every quantity at the same
states.

Modes and what they witness:

- ``native`` (parsing and dynamics): a DH robot's table is read by the engine itself,
  from the file (tomllib, not nedyn's reader) or, for a robot built in code, from its
  DHTable (then no independent reading). The link transforms are the DH matrices in
  closed form: standard A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), joint i turning
  about z of link frame i-1; modified A_i = Rx(alpha) Tx(a) Rz(theta_i) Tz(d_i) with the
  row's own a and alpha (those of the previous link, as nedyn documents), joint i
  turning about z of link frame i. theta_i = theta + q_i + offset_i (revolute) or d_i =
  d + q_i + offset_i (prismatic); mass, com and inertia (about the com) in link frame i.
  The base pose and the world gravity are the Robot's, as for the toolbox. A URDF robot
  is Unsupported: the engine reads DH tables only.
- ``canonical`` (dynamics): any robot, from the Robot's arrays (parent, joint
  placements, axes, offsets, inertial parameters in the body frames, base, gravity,
  motor inertia, gear ratio); it shares nedyn's reading of the file. A floating base is
  six more coordinates, a local chart of the base pose (three translations along the
  root frame's axes, then rotations Rx Ry Rz), in which the energy method holds as for
  any tree; at the chart's origin its rates are the root's body twist, and the chart's
  answers are mapped to the body twist's coordinates (``FloatingLagrangeInstance``).

Limits: no friction (answers are compared with ``robot.without_friction()``). Mimic
joints are independent joints, as nedyn loads them (``Robot.mimic`` only records the
coupling): nothing to reproduce. A robot nedyn stripped of its motor inertia
(``rigid_body``) while its own reading of the file has some is stripped here alike.
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np

from nedyn.dh import DHTable

from .base import DYNAMICS, DYNAMICS_QUANTITIES, PARSING, Engine, Instance, Unsupported
from .dh_text import dh_rows, has_dh_table

#: the complex step: Im f(x + i H dx) / H is f'(x) dx to rounding
H = 1e-20
#: complex configurations evaluated at once: about this many Jacobian entries per chunk
CHUNK_ENTRIES = 400_000
#: states kept in each cache (the harness samples about 30)
CACHE_STATES = 256


# -- the model: a kinematic tree and its inertial parameters ------------------------------


@dataclasses.dataclass(frozen=True)
class _Model:
    """What the energy method needs: ``frames(q)`` gives, for configurations q (B, n),
    real or complex, the world pose of each body's inertial frame (B, n, 4, 4) and each
    joint's world axis and a point on it (B, n, 3) each; the inertial parameters in those
    frames; which joints move which body; the reflected motor inertias and the gravity."""

    frames: object
    #: (bodies, joints) of the (body, joint) pairs where joint j is on body b's path to the
    #: base, sorted by body: the Jacobians' only nonzero columns
    pairs: tuple
    #: how to sum over pairs (``np.add.reduceat``): where each body's pairs start, where each
    #: joint's start once reordered by ``order``, and ``order``
    sums: tuple
    #: the products of two columns of one body's Jacobian, which make up M: the pairs (p1,
    #: p2) of each product, sorted by the entry of M they go into, where each entry's
    #: products start, and the entries (flat indices of M) that have any
    squares: tuple
    prismatic: np.ndarray      # (n,) bool
    mass: np.ndarray           # (n,)
    com: np.ndarray            # (n, 3) in the body's frame
    inertia: np.ndarray        # (n, 3, 3) about the com, in the body's frame
    reflected: np.ndarray      # (n,) G^2 Jm
    gravity: np.ndarray        # (3,) world


def _ancestry(parent) -> tuple:
    """The (body, joint) pairs of a tree, joint on the body's path to the base, sorted by
    body, how to sum over them (``_Model.sums``) and their products (``_Model.squares``)."""
    pairs = []
    for b in range(len(parent)):
        j, path = b, []
        while j >= 0:
            path.append(j)
            j = parent[j]
        pairs += [(b, j) for j in sorted(path)]
    body, joint = (np.array(x) for x in zip(*pairs))
    order = np.argsort(joint, kind="stable")
    n = len(parent)
    by_body = np.searchsorted(body, np.arange(n))
    ends = np.append(by_body[1:], len(body))
    p1 = np.concatenate([np.repeat(np.arange(a, b), b - a) for a, b in zip(by_body, ends)])
    p2 = np.concatenate([np.tile(np.arange(a, b), b - a) for a, b in zip(by_body, ends)])
    entry = joint[p1] * n + joint[p2]
    by_entry = np.argsort(entry, kind="stable")
    entries, starts = np.unique(entry[by_entry], return_index=True)
    return ((body, joint), (by_body, np.searchsorted(joint[order], np.arange(n)), order),
            (p1[by_entry], p2[by_entry], starts, entries))


# DH tables, read by the engine itself


def _dh_matrices(convention: str, theta, d, a, alpha):
    """The DH link transforms (B, n, 4, 4) in closed form: theta and d (B, n), real or
    complex; a and alpha (n,)."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.broadcast_to(np.cos(alpha), ct.shape), np.broadcast_to(np.sin(alpha), ct.shape)
    A = np.zeros(ct.shape + (4, 4), dtype=np.result_type(theta, d, float))
    if convention == "standard":        # Rz(theta) Tz(d) Tx(a) Rx(alpha)
        A[..., 0, :] = np.stack([ct, -st * ca, st * sa, a * ct], -1)
        A[..., 1, :] = np.stack([st, ct * ca, -ct * sa, a * st], -1)
        A[..., 2, 1], A[..., 2, 2], A[..., 2, 3] = sa, ca, d
    elif convention == "modified":      # Rx(alpha) Tx(a) Rz(theta) Tz(d)
        A[..., 0, 0], A[..., 0, 1], A[..., 0, 3] = ct, -st, a
        A[..., 1, :] = np.stack([st * ca, ct * ca, -sa, -sa * d], -1)
        A[..., 2, :] = np.stack([st * sa, ct * sa, ca, ca * d], -1)
    else:
        raise Unsupported(f"unknown DH convention {convention!r}")
    A[..., 3, 3] = 1.0
    return A


def _dh_model(robot) -> _Model:
    convention, rows, from_file = dh_rows(robot)
    n = len(rows)
    if n != robot.n:
        where = robot.path if from_file else "its DH table"
        raise Unsupported(f"the Euler-Lagrange witness reads {n} joints in {where}, nedyn {robot.n}")
    prismatic = np.array([row["type"] == "prismatic" for row in rows])
    theta0 = np.array([float(row.get("theta", 0.0)) for row in rows])
    d0 = np.array([float(row.get("d", 0.0)) for row in rows])
    offset = np.array([float(row.get("offset", 0.0)) for row in rows])
    a = np.array([float(row["a"]) for row in rows])
    alpha = np.array([float(row["alpha"]) for row in rows])
    base = np.array(robot.base, dtype=float)

    def frames(q):
        variable = q + offset
        theta = theta0 + np.where(prismatic, 0 * variable, variable)   # theta + q + offset (revolute)
        d = d0 + np.where(prismatic, variable, 0 * variable)           # d + q + offset (prismatic)
        A = _dh_matrices(convention, theta, d, a, alpha)
        T = np.empty_like(A)
        previous = np.broadcast_to(base, A[:, 0].shape)
        for i in range(n):
            T[:, i] = previous = previous @ A[:, i]
        # the joints' axes: z of link frame i-1 (standard) or of link frame i (modified)
        if convention == "standard":
            axis_frames = np.concatenate([np.broadcast_to(base, A[:, :1].shape), T[:, :-1]], axis=1)
        else:
            axis_frames = T
        return T, axis_frames[..., :3, 2], axis_frames[..., :3, 3]

    motor = np.array([float(row.get("motor_inertia", 0.0)) for row in rows])
    gear = np.array([float(row.get("gear_ratio", 1.0)) for row in rows])
    table = robot.description
    if (from_file and not np.any(robot.motor_inertia) and isinstance(table, DHTable)
            and any(j.motor_inertia for j in table.joints)):
        motor = np.zeros(n)        # nedyn read motor inertias, and this robot was stripped of them
    return _Model(frames, *_ancestry(tuple(range(-1, n - 1))), prismatic,
                  np.array([float(row["mass"]) for row in rows]),
                  np.array([row["com"] for row in rows], dtype=float),
                  np.array([row["inertia"] for row in rows], dtype=float),
                  gear ** 2 * motor, np.array(robot.gravity, dtype=float))


# any robot, from nedyn's Robot


def _robot_model(robot) -> _Model:
    n = robot.n
    placement = np.zeros((n, 4, 4))
    placement[:, :3, :3], placement[:, :3, 3], placement[:, 3, 3] = robot.R_parent_joint, robot.p_parent_joint, 1.0
    u = np.array(robot.axis, dtype=float)
    offset = np.array(robot.joint_offset, dtype=float)
    prismatic = np.array([t == "prismatic" for t in robot.joint_types])
    base = np.array(robot.base, dtype=float)
    # rotation by t about the unit vector u: cos t I + sin t [u]x + (1 - cos t) u u^T
    zero = np.zeros(n)
    skew = np.stack([np.stack([zero, -u[:, 2], u[:, 1]], -1), np.stack([u[:, 2], zero, -u[:, 0]], -1),
                     np.stack([-u[:, 1], u[:, 0], zero], -1)], -2)
    outer = u[:, :, None] * u[:, None, :]
    # bodies by depth in the tree: each level's frames from the level above at once; index n is the base
    parent = np.array([p if p >= 0 else n for p in robot.parent])
    depth = np.zeros(n, dtype=int)
    for i in range(n):
        depth[i] = 0 if parent[i] == n else depth[parent[i]] + 1
    levels = [np.flatnonzero(depth == k) for k in range(depth.max() + 1)]

    def frames(q):
        B = q.shape[0]
        t = (q + offset)[..., None, None]                              # (B, n, 1, 1)
        revolute = np.cos(t) * np.eye(3) + np.sin(t) * skew + (1 - np.cos(t)) * outer
        motion = np.zeros((B, n, 4, 4), dtype=revolute.dtype)
        motion[..., :3, :3] = np.where(prismatic[:, None, None], np.eye(3), revolute)
        motion[..., :3, 3] = np.where(prismatic[:, None], t[..., 0] * u, 0.0)
        motion[..., 3, 3] = 1.0
        local = placement @ motion                                    # parent body -> body
        T = np.empty((B, n + 1, 4, 4), dtype=motion.dtype)
        T[:, n] = base
        for level in levels:
            T[:, level] = T[:, parent[level]] @ local[:, level]
        joint = T[:, parent] @ placement                              # the joint frames, before the motion
        return T[:, :n], np.einsum("bkij,kj->bki", joint[..., :3, :3], u), joint[..., :3, 3]

    return _Model(frames, *_ancestry(tuple(robot.parent)), prismatic, np.array(robot.mass, dtype=float),
                  np.array(robot.com, dtype=float), np.array(robot.inertia_com, dtype=float),
                  np.array(robot.reflected_motor_inertia, dtype=float), np.array(robot.gravity, dtype=float))


class _Arrays:
    """Named arrays, read as a Robot's by ``_robot_model``."""

    def __init__(self, **arrays):
        self.__dict__.update(arrays)


def _chart_robot(robot):
    """A floating robot as a fixed-base tree in a local chart of its base pose: three
    prismatic joints along the axes of the root frame's current pose, then three revolute
    joints about x, y', z'' (R = Rx Ry Rz), then the root link's body and the robot's
    joints. At the chart's origin its coordinates' rates are the root's body twist (v, w)
    (``FloatingLagrangeInstance``). The arrays ``_robot_model`` reads, base at the
    identity (the instance turns gravity into the root's frame)."""
    n = robot.n
    eye = np.eye(3)
    chart_parent = [-1, 0, 1, 2, 3, 4]
    parent = chart_parent + [5 if p < 0 else p + 6 for p in robot.parent]
    zeros3 = np.zeros((6, 3))
    masses = np.r_[np.zeros(5), robot.root_mass]
    coms = np.vstack([np.zeros((5, 3)), robot.root_com])
    inertias = np.concatenate([np.zeros((5, 3, 3)), [robot.root_inertia_com]])
    return _Arrays(
        n=n + 6, parent=tuple(parent), joint_types=("prismatic",) * 3 + ("revolute",) * 3 + tuple(robot.joint_types),
        R_parent_joint=np.concatenate([np.tile(eye, (6, 1, 1)), robot.R_parent_joint]),
        p_parent_joint=np.concatenate([zeros3, robot.p_parent_joint]),
        axis=np.concatenate([eye, eye, robot.axis]), joint_offset=np.r_[np.zeros(6), robot.joint_offset],
        base=np.eye(4), mass=np.r_[masses, robot.mass], com=np.concatenate([coms, robot.com]),
        inertia_com=np.concatenate([inertias, robot.inertia_com]),
        reflected_motor_inertia=np.r_[np.zeros(6), robot.reflected_motor_inertia], gravity=np.array(robot.gravity))


def _quaternion_rotation(x, y, z, w) -> np.ndarray:
    """The rotation of a unit quaternion, scalar last (the engine's own, not nedyn's)."""
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


# -- the energy method ----------------------------------------------------------------------


def _jacobians(model: _Model, q):
    """The Jacobian columns of every body at configurations q (B, n), in world axes, one
    per (body, joint) pair of ``model.pairs`` (the joints on the body's path to the base):
    J_v of the body's centre of mass and J_w, each (B, pairs, 3); and the world inertias
    R I R^T (B, bodies, 3, 3)."""
    T, z, o = model.frames(q)
    R = T[..., :3, :3]
    pc = np.einsum("bkij,kj->bki", R, model.com) + T[..., :3, 3]
    body, joint = model.pairs
    # column j of body k: z_j x (p_c,k - o_j) for a revolute joint j, z_j for a prismatic one
    lever, zj = pc[:, body] - o[:, joint], z[:, joint]                  # (B, pairs, 3)
    cross = np.stack([zj[..., 1] * lever[..., 2] - zj[..., 2] * lever[..., 1],
                      zj[..., 2] * lever[..., 0] - zj[..., 0] * lever[..., 2],
                      zj[..., 0] * lever[..., 1] - zj[..., 1] * lever[..., 0]], axis=-1)
    prismatic = model.prismatic[joint][None, :, None]
    Jv = np.where(prismatic, zj, cross)
    Jw = np.where(prismatic, 0.0, zj)
    I_world = R @ model.inertia @ np.swapaxes(R, -1, -2)
    return Jv, Jw, I_world


def _mass_matrices(model: _Model, Jv, Jw, I_world):
    """M (B, n, n): the kinetic energy's quadratic form, sum over the bodies k of m_k J_v,k^T
    J_v,k + J_w,k^T I_k J_w,k, from the products of the columns of each body's Jacobians
    (``_Model.squares``: entries of M no body shares stay zero)."""
    body = model.pairs[0]
    p1, p2, starts, entries = model.squares
    spin = np.einsum("bpij,bpj->bpi", I_world[:, body], Jw)                # I_k J_w,k column by column
    products = (model.mass[body[p1]] * np.einsum("bpi,bpi->bp", Jv[:, p1], Jv[:, p2])
                + np.einsum("bpi,bpi->bp", Jw[:, p1], spin[:, p2]))
    B, n = Jv.shape[0], len(model.mass)
    M = np.zeros((B, n * n), dtype=products.dtype)
    M[:, entries] = np.add.reduceat(products, starts, axis=1)
    return M.reshape(B, n, n) + np.diag(model.reflected)


def _mass_times(model: _Model, Jv, Jw, I_world, v):
    """M v (B, n) without forming M: the bodies' velocities J v (sums over each body's
    pairs), their momenta m J_v v and I J_w v, and J^T of those (sums over each joint's)."""
    body, joint = model.pairs
    by_body, by_joint, order = model.sums
    velocity = np.add.reduceat(Jv * v[joint][None, :, None], by_body, axis=1)      # (B, bodies, 3)
    spin = np.add.reduceat(Jw * v[joint][None, :, None], by_body, axis=1)
    linear = velocity * model.mass[None, :, None]
    angular = np.einsum("bkij,bkj->bki", I_world, spin)
    per_pair = np.einsum("bpi,bpi->bp", Jv, linear[:, body]) + np.einsum("bpi,bpi->bp", Jw, angular[:, body])
    return np.add.reduceat(per_pair[:, order], by_joint, axis=1) + model.reflected * v


def _mass_and_gravity(model: _Model, q):
    Jv, Jw, I_world = _jacobians(model, q[None, :])
    M = _mass_matrices(model, Jv, Jw, I_world)[0]
    body, joint = model.pairs
    _, by_joint, order = model.sums
    weight = model.mass[body] * (Jv[0] @ model.gravity)                  # m_k J_v,kj . g0, pair by pair
    g = -np.add.reduceat(weight[order], by_joint)
    return 0.5 * (M + M.T), g


def _christoffel(model: _Model, q, qd):
    """C = 1/2 (Mdot + K - K^T), Mdot = dM/dq . qd and K = d(M qd)/dq by complex step."""
    n = len(q)
    steps = np.vstack([qd, np.eye(n)])              # row 0: along qd (Mdot); row 1 + j: along e_j (K)
    chunk = max(1, CHUNK_ENTRIES // (3 * len(model.pairs[0])))
    Mdot, K = None, np.empty((n, n))
    for start in range(0, n + 1, chunk):
        part = steps[start:start + chunk]
        Jv, Jw, I_world = _jacobians(model, q[None, :] + 1j * H * part)
        columns = np.imag(_mass_times(model, Jv, Jw, I_world, qd)) / H
        if start == 0:
            Mdot = np.imag(_mass_matrices(model, Jv[:1], Jw[:1], I_world[:1])[0]) / H
            K[:, :len(part) - 1] = columns[1:].T
        else:
            K[:, start - 1:start - 1 + len(part)] = columns.T
    return 0.5 * (Mdot + K - K.T)


# -- the engine -------------------------------------------------------------------------------


class LagrangeEngine(Engine):
    name = "lagrange"
    package = None
    requires = ()
    modes = ("native", "canonical")
    witnesses = {"native": frozenset({PARSING, DYNAMICS}), "canonical": frozenset({DYNAMICS})}
    quantities = DYNAMICS_QUANTITIES            # the joint-space dynamics: no frame kinematics
    budget = 1e-12
    budget_reason = ("double precision along another route (kinetic and potential energy, Jacobians, "
                     "complex-step Christoffel symbols, instead of the Newton-Euler recursion): measured "
                     "up to 6e-14 on random DH chains, 1.3e-14 on random trees and 3e-15 on the catalogue "
                     "(101 joints included)")
    compared_with = "without_friction"
    derived: dict = {}

    @property
    def version(self) -> str:
        return "nedyn's Euler-Lagrange witness"

    def refusal(self, robot, mode):
        if robot.floating and mode != "canonical":
            return ("the Euler-Lagrange witness reads DH tables itself, and a DH table has no floating "
                    "base: a floating robot is checked from nedyn's Robot (canonical)")
        if mode == "native" and not has_dh_table(robot):
            return ("the Euler-Lagrange witness reads DH tables itself; for a URDF it works from "
                    "nedyn's Robot: canonical only")
        return super().refusal(robot, mode)

    def _open(self, robot, mode):
        if robot.floating:
            return FloatingLagrangeInstance(self, robot, mode, _robot_model(_chart_robot(robot)))
        if mode == "canonical":
            return LagrangeInstance(self, robot, mode, _robot_model(robot))
        try:
            model = _dh_model(robot)
        except (OSError, tomllib.TOMLDecodeError, KeyError, TypeError, ValueError) as e:
            # the file changed (or went) since nedyn read it
            raise Unsupported(f"the Euler-Lagrange witness cannot read {robot.path}: "
                              f"{type(e).__name__}: {e}") from None
        return LagrangeInstance(self, robot, mode, model)


class LagrangeInstance(Instance):
    def __init__(self, engine, robot, mode, model: _Model):
        super().__init__(engine, robot, mode)
        self.model = model
        self._at_q, self._at_state = {}, {}

    @staticmethod
    def _remember(cache: dict, key, compute):
        if key not in cache:
            if len(cache) >= CACHE_STATES:
                cache.pop(next(iter(cache)))
            cache[key] = compute()
        return cache[key]

    def _static(self, q):
        q = np.ascontiguousarray(q, dtype=float)
        return self._remember(self._at_q, q.tobytes(), lambda: _mass_and_gravity(self.model, q))

    def _C(self, q, qd):
        q, qd = np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(qd, dtype=float)
        return self._remember(self._at_state, q.tobytes() + qd.tobytes(), lambda: _christoffel(self.model, q, qd))

    def coriolis(self, q, qd):
        """c = C qd, the engine's own (not its bias less its gravity)."""
        return self._batched("coriolis", q=q, qd=qd, method="_coriolis")

    def _coriolis(self, q, qd):
        return self._C(q, qd) @ qd

    def _coriolis_matrix(self, q, qd):
        return self._C(q, qd)

    def _mass_matrix(self, q):
        return self._static(q)[0]

    def _gravity(self, q):
        return self._static(q)[1]

    def _bias(self, q, qd):
        return self._coriolis(q, qd) + self._gravity(q)

    def _inverse_dynamics(self, q, qd, qdd):
        return self._mass_matrix(q) @ qdd + self._bias(q, qd)


class FloatingLagrangeInstance(LagrangeInstance):
    """A floating robot by the energy method in a local chart of its base pose
    (``_chart_robot``): at the chart's origin the coordinates' rates xi_dot are the root's
    body twist v, so M, g and the chart's Lagrange equations hold in nedyn's coordinates,
    but the body twist's rate is xi_ddot + Jdot xi_dot. For the chart R = R0 Rx Ry Rz,
    p = p0 + R0 t at its origin, Jdot (``_jdot``) has the linear rows -[w]x on t, and the
    angular columns (0, -w_z, w_y) and (w_z, 0, 0) on the first two angles: Jdot v is
    (-w x v, (w_y w_z, -w_x w_z, w_x w_y)). So u = M (a - Jdot v) + C_chart v + g, and the
    Coriolis matrix in the body twist's coordinates is C = C_chart - M Jdot (with J = 1:
    C v = c, and Mdot - 2C = (Mdot_chart - 2 C_chart) + (M Jdot - Jdot^T M) skew). It is
    Pinocchio's computeCoriolisMatrix, measured to 2e-15 (tests/engines/test_floating_engines.py).
    Gravity enters in the root's frame (R0^T g), the chart's base at the identity."""

    def _at(self, q):
        """(the chart's model for this base orientation, the chart's coordinates at its origin)."""
        q = np.asarray(q, dtype=float)
        R0 = _quaternion_rotation(*q[3:7])
        return dataclasses.replace(self.model, gravity=R0.T @ self.model.gravity), np.r_[np.zeros(6), q[7:]]

    def _static(self, q):
        q = np.ascontiguousarray(q, dtype=float)
        return self._remember(self._at_q, q.tobytes(), lambda: _mass_and_gravity(*self._at(q)))

    def _C(self, q, qd):
        q, qd = np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(qd, dtype=float)
        return self._remember(self._at_state, q.tobytes() + qd.tobytes(), lambda: _christoffel(*self._at(q), qd))

    @staticmethod
    def _jdot(v):
        """dJ/dt (nv, nv) of the chart at its origin, moving with the body twist v (nv,)."""
        v = np.asarray(v, dtype=float)
        wx, wy, wz = v[3:6]
        out = np.zeros((len(v), len(v)))
        out[:3, :3] = [[0.0, wz, -wy], [-wz, 0.0, wx], [wy, -wx, 0.0]]       # -[w]x
        out[3:6, 3] = (0.0, -wz, wy)
        out[3:6, 4] = (wz, 0.0, 0.0)
        return out

    def _coriolis_matrix(self, q, qd):
        return self._C(q, qd) - self._mass_matrix(q) @ self._jdot(qd)

    def _coriolis(self, q, qd):
        return self._coriolis_matrix(q, qd) @ qd

