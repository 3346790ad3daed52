"""Tasks of the configuration-control scheme: each yields (Jacobian, reference rate, weight).

Main task: :class:`PositionTask`, :class:`OrientationTask` (Sec. 3.3.2).
Additional tasks (Sec. 3.3.3): :class:`JointLimitTask`, :class:`ObstacleTask`,
:class:`SelfCollisionTask`. The solver (:func:`redundancy.solver.solve`) sums whatever
it is given; :class:`redundancy.Controller` compiles the same tasks into one call.
"""

from .base import Configuration, Task, TaskTerms
from .frame import FrameTask
from .joint_limits import JointLimitTask
from .obstacles import ObstacleTask
from .orientation import OrientationTask
from .position import PositionTask
from .posture import JointTask, PostureTask
from .relative import RelativeFrameTask
from .self_collision import SelfCollisionTask

__all__ = [
    "Configuration",
    "FrameTask",
    "JointTask",
    "PostureTask",
    "RelativeFrameTask",
    "JointLimitTask",
    "ObstacleTask",
    "OrientationTask",
    "PositionTask",
    "SelfCollisionTask",
    "Task",
    "TaskTerms",
]
