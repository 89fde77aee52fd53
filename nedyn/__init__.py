"""nedyn: recursive Newton-Euler dynamics of robot manipulators and kinematic trees.

Every term of the dynamic model comes from one routine, De Luca's NE_alpha(q, qd, qdd):

    >>> import nedyn
    >>> robot = nedyn.load("puma560")
    >>> nedyn.gravity(robot, robot.poses["qn"])      # g(q) = NE_g(q, 0, 0)

See the README for the conventions, units and file formats.
"""

from .dh import DHJoint, DHTable, robot_from_dh
from .dh_toml import read_dh_toml
from . import trajectory
from .dynamics import Contributions, contributions, coriolis, friction, gravity, inertia, kinetic_energy, momentum, ne
from .errors import ModelError
from .factorisation import coriolis_matrix, inertia_derivative, ne_modified
from .floating import difference, integrate
from .frames import frame_acceleration_bias, frame_pose, frame_velocity, jacobian, jacobian_dot
from .kinematics import body_poses, link_poses, potential_energy
from .operational import cartesian_inertia, inverse_cartesian_inertia
from .payload import PayloadCapacity, payload_capacity
from .simulation import Simulation, accel, simulate
from .loading import builtin_models, load
from .robot import Robot

__version__ = "0.1.0"

__all__ = [
    "Contributions", "DHJoint", "DHTable", "ModelError", "PayloadCapacity", "Robot", "Simulation", "accel",
    "body_poses", "builtin_models", "cartesian_inertia", "contributions", "coriolis", "coriolis_matrix", "difference",
    "frame_acceleration_bias", "frame_pose", "frame_velocity", "friction", "gravity", "inertia", "inertia_derivative",
    "integrate", "inverse_cartesian_inertia", "jacobian", "jacobian_dot", "kinetic_energy", "link_poses", "load", "momentum", "ne", "ne_modified",
    "payload_capacity", "potential_energy", "read_dh_toml", "robot_from_dh", "simulate", "trajectory",
]
