"""Motor drives and joint friction, as in Corke's Robotics Toolbox.

All parameters are given on the motor side and reflected to the joint through
the gear ratio G: the motor inertia adds G^2 Jm qdd, viscous friction G^2 B qd,
and Coulomb friction |G| Tc+ when qd > 0 or |G| Tc- when qd < 0 (zero at rest:
no stiction). Friction opposes motion, so with Tc+ >= 0 >= Tc- it is the torque the
actuator must add.

``joint_force`` and ``friction_force`` are the one definition of these terms: the NE
drivers call them per joint (compiled) or on whole batches (numpy), and
``nedyn.friction`` calls ``friction_force``. They are elementwise, so scalars and
arrays (..., n) with parameters (n,) give the same numbers.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .jit import jitable
from .robot import Robot


class DriveConstants(NamedTuple):
    """The drive parameters reflected to the joint side, each shape (n,)."""

    reflected_inertia: np.ndarray   # G^2 Jm, kg m^2 (kg for prismatic joints)
    viscous: np.ndarray             # G^2 B, N m s/rad
    coulomb_plus: np.ndarray        # |G| Tc+, N m
    coulomb_minus: np.ndarray       # |G| Tc-, N m

    @classmethod
    def of(cls, robot: Robot, motor_inertia: bool = True, friction: bool = True) -> "DriveConstants":
        """The robot's drive terms; those switched off are zero."""
        G, zero = robot.gear_ratio, np.zeros(robot.n)
        return cls(G ** 2 * robot.motor_inertia if motor_inertia else zero,
                   G ** 2 * robot.viscous if friction else zero,
                   np.abs(G) * robot.coulomb[:, 0] if friction else zero,
                   np.abs(G) * robot.coulomb[:, 1] if friction else zero)


@jitable
def friction_force(qd, viscous, coulomb_plus, coulomb_minus):
    """F(qd) = G^2 B qd + |G| Tc(qd), N m or N.

    The Coulomb branch is chosen by the sign of the real part of qd, so that a
    complex-step perturbation does not switch it.
    """
    direction = qd.real
    return viscous * qd + (coulomb_plus * (direction > 0) + coulomb_minus * (direction < 0))


@jitable
def joint_force(rigid, qd, qdd, reflected_inertia, viscous, coulomb_plus, coulomb_minus):
    """The joint force of the drive: the rigid-body force plus G^2 Jm qdd plus F(qd)."""
    return (rigid + reflected_inertia * qdd) + friction_force(qd, viscous, coulomb_plus, coulomb_minus)


def friction_torque(robot: Robot, qd: np.ndarray) -> np.ndarray:
    """F(qd) of the robot, shape of qd (..., n), N m or N."""
    d = DriveConstants.of(robot, motor_inertia=False)
    return friction_force(qd, d.viscous, d.coulomb_plus, d.coulomb_minus)
