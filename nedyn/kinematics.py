"""Forward kinematics: world poses of the link frames."""

from __future__ import annotations

import numpy as np

from . import floating, states, trig
from .robot import PRISMATIC, Robot


def joint_motion(axis: np.ndarray, prismatic: bool, theta: np.ndarray) -> np.ndarray:
    """4x4 motion of a joint about/along a unit axis by theta, shape theta.shape + (4, 4)."""
    T = np.zeros(theta.shape + (4, 4), dtype=np.result_type(theta, float))
    T[..., 3, 3] = 1.0
    if prismatic:
        T[..., 0, 0] = T[..., 1, 1] = T[..., 2, 2] = 1.0
        T[..., :3, 3] = theta[..., None] * axis
        return T
    s, c = trig.sincos(theta)
    c, s = c[..., None, None], s[..., None, None]
    ux = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    T[..., :3, :3] = c * np.eye(3) + s * ux + (1 - c) * np.outer(axis, axis)
    return T


def root_pose(robot: Robot, q) -> np.ndarray:
    """World pose of the root frame, shape (..., 4, 4): ``robot.base`` for a fixed base, the
    pose in q (position, unit quaternion) for a floating one (the quaternion is checked)."""
    lead, (q,) = states.broadcast(robot, q=q)
    T = np.broadcast_to(robot.base, q.shape[:1] + (4, 4)).astype(np.result_type(q, float))
    if robot.floating:
        floating.check_quaternions(robot, q)
        T[:, :3, :3] = floating.rotation(q[:, 3:7])
        T[:, :3, 3] = q[:, 0:3]
    return T.reshape(lead + (4, 4))


def body_poses(robot: Robot, q) -> np.ndarray:
    """World poses of the body frames (joint frames after motion), shape (..., n, 4, 4)."""
    lead, (q,) = states.broadcast(robot, q=q)
    T_root = root_pose(robot, q)
    theta = q[:, robot.nq - robot.n:] + robot.joint_offset
    out = np.empty(q.shape[:1] + (robot.n, 4, 4), dtype=np.result_type(q, float))
    for i in range(robot.n):
        p = robot.parent[i]
        T_parent = T_root if p < 0 else out[:, p]
        T_parent_joint = np.eye(4)
        T_parent_joint[:3, :3], T_parent_joint[:3, 3] = robot.R_parent_joint[i], robot.p_parent_joint[i]
        motion = joint_motion(robot.axis[i], robot.joint_types[i] == PRISMATIC, theta[:, i])
        out[:, i] = T_parent @ T_parent_joint @ motion
    return out.reshape(lead + (robot.n, 4, 4))


def link_poses(robot: Robot, q) -> np.ndarray:
    """World poses of the link frames (the file's frames: DH frame i, URDF link i).

    q: joint positions, shape (..., n), rad or m.
    Returns shape (..., n, 4, 4); entry i is ^{world}T_{link i}, m.
    """
    return body_poses(robot, q) @ robot.T_body_link


def potential_energy(robot: Robot, q) -> np.ndarray:
    """Gravitational potential energy V(q) = -sum m_i g . p_ci(q), shape (...), J
    (zero when every centre of mass is at the world origin); with a floating base the
    root link's mass counts too."""
    T = body_poses(robot, q)
    com_world = np.einsum("...ij,...j->...i", T[..., :3, :3], robot.com) + T[..., :3, 3]
    V = -(robot.mass * (com_world @ robot.gravity)).sum(-1)
    if robot.floating:
        T_root = root_pose(robot, q)
        root_com = T_root[..., :3, :3] @ robot.root_com + T_root[..., :3, 3]
        V = V - robot.root_mass * (root_com @ robot.gravity)
    return V
