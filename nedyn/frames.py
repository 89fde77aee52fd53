"""The kinematics of a named frame: its pose, velocity, geometric Jacobian and the
Jacobian's time derivative.

A frame is a name of ``robot.frames`` (every URDF link, fused ones included; the DH
link frames ``link1``..``linkN``), fixed to body b at ``T_body_frame``; the default is
``robot.ee_frame``.

The geometric Jacobian J(q), shape (..., 6, nv), maps the velocity coordinates to the
frame's velocity: rows 0-2 the linear velocity of the frame's origin, rows 3-5 its
angular velocity. ``expressed="world"`` gives both in world axes (the toolbox's
``jacob0``, Pinocchio's LOCAL_WORLD_ALIGNED). ``expressed="frame"`` gives them in the
frame's own axes (``jacobe``, Pinocchio's LOCAL).

Column j, for the joint of body j on the frame's path to the root, with z_j the joint
axis and o_j the body origin, both in the world, and p the frame's origin:

- revolute: (z_j x (p - o_j), z_j);
- prismatic: (z_j, 0);
- other columns: zero.

With a floating base, the first six columns map the root's twist (v, w), which is
expressed in the root frame, to the frame's velocity:
(R v + (R w) x (p - p_root), R w), R being the root's orientation.

``jacobian_dot`` is the time derivative of that J along the motion with velocity qd.
z_j turns with body j's angular velocity (zdot_j = w_j x z_j), and o_j and p move with
their points' velocities. The frame-axes version is d/dt (R_f^T J) = R_f^T (Jdot - [w_f]x J).
``frame_acceleration_bias`` is Jdot qd in world axes: the classical acceleration of the
frame's origin and the frame's angular acceleration when qdd = 0 (Pinocchio's
getFrameClassicalAcceleration in LOCAL_WORLD_ALIGNED after forwardKinematics(q, v, 0)).
It is not Pinocchio's getFrameJacobianTimeVariation(LOCAL_WORLD_ALIGNED) times v, which
lacks the w x v term (Pinocchio issue 2141).

Everything is arithmetic on the poses (``kinematics.body_poses``), vectorised over the
batch and complex-step safe.
"""

from __future__ import annotations

import numpy as np

from . import floating, kinematics, states
from .robot import PRISMATIC, Robot

EXPRESSED = ("world", "frame")
#: the names of a twist's components, the rows of a Jacobian
TWIST = ("vx", "vy", "vz", "wx", "wy", "wz")


def frame_body(robot: Robot, frame: str | None) -> tuple:
    """(name, body, T_body_frame) of a named frame (``robot.frames``), default the end
    effector; a ValueError names the robot's frames for an unknown name."""
    name = robot.ee_frame if frame is None else frame
    if name not in robot.frames:
        known = ", ".join(sorted(robot.frames))
        raise ValueError(f"robot {robot.name!r} has no frame {name!r} (frames: {known})")
    body, T_body_frame = robot.frames[name]
    return name, body, T_body_frame


def path_to_root(robot: Robot, body: int) -> list:
    """The bodies from body up to the root, body first; [] for the base (-1)."""
    path = []
    while body >= 0:
        path.append(body)
        body = robot.parent[body]
    return path


def frame_pose(robot: Robot, q, frame: str | None = None) -> np.ndarray:
    """The world pose of a named frame, shape (..., 4, 4); q (..., nq), position units m."""
    lead, (q,) = states.broadcast(robot, q=q)
    _, body, T_body_frame = frame_body(robot, frame)
    return (_body_pose(robot, q, body) @ T_body_frame).reshape(lead + (4, 4))


def jacobian(robot: Robot, q, frame: str | None = None, expressed: str = "world") -> np.ndarray:
    """The geometric Jacobian of a named frame, shape (..., 6, nv): rows (linear velocity
    of the frame's origin, m/s per unit of v; angular velocity, rad/s), in world axes or
    the frame's own (``expressed``). Module docstring for the columns."""
    _check_expressed(expressed)
    lead, (q,) = states.broadcast(robot, q=q)
    parts = _Kinematics(robot, q, frame)
    J = parts.jacobian()
    return (parts.in_frame(J) if expressed == "frame" else J).reshape(lead + (6, robot.nv))


def frame_velocity(robot: Robot, q, qd, frame: str | None = None, expressed: str = "world") -> np.ndarray:
    """The frame's velocity J(q) qd, shape (..., 6): linear velocity of its origin (m/s),
    then angular velocity (rad/s), in world axes or the frame's own."""
    _check_expressed(expressed)
    lead, (q, qd) = states.broadcast(robot, q=q, qd=qd)
    J = jacobian(robot, q, frame, expressed)
    return np.einsum("bij,bj->bi", J, qd).reshape(lead + (6,))


def jacobian_dot(robot: Robot, q, qd, frame: str | None = None, expressed: str = "world") -> np.ndarray:
    """The time derivative of the frame's geometric Jacobian along the velocity qd, shape
    (..., 6, nv), in world axes (d/dt of ``jacobian(..., "world")``, the toolbox's
    jacob_dot) or the frame's own (d/dt of ``jacobian(..., "frame")``)."""
    _check_expressed(expressed)
    lead, (q, qd) = states.broadcast(robot, q=q, qd=qd)
    parts = _Kinematics(robot, q, frame, qd)
    J, J_dot = parts.jacobian(), parts.jacobian_dot()
    if expressed == "frame":
        w_f = parts.w_frame
        J_dot = parts.in_frame(J_dot - np.concatenate([_cross_columns(w_f, J[:, :3]), _cross_columns(w_f, J[:, 3:])],
                                                      axis=1))
    return J_dot.reshape(lead + (6, robot.nv))


def frame_acceleration_bias(robot: Robot, q, qd, frame: str | None = None) -> np.ndarray:
    """Jdot(q, qd) qd in world axes, shape (..., 6): the classical acceleration of the
    frame's origin (m/s^2) and the frame's angular acceleration (rad/s^2) at qdd = 0. The
    frame's acceleration at any qdd is J qdd plus this."""
    lead, (q, qd) = states.broadcast(robot, q=q, qd=qd)
    J_dot = jacobian_dot(robot, q, qd, frame)
    return np.einsum("bij,bj->bi", J_dot, qd).reshape(lead + (6,))


# -- the pieces, over a flat batch -----------------------------------------------------


def _check_expressed(expressed: str) -> None:
    if expressed not in EXPRESSED:
        raise ValueError(f"expressed={expressed!r}: choose 'world' or 'frame'")


def _body_pose(robot: Robot, q: np.ndarray, body: int) -> np.ndarray:
    """World pose of body (B, 4, 4); the root's for body -1."""
    return kinematics.root_pose(robot, q) if body < 0 else kinematics.body_poses(robot, q)[:, body]


def _cross_columns(w: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """w x each column: w (B, 3), columns (B, 3, m) -> (B, 3, m)."""
    return np.cross(w[:, :, None], columns, axis=1)


class _Kinematics:
    """The poses (and, given qd, the velocities) that a frame's Jacobian and its rate are
    made of, for a flat batch q (B, nq), qd (B, nv)."""

    def __init__(self, robot: Robot, q: np.ndarray, frame: str | None, qd: np.ndarray | None = None):
        self.robot = robot
        _, self.body, T_body_frame = frame_body(robot, frame)
        self.path = path_to_root(robot, self.body)
        self.T_root = kinematics.root_pose(robot, q)
        self.T = kinematics.body_poses(robot, q) if robot.n else np.zeros(q.shape[:1] + (0, 4, 4))
        T_b = self.T_root if self.body < 0 else self.T[:, self.body]
        self.T_frame = T_b @ T_body_frame
        self.p = self.T_frame[:, :3, 3]
        # joint axes in the world (the axis is fixed in its body frame)
        self.z = np.einsum("bnij,nj->bni", self.T[:, :, :3, :3], robot.axis)
        self.o = self.T[:, :, :3, 3]
        self.dtype = np.result_type(q, float if qd is None else qd, float)
        if qd is not None:
            self._velocities(qd)

    def _velocities(self, qd: np.ndarray) -> None:
        """World angular velocity w_i and origin velocity v_i of every body, the root's,
        and the frame's (w_frame, p_dot), by the forward recursion."""
        robot, B = self.robot, self.T.shape[0]
        R_root = self.T_root[:, :3, :3]
        if robot.floating:
            self.w_root = np.einsum("bij,bj->bi", R_root, qd[:, 3:6])
            self.v_root = np.einsum("bij,bj->bi", R_root, qd[:, 0:3])
        else:
            self.w_root = self.v_root = np.zeros((B, 3), dtype=self.dtype)
        rates = qd[:, robot.nv - robot.n:]
        p_root = self.T_root[:, :3, 3]
        w, v = np.empty((B, robot.n, 3), dtype=self.dtype), np.empty((B, robot.n, 3), dtype=self.dtype)
        for i in range(robot.n):
            parent = robot.parent[i]
            w_p, v_p, o_p = ((self.w_root, self.v_root, p_root) if parent < 0
                             else (w[:, parent], v[:, parent], self.o[:, parent]))
            v[:, i] = v_p + np.cross(w_p, self.o[:, i] - o_p)
            if robot.joint_types[i] == PRISMATIC:
                w[:, i] = w_p
                v[:, i] += self.z[:, i] * rates[:, i, None]
            else:
                w[:, i] = w_p + self.z[:, i] * rates[:, i, None]
        self.w, self.v = w, v
        w_b, v_b, o_b = (self.w_root, self.v_root, p_root) if self.body < 0 else (w[:, self.body], v[:, self.body],
                                                                                   self.o[:, self.body])
        self.w_frame = w_b
        self.p_dot = v_b + np.cross(w_b, self.p - o_b)

    def _columns(self):
        """The joint columns' indices in v and the bodies they belong to."""
        offset = self.robot.nv - self.robot.n
        return [(offset + j, j) for j in self.path]

    def jacobian(self) -> np.ndarray:
        robot, B = self.robot, self.T.shape[0]
        J = np.zeros((B, 6, robot.nv), dtype=self.dtype)
        for column, j in self._columns():
            if robot.joint_types[j] == PRISMATIC:
                J[:, :3, column] = self.z[:, j]
            else:
                J[:, :3, column] = np.cross(self.z[:, j], self.p - self.o[:, j])
                J[:, 3:, column] = self.z[:, j]
        if robot.floating:             # v = (v, w) of the root, root frame
            R = self.T_root[:, :3, :3]
            J[:, :3, 0:3] = R
            J[:, :3, 3:6] = -floating.skew(self.p - self.T_root[:, :3, 3]) @ R
            J[:, 3:, 3:6] = R
        return J

    def jacobian_dot(self) -> np.ndarray:
        robot, B = self.robot, self.T.shape[0]
        J_dot = np.zeros((B, 6, robot.nv), dtype=self.dtype)
        for column, j in self._columns():
            z_dot = np.cross(self.w[:, j], self.z[:, j])
            if robot.joint_types[j] == PRISMATIC:
                J_dot[:, :3, column] = z_dot
            else:
                J_dot[:, :3, column] = (np.cross(z_dot, self.p - self.o[:, j])
                                        + np.cross(self.z[:, j], self.p_dot - self.v[:, j]))
                J_dot[:, 3:, column] = z_dot
        if robot.floating:             # R_dot = [w_root]x R, and r = p - p_root moves at p_dot - v_root
            R = self.T_root[:, :3, :3]
            R_dot = floating.skew(self.w_root) @ R
            r, r_dot = self.p - self.T_root[:, :3, 3], self.p_dot - self.v_root
            J_dot[:, :3, 0:3] = R_dot
            J_dot[:, :3, 3:6] = -floating.skew(r_dot) @ R - floating.skew(r) @ R_dot
            J_dot[:, 3:, 3:6] = R_dot
        return J_dot

    def in_frame(self, J: np.ndarray) -> np.ndarray:
        """Both 3-row blocks of J (B, 6, nv) in the frame's axes."""
        R_T = np.swapaxes(self.T_frame[:, :3, :3], -1, -2)
        return np.concatenate([R_T @ J[:, :3], R_T @ J[:, 3:]], axis=1)
