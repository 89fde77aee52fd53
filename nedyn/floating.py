"""The floating base: its coordinates, its motion as the NE's root, and the SE(3)
integration and difference of configurations.

Coordinates, as Pinocchio's free flyer (``nedyn.robot``): q = (x, y, z, qx, qy, qz, qw,
joint positions), the root frame's position in the world and its orientation as a unit
quaternion, scalar last; v = (v, w, joint rates), the root frame's linear and angular
velocity expressed in the root frame (a body twist); accelerations are dv/dt.

A quaternion is checked, never normalised: one whose norm differs from 1 by more than
QUATERNION_TOL is a ValueError naming the state. The rotation is built from it with the
unit-quaternion formula, so a norm of 1 + e would scale the dynamics by about 1 + 2e.

``integrate`` and ``difference`` use the exponential and logarithm of SE(3) for the base
(as Pinocchio's free flyer, not R^3 x SO(3)) and plain sums for the joints.
"""

from __future__ import annotations

import numpy as np

from .robot import Robot

QUATERNION_TOL = 1e-9      # |norm - 1| above this is not rounding of a unit quaternion
_SMALL_ANGLE = 1e-4        # rad: below it, the SE(3) coefficients by their Taylor series


def check_quaternions(robot: Robot, q: np.ndarray, name: str = "q") -> None:
    """Raise ValueError unless q[:, 3:7] (shape (B, nq)) are unit quaternions within
    QUATERNION_TOL (the real part of complex states is checked)."""
    norm = np.linalg.norm(np.real(q[:, 3:7]), axis=1)
    bad = ~(np.abs(norm - 1.0) <= QUATERNION_TOL)
    if bad.any():
        k = int(np.argmax(bad))
        raise ValueError(f"{name}[3:7] of robot {robot.name!r} (the base orientation, a unit quaternion "
                         f"(qx, qy, qz, qw)) has norm {float(norm[k])!r} at state #{k}: it must be 1 within "
                         f"{QUATERNION_TOL:g} (nedyn never normalises it; normalise it yourself)")


def rotation(quaternion: np.ndarray) -> np.ndarray:
    """The rotation matrices (..., 3, 3) of unit quaternions (..., 4), (x, y, z, w)."""
    x, y, z, w = (quaternion[..., k] for k in range(4))
    R = np.empty(quaternion.shape[:-1] + (3, 3), dtype=quaternion.dtype)
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - z * w)
    R[..., 0, 2] = 2 * (x * z + y * w)
    R[..., 1, 0] = 2 * (x * y + z * w)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - x * w)
    R[..., 2, 0] = 2 * (x * z - y * w)
    R[..., 2, 1] = 2 * (y * z + x * w)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def root_motion(robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray, gravity: bool, vr=None) -> tuple:
    """The root body's (w, wr, wd, a_origin) for the NE's forward pass, root frame, each (B, 3).

    q (B, nq), v and a (B, nv): the floating robot's state; vr (B, nv) or None: the
    reference velocity of the modified NE. a_origin is the classical acceleration of the
    root origin, dv/dt + w x v, less gravity if ``gravity``: the NE's a_0, as -g is for a
    fixed base. In the modified NE it is dv/dt + w x v_r, with w_r the reference angular
    velocity: the actual velocity outside, the reference one inside, as the joints' terms
    w_p x (w_r,p x r) have it (the other split, w_r x v, loses Mdot - 2S skew: 6.7 on solo).
    Checks the quaternions."""
    check_quaternions(robot, q)
    w, v_linear = v[:, 3:6], v[:, 0:3]
    if vr is None:
        wr = w
        a_origin = a[:, 0:3] + np.cross(w, v_linear)
    else:
        wr = vr[:, 3:6]
        a_origin = a[:, 0:3] + np.cross(w, vr[:, 0:3])
    if gravity:
        R = rotation(q[:, 3:7])
        a_origin = a_origin - np.einsum("bji,j->bi", R, robot.gravity)      # - R^T g
    return w, wr, a[:, 3:6], a_origin


# -- SE(3) --------------------------------------------------------------------------

def quaternion_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a b for quaternions (..., 4), (x, y, z, w)."""
    av, aw, bv, bw = a[..., :3], a[..., 3:], b[..., :3], b[..., 3:]
    return np.concatenate([aw * bv + bw * av + np.cross(av, bv), aw * bw - np.sum(av * bv, -1, keepdims=True)], -1)


def skew(phi: np.ndarray) -> np.ndarray:
    """[phi]x, the cross-product matrix, for phi (..., 3): shape (..., 3, 3)."""
    x, y, z = phi[..., 0], phi[..., 1], phi[..., 2]
    zero = np.zeros_like(x)
    return np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2)


def _left_jacobian_coefficients(theta: np.ndarray) -> tuple:
    """(1 - cos t) / t^2 and (t - sin t) / t^3, Taylor series near 0."""
    small = theta < _SMALL_ANGLE
    t = np.where(small, 1.0, theta)
    t2 = theta * theta
    a = np.where(small, 0.5 - t2 / 24.0, 2.0 * np.sin(0.5 * t) ** 2 / (t * t))     # 1 - cos t without cancellation
    b = np.where(small, 1.0 / 6.0 - t2 / 120.0, (t - np.sin(t)) / (t * t * t))
    return a, b


def exp6(twist: np.ndarray) -> tuple:
    """SE(3) exponential of twists (..., 6) = (rho, phi): (quaternion (..., 4), translation (..., 3))."""
    rho, phi = twist[..., :3], twist[..., 3:]
    theta = np.linalg.norm(phi, axis=-1)
    small = theta < _SMALL_ANGLE
    half = 0.5 * theta
    safe = np.where(small, 1.0, theta)
    sinc_half = np.where(small, 0.5 - theta * theta / 48.0, np.sin(half) / safe)     # sin(t/2) / t
    quaternion = np.concatenate([sinc_half[..., None] * phi, np.cos(half)[..., None]], -1)
    a, b = _left_jacobian_coefficients(theta)
    K = skew(phi)
    V = np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)
    return quaternion, np.einsum("...ij,...j->...i", V, rho)


def log6(quaternion: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """SE(3) logarithm (..., 6) = (rho, phi) of (unit quaternion (..., 4), translation (..., 3));
    the rotation angle in [0, pi]."""
    quaternion = np.where(quaternion[..., 3:] < 0, -quaternion, quaternion)      # the shorter way round
    s = np.linalg.norm(quaternion[..., :3], axis=-1)
    theta = 2.0 * np.arctan2(s, quaternion[..., 3])
    zero = s == 0                   # theta / s is accurate for any s > 0 (atan2 does not cancel)
    scale = np.where(zero, 2.0 / quaternion[..., 3], theta / np.where(zero, 1.0, s))
    phi = scale[..., None] * quaternion[..., :3]
    # V^-1 = I - K/2 + c K^2, c = (1 - t sin t / (2 (1 - cos t))) / t^2 = (1 - (t/2) cot(t/2)) / t^2
    t = np.where(theta < _SMALL_ANGLE, 1.0, theta)
    c = np.where(theta < _SMALL_ANGLE, 1.0 / 12.0 + theta * theta / 720.0,
                 (1.0 - 0.5 * t / np.tan(0.5 * t)) / (t * t))
    K = skew(phi)
    V_inverse = np.eye(3) - 0.5 * K + c[..., None, None] * (K @ K)
    return np.concatenate([np.einsum("...ij,...j->...i", V_inverse, translation), phi], -1)


def _ad(twist: np.ndarray, other: np.ndarray) -> np.ndarray:
    """The Lie bracket [twist, other] of se(3), twists (..., 6) = (linear, angular):
    (w x v' + v x w', w x w')."""
    v, w, v2, w2 = twist[..., :3], twist[..., 3:], other[..., :3], other[..., 3:]
    return np.concatenate([np.cross(w, v2) + np.cross(v, w2), np.cross(w, w2)], -1)


def dexp_inverse(robot: Robot, theta, xi) -> np.ndarray:
    """The rate of theta in q(t) = q exp(theta(t)) when q(t) moves with the body twist xi,
    (..., nv): dexp^-1 at -theta (the increment acts on the right, in the body frame), to
    third order in theta (what a fourth-order Lie-group Runge-Kutta needs):
    xi + [theta, xi]/2 + [theta, [theta, xi]]/12 on a floating base's six coordinates; xi
    itself on the joints (a flat space)."""
    theta, xi = np.asarray(theta, dtype=float), np.asarray(xi, dtype=float)
    if not robot.floating:
        return xi
    out = np.array(np.broadcast_to(xi, np.broadcast_shapes(theta.shape, xi.shape)))
    base_theta, base_xi = theta[..., :6], xi[..., :6]
    bracket = _ad(base_theta, base_xi)
    out[..., :6] = base_xi + 0.5 * bracket + _ad(base_theta, bracket) / 12.0
    return out


def _split(robot: Robot, q, name: str) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.ndim == 0 or q.shape[-1] != robot.nq:
        raise ValueError(f"{name} must have shape (..., {robot.nq}) for robot {robot.name!r}, got shape {q.shape}")
    return q


def integrate(robot: Robot, q, v, dt=1.0) -> np.ndarray:
    """The configuration reached from q by the velocity v held for dt seconds, (..., nq).

    Floating base: the root pose M = (R, p) becomes M exp(v_base dt) (v_base a body twist,
    Pinocchio's ``integrate``). The new quaternion is the product of q's and the step's,
    renormalised (unit to rounding), so it moves continuously along a trajectory; Pinocchio
    converts through a rotation matrix and may return its negative, the same rotation.
    Joints (and every coordinate of a fixed-base robot): q + v dt.
    """
    q = _split(robot, q, "q")
    v = np.asarray(v, dtype=float)
    if v.ndim == 0 or v.shape[-1] != robot.nv:
        raise ValueError(f"v must have shape (..., {robot.nv}) for robot {robot.name!r}, got shape {v.shape}")
    lead = np.broadcast_shapes(q.shape[:-1], v.shape[:-1])
    q, v = np.broadcast_to(q, lead + (robot.nq,)), np.broadcast_to(v, lead + (robot.nv,))
    if not robot.floating:
        return q + v * dt
    flat_q, flat_v = q.reshape(-1, robot.nq), v.reshape(-1, robot.nv) * dt
    check_quaternions(robot, flat_q)
    dq, dp = exp6(flat_v[:, :6])
    quaternion = flat_q[:, 3:7]
    R = rotation(quaternion)
    out = np.empty_like(flat_q)
    out[:, 0:3] = flat_q[:, 0:3] + np.einsum("bij,bj->bi", R, dp)
    new = quaternion_product(quaternion, dq)
    out[:, 3:7] = new / np.linalg.norm(new, axis=1, keepdims=True)     # our own product: unit to rounding
    out[:, 7:] = flat_q[:, 7:] + flat_v[:, 6:]
    return out.reshape(lead + (robot.nq,))


def difference(robot: Robot, q0, q1) -> np.ndarray:
    """The velocity that takes q0 to q1 in unit time, (..., nv): integrate(q0, difference(q0, q1)) = q1.

    Floating base: log(M0^-1 M1) (Pinocchio's ``difference``); joints: q1 - q0."""
    q0, q1 = np.broadcast_arrays(_split(robot, q0, "q0"), _split(robot, q1, "q1"))
    if not robot.floating:
        return q1 - q0
    a, b = q0.reshape(-1, robot.nq), q1.reshape(-1, robot.nq)
    check_quaternions(robot, a, "q0")
    check_quaternions(robot, b, "q1")
    conjugate = a[:, 3:7] * np.array([-1.0, -1.0, -1.0, 1.0])
    relative = quaternion_product(conjugate, b[:, 3:7])
    translation = np.einsum("bji,bj->bi", rotation(a[:, 3:7]), b[:, 0:3] - a[:, 0:3])     # R0^T (p1 - p0)
    out = np.empty(a.shape[:1] + (robot.nv,))
    out[:, :6] = log6(relative, translation)
    out[:, 6:] = b[:, 7:] - a[:, 7:]
    return out.reshape(q0.shape[:-1] + (robot.nv,))
