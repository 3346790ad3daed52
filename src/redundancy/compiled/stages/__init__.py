"""The compiled control step, one stage per module, in the order the step runs them.

=================  ========================================================  ==============
stage              what it adds                                              book
=================  ========================================================  ==============
``kinematics``     frames, joint axes and origins, end-effector Jacobian     3.3.1-3.3.5
``pose``           e_P, e_O, reference rates; J^T W J and J^T W x_r to A, b  3.3.3-3.3.11
``damping``        W_v (fixed, or ~ 1/sigma_min) to A; condition numbers     3.3.7, Fig 3.14
``joint_limits``   the joint-limit avoidance rows (soft)                     Sec. 3.3.3
``bodies``         the arm's collision primitives in the world               --
``obstacles``      exact arm-obstacle distances; the obstacle rows (soft)    3.3.12-3.3.15
``self_collision`` exact self distances; the self-collision rows (soft)      Sec. 3.3.4
``limits``         hard limits as QP bounds and rows (solver "qp")           ours
``solve``          A q_dot = b (WDLS) or the QP with the hard limits          3.3.7 / ours
=================  ========================================================  ==============

A stage is a plain ``@njit`` function over arrays cut from the controller's workspace; it
allocates nothing. A new task or limit is one module here and one call in
:func:`redundancy.compiled.step.step`. Stages called once whose callees are big (the
distance and QP stages, damping) are marked ``inline="always"``: numba then compiles them
inside the step instead of emitting their whole call tree once more in a library of their
own (docs/performance.md, "First run"). Kinematics lives in
:mod:`redundancy.compiled.kinematics`, the distances in :mod:`redundancy.compiled.distance`,
the QP solver in :mod:`redundancy.compiled.qp`.
"""


def _locate() -> None:
    """A plain function of this folder: numba's cache locator is asked where the stages'
    kernels go (compiled.warmup)."""
