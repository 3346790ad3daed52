"""redundancy: real-time redundancy resolution for robot arms.

Configuration control by weighted damped least squares (Patel & Shadpey, *Control of
Redundant Robot Manipulators*, Sec. 3.3): pose tracking with singularity robustness,
joint-limit, obstacle and self-collision avoidance, in SI units (m, rad, s).

    import redundancy as rd
    robot = rd.robots.rediestro()
    robot.fk(robot.home)          # 4x4 end-effector pose
"""

# ruff: noqa: E402 (the guard below must run before the imports that follow it)
from .outputs.signals import guard_startup as _guard_startup

_guard_startup()  # the command line: Ctrl-C during the imports below exits 130, one line

from . import geometry, limits, robots
from .compiled.warmup import wait_compiled
from .controller import Controller, LimitRow
from .damping import FixedDamping, VariableDamping
from .exceptions import (
    DivergenceError,
    InputError,
    LimitWarning,
    ModelError,
    RedundancyError,
    ResourceError,
    ScenarioError,
    UnreachableError,
)
from .limits import (
    JointAccelerationLimit,
    JointPositionLimit,
    JointVelocityLimit,
    ObstacleLimit,
    SelfCollisionLimit,
)
from .motion import Linear, Periodic, Static, Waypoints
from .path import Path
from .robot import Robot
from .scenario import build_scenario, load_scenario
from .simulation import SimResult, simulate
from .solver import solve, solve_levels, solve_limited
from .tasks import (
    Configuration,
    FrameTask,
    JointLimitTask,
    JointTask,
    ObstacleTask,
    OrientationTask,
    PositionTask,
    PostureTask,
    RelativeFrameTask,
    SelfCollisionTask,
)
from .tasks.obstacles import MovingObstacle

__version__ = "0.1.0"

__all__ = [
    "Configuration",
    "Controller",
    "DivergenceError",
    "FixedDamping",
    "FrameTask",
    "InputError",
    "JointAccelerationLimit",
    "JointLimitTask",
    "JointPositionLimit",
    "JointTask",
    "JointVelocityLimit",
    "LimitRow",
    "LimitWarning",
    "Linear",
    "ModelError",
    "MovingObstacle",
    "ObstacleLimit",
    "ObstacleTask",
    "OrientationTask",
    "Path",
    "Periodic",
    "PositionTask",
    "PostureTask",
    "RedundancyError",
    "ResourceError",
    "RelativeFrameTask",
    "Robot",
    "ScenarioError",
    "SelfCollisionLimit",
    "SelfCollisionTask",
    "SimResult",
    "Static",
    "UnreachableError",
    "VariableDamping",
    "Waypoints",
    "build_scenario",
    "geometry",
    "limits",
    "load_scenario",
    "robots",
    "simulate",
    "solve",
    "solve_levels",
    "solve_limited",
    "wait_compiled",
]
