"""redundancy: real-time redundancy resolution for robot arms.

Configuration control by weighted damped least squares (Patel & Shadpey, *Control of
Redundant Robot Manipulators*, Sec. 3.3): pose tracking with singularity robustness,
joint-limit, obstacle and self-collision avoidance, in SI units (m, rad, s).

    import redundancy as rd
    robot = rd.robots.rediestro()
    robot.fk(robot.home)          # 4x4 end-effector pose
"""

from . import geometry, robots
from .controller import Controller
from .damping import FixedDamping, VariableDamping
from .exceptions import (
    DivergenceError,
    InputError,
    ModelError,
    RedundancyError,
    ScenarioError,
    UnreachableError,
)
from .motion import Linear, Periodic, Static, Waypoints
from .path import Path
from .robot import Robot
from .scenario import load_scenario
from .simulation import SimResult, simulate
from .solver import solve
from .tasks import (
    Configuration,
    JointLimitTask,
    ObstacleTask,
    OrientationTask,
    PositionTask,
    SelfCollisionTask,
)
from .tasks.obstacles import MovingObstacle

__version__ = "0.1.0"

__all__ = [
    "Configuration",
    "Controller",
    "DivergenceError",
    "FixedDamping",
    "InputError",
    "JointLimitTask",
    "Linear",
    "ModelError",
    "MovingObstacle",
    "ObstacleTask",
    "OrientationTask",
    "Path",
    "Periodic",
    "PositionTask",
    "RedundancyError",
    "Robot",
    "ScenarioError",
    "SelfCollisionTask",
    "SimResult",
    "Static",
    "UnreachableError",
    "VariableDamping",
    "Waypoints",
    "geometry",
    "load_scenario",
    "robots",
    "simulate",
    "solve",
]
