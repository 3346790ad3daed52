"""Hard limits: inequality constraints of the QP mode (``Controller(..., solver="qp")``).

The book's scheme (WDLS) treats every additional task as a weighted wish; with the QP mode
the same weighted objective is minimised subject to these limits, which hold whenever
they can (and are relaxed by the least amount, and reported, when they cannot):

* :class:`JointPositionLimit` -- q stays within its limits over the next control period;
* :class:`JointVelocityLimit` -- |q_dot_i| <= v_i;
* :class:`JointAccelerationLimit` -- |q_dot_i - q_dot_prev,i| <= a_i dt;
* :class:`ObstacleLimit`, :class:`SelfCollisionLimit` -- velocity dampers on the distances
  (Faverjon-Tournassoud), the obstacle's own velocity fed forward.

One module per limit, with its math and (for the collision limits) a plain-numpy reference
of the rows the compiled stage (:mod:`redundancy.compiled.stages.limits`) builds;
``joint_interval`` is the reference of the joint bounds, ``damper`` the shared damper.
"""

from .joint_acceleration import DEFAULT_ACCELERATION_FACTOR, JointAccelerationLimit
from .joint_interval import joint_interval
from .joint_position import JointPositionLimit
from .joint_velocity import JointVelocityLimit
from .obstacles import ObstacleLimit
from .self_collision import SelfCollisionLimit

__all__ = [
    "DEFAULT_ACCELERATION_FACTOR",
    "JointAccelerationLimit",
    "JointPositionLimit",
    "JointVelocityLimit",
    "ObstacleLimit",
    "SelfCollisionLimit",
    "default_limits",
    "joint_interval",
]


def default_limits(robot, obstacles: bool) -> list:
    """The limits ``solver="qp"`` uses when none are given: the robot's joint position limits,
    its speed limits where it has them, its acceleration limits where its file gives them,
    an :class:`ObstacleLimit` when there are obstacles and a :class:`SelfCollisionLimit`
    when the robot has self pairs."""
    import numpy as np

    out: list = [JointPositionLimit()]
    if np.all(np.isfinite(robot.velocity)) and np.all(robot.velocity > 0):
        out.append(JointVelocityLimit())
    acc = getattr(robot, "acceleration", None)
    if acc is not None and np.size(acc) and np.all(np.isfinite(acc)):
        out.append(JointAccelerationLimit())
    if obstacles:
        out.append(ObstacleLimit())
    if robot.self_pairs.shape[0]:
        out.append(SelfCollisionLimit())
    return out
