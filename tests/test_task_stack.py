"""The task stack: frame, position, orientation, posture, joint and relative tasks on any
link against finite differences and pinocchio, the compiled task table against the numpy
reference (WDLS and QP, paths, set_target between steps), and bad input."""

import numpy as np
import pytest

import redundancy as rd

H = 1e-6  # central-difference step (rad)
W = 1e-2  # fixed damping used by the comparisons


@pytest.fixture(scope="module")
def panda():
    return rd.robots.panda()


@pytest.fixture(scope="module")
def rediestro():
    return rd.robots.rediestro()


ROBOTS = ("panda", "rediestro")


def _robot(request, name):
    return request.getfixturevalue(name)


def _random_q(robot, rng, spread=None):
    lo = np.where(np.isfinite(robot.lower), robot.lower, -3.0)
    hi = np.where(np.isfinite(robot.upper), robot.upper, 3.0)
    if spread is None:
        return rng.uniform(lo + 0.05, hi - 0.05)
    return np.clip(robot.home + rng.uniform(-spread, spread, robot.n), lo + 0.05, hi - 0.05)


def _rot(rng):
    """A random rotation (3, 3)."""
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


def _pose(rng, scale=0.1):
    T = np.eye(4)
    T[:3, :3] = _rot(rng)
    T[:3, 3] = rng.uniform(-scale, scale, 3)
    return T


def _small(rng, scale):
    """A pose (4x4) within ``scale`` (m, and rad about a random axis) of the identity."""
    a = rng.normal(size=3)
    a *= rng.uniform(0, scale) / np.linalg.norm(a)
    phi = np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]]) / phi
    D = np.eye(4)
    D[:3, :3] = np.eye(3) + np.sin(phi) * K + (1 - np.cos(phi)) * K @ K
    D[:3, 3] = rng.uniform(-scale, scale, 3)
    return D


def _log(R):
    """Rotation vector of R (rad)."""
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    phi = np.arccos(c)
    v = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return v if phi < 1e-12 else v * phi / np.sin(phi)


def _config(robot, q):
    return rd.Configuration(robot, q)


def _fd_error(task, robot, q, qd):
    """Central difference of task.error along qd: d e / dt."""
    ep = task.error(_config(robot, q + H * qd), 0.0)
    em = task.error(_config(robot, q - H * qd), 0.0)
    return (ep - em) / (2 * H)


def _fd_omega(frame_of, robot, q, qd):
    """World angular velocity of a frame (frame_of(config) -> 4x4) along qd."""
    Rp = frame_of(_config(robot, q + H * qd))[:3, :3]
    Rm = frame_of(_config(robot, q - H * qd))[:3, :3]
    return _log(Rp @ Rm.T) / (2 * H)


def _fd_velocity(frame_of, robot, q, qd):
    pp = frame_of(_config(robot, q + H * qd))[:3, 3]
    pm = frame_of(_config(robot, q - H * qd))[:3, 3]
    return (pp - pm) / (2 * H)


def _close(a, b, tol=1e-6):
    np.testing.assert_allclose(a, b, rtol=0, atol=tol * max(1.0, np.abs(b).max()))


# ------------------------------------------------------------------ Jacobians vs FD


@pytest.mark.parametrize("name", ROBOTS)
def test_frame_task_jacobian_by_finite_differences(request, name):
    robot = _robot(request, name)
    rng = np.random.default_rng(1)
    for _ in range(4):
        q = _random_q(robot, rng)
        qd = rng.normal(size=robot.n)
        c = _config(robot, q)
        for k in (3, 4, robot.n - 1):
            for off in (rng.uniform(-0.1, 0.1, 3), _pose(rng)):
                task = rd.FrameTask(target=_pose(rng, 0.5), link=k, offset=off)
                T = task.frame(c)
                O = off if off.shape == (4, 4) else np.eye(4)
                if off.shape == (3,):
                    O[:3, 3] = off
                np.testing.assert_allclose(T, robot.frames(q)[k] @ O, rtol=0, atol=1e-14)
                J = task.frame_jacobian(c)
                assert not np.any(J[:, k:]), "joints past the link do not move it"
                # e_P = p_d - p with a fixed target: d e_P / dt = -J_P q_dot
                _close(_fd_error(task, robot, q, qd)[:3], -J[:3] @ qd)
                _close(_fd_omega(task.frame, robot, q, qd), J[3:] @ qd)
                tt = task.terms(c, 0.0)
                np.testing.assert_array_equal(tt.J, J)
                np.testing.assert_allclose(tt.rate, task.gain * task.error(c, 0.0))


@pytest.mark.parametrize("name", ROBOTS)
def test_position_and_orientation_task_on_a_link_by_index_and_name(request, name):
    robot = _robot(request, name)
    rng = np.random.default_rng(2)
    for _ in range(4):
        q = _random_q(robot, rng)
        qd = rng.normal(size=robot.n)
        c = _config(robot, q)
        off = rng.uniform(-0.1, 0.1, 3)
        target = rng.uniform(-0.5, 0.5, 3)
        pos = [rd.PositionTask(target=target, link=lk, offset=off) for lk in (4, "link4")]
        Rd = _pose(rng)
        ori = [rd.OrientationTask(target=Rd, link=lk) for lk in (4, "link4")]
        for a, b in (pos, ori):
            ta, tb = a.terms(c, 0.0), b.terms(c, 0.0)
            np.testing.assert_array_equal(ta.J, tb.J)
            np.testing.assert_array_equal(ta.rate, tb.rate)
        p_true = (robot.frames(q)[4][:3, :3] @ off) + robot.frames(q)[4][:3, 3]
        np.testing.assert_allclose(pos[0].error(c, 0.0), target - p_true, atol=1e-14)
        Jp = pos[0].terms(c, 0.0).J
        assert Jp.shape == (3, robot.n) and not np.any(Jp[:, 4:])
        _close(_fd_error(pos[0], robot, q, qd), -Jp @ qd)
        Jo = ori[0].terms(c, 0.0).J
        assert Jo.shape == (3, robot.n) and not np.any(Jo[:, 4:])
        _close(_fd_omega(ori[0].frame, robot, q, qd), Jo @ qd)
        # the default link is the end effector: the robot's own Jacobian
        tip = rd.FrameTask(target=np.eye(4))
        np.testing.assert_allclose(tip.frame_jacobian(c), robot.jacobian(q), atol=1e-14)


@pytest.mark.parametrize("name", ROBOTS)
def test_relative_frame_task_by_finite_differences(request, name):
    robot = _robot(request, name)
    rng = np.random.default_rng(3)
    for _ in range(4):
        q = _random_q(robot, rng)
        qd = rng.normal(size=robot.n)
        c = _config(robot, q)
        task = rd.RelativeFrameTask(link_a=robot.n, link_b=3, target=_pose(rng, 0.3),
                                    offset_a=rng.uniform(-0.1, 0.1, 3), offset_b=_pose(rng))
        J = task.jacobian(c)
        # the position part exactly: d e_P / dt = -J_P q_dot
        _close(_fd_error(task, robot, q, qd)[:3], -J[:3] @ qd)
        ka, Ta, kb, Tb = task.frames(robot)
        assert (ka, kb) == (robot.n, 3)

        def fa(cc, ka=ka, Ta=Ta):
            return cc.frames[ka] @ Ta

        def fb(cc, kb=kb, Tb=Tb):
            return cc.frames[kb] @ Tb

        # angular part: a's angular velocity minus b's
        _close(_fd_omega(fa, robot, q, qd) - _fd_omega(fb, robot, q, qd), J[3:] @ qd)
        # a's own velocity through the frame Jacobian, minus the target point's
        va = _fd_velocity(fa, robot, q, qd)
        vd = _fd_velocity(lambda cc, T=task.target: fb(cc) @ T, robot, q, qd)
        _close(va - vd, J[:3] @ qd)
        # at the target, moving both frames together costs nothing: joints before link b
        # move a and its target rigidly (away from it the world-axes error rotates)
        task.set_target(np.linalg.inv(fb(c)) @ fa(c))
        np.testing.assert_allclose(task.error(c), np.zeros(6), atol=1e-12)
        qd_b = np.zeros(robot.n)
        qd_b[:3] = rng.normal(size=3)
        _close(task.jacobian(c) @ qd_b, np.zeros(6), 1e-12)
        assert np.abs(task.jacobian(c) @ qd).max() > 1e-3


@pytest.mark.parametrize("name", ROBOTS)
def test_posture_and_joint_task_exact(request, name):
    robot = _robot(request, name)
    rng = np.random.default_rng(4)
    q = _random_q(robot, rng)
    qd = rng.normal(size=robot.n)
    c = _config(robot, q)
    ref = _random_q(robot, rng)
    post = rd.PostureTask(reference=ref, weight=2.0, gain=3.0)
    tt = post.terms(c, 0.0)
    np.testing.assert_array_equal(tt.J, np.eye(robot.n))
    np.testing.assert_allclose(tt.rate, 3.0 * (ref - q), rtol=1e-15)
    np.testing.assert_array_equal(tt.weight, np.full(robot.n, 2.0))
    _close(_fd_error(post, robot, q, qd), -qd, 1e-8)
    home = rd.PostureTask()
    np.testing.assert_allclose(home.error(c), robot.home - q, rtol=1e-15)
    names = robot.joint_names
    jt = rd.JointTask([1, names[4]], [0.3, -0.2], weight=[5.0, 7.0], gain=2.0)
    np.testing.assert_allclose(jt.error(c), [0.3 - q[1], -0.2 - q[4]], rtol=1e-15)
    _close(_fd_error(jt, robot, q, qd), -qd[[1, 4]], 1e-8)
    tj = jt.terms(c, 0.0)
    w = np.zeros(robot.n)
    w[[1, 4]] = 5.0, 7.0
    np.testing.assert_array_equal(tj.weight, w)
    np.testing.assert_allclose((tj.rate * (w > 0))[[1, 4]], 2.0 * jt.error(c), rtol=1e-15)


# ------------------------------------------------------------------ pinocchio

pin = None


@pytest.fixture(scope="module")
def ur5():
    global pin
    pin = pytest.importorskip("pinocchio")
    try:
        robot = rd.robots.arm("ur5", samples=0)
    except rd.ModelError:
        pytest.skip("example-robot-data is not installed")
    from redundancy.model.urdf import example_robot_data_dir

    path = example_robot_data_dir() / rd.robots.ARMS["ur5"].urdf
    model = pin.buildModelFromUrdf(str(path))
    return robot, model, model.createData()


# links of the UR5 URDF: on movable joints, and fixed to them (tool0, ee_link, base)
UR5_LINKS = ("shoulder_link", "upper_arm_link", "forearm_link", "wrist_2_link", "wrist_3_link",
             "tool0", "ee_link", "base")  # fmt: skip


def test_frame_jacobian_and_pose_match_pinocchio(ur5):
    robot, model, data = ur5
    base = robot.description.split(": ")[1].split(" -> ")[0]
    assert base == "base_link"
    fixed = {f.name for f in model.frames if f.type == pin.FIXED_JOINT}
    assert {"tool0", "ee_link", "base"} <= {model.frames[model.getFrameId(n)].name
                                            for n in UR5_LINKS}  # fmt: skip
    assert fixed, "the URDF has fixed joints"
    rng = np.random.default_rng(5)
    cols = [model.joints[model.getJointId(nm)].idx_v for nm in robot.joint_names]
    for _ in range(5):
        q = _random_q(robot, rng)
        qp = pin.neutral(model)
        for nm, qi in zip(robot.joint_names, q, strict=True):
            j = model.joints[model.getJointId(nm)]
            qp[j.idx_q] = qi
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        inv_base = np.linalg.inv(data.oMf[model.getFrameId(base, pin.BODY)].homogeneous)
        c = _config(robot, q)
        for link in UR5_LINKS:
            fid = model.getFrameId(link, pin.BODY)
            task = rd.FrameTask(target=np.eye(4), link=link)
            np.testing.assert_allclose(task.frame(c), inv_base @ data.oMf[fid].homogeneous,
                                       rtol=0, atol=1e-10, err_msg=link)  # fmt: skip
            Jp = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)
            Jp = Jp[:, cols]
            R = inv_base[:3, :3]
            np.testing.assert_allclose(task.frame_jacobian(c), np.vstack([R @ Jp[:3], R @ Jp[3:]]),
                                       rtol=0, atol=1e-10, err_msg=link)  # fmt: skip
        # an offset on a named link: pinocchio's frame Jacobian at that point
        off = _pose(rng)
        task = rd.FrameTask(target=np.eye(4), link="forearm_link", offset=off)
        fid = model.getFrameId("forearm_link", pin.BODY)
        Jp = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)[:, cols]
        Tw = data.oMf[fid].homogeneous @ off
        r = Tw[:3, 3] - data.oMf[fid].translation
        Jp[:3] -= np.cross(r[None, :], Jp[3:].T).T  # shift the reference point by r
        np.testing.assert_allclose(task.frame(c), inv_base @ Tw, rtol=0, atol=1e-10)
        np.testing.assert_allclose(task.frame_jacobian(c)[:3], inv_base[:3, :3] @ Jp[:3],
                                   rtol=0, atol=1e-10)  # fmt: skip


# ------------------------------------------------------------------ compiled vs reference


def _stack(robot, q, rng, scale=0.02):
    """One level of every table task, targets near the current frames."""
    c = _config(robot, q)

    def near(T):
        return T @ _small(rng, scale)

    off4 = _pose(rng, 0.05)
    f1 = rd.FrameTask(link=4, offset=rng.uniform(-0.05, 0.05, 3), position_weight=1e5)
    f1.set_target(near(f1.frame(c)))
    f2 = rd.FrameTask(link=6, offset=off4, position_weight=3e4, orientation_weight=[1, 2, 3.0])
    f2.set_target(near(f2.frame(c)))
    p3 = rd.PositionTask(target=c.frames[3][:3, 3] + rng.uniform(-scale, scale, 3),
                         link=3, weight=[1e4, 2e4, 3e4])  # fmt: skip
    o5 = rd.OrientationTask(target=near(c.frames[5]), link="link5", weight=50.0, gain=20.0)
    tip = rd.FrameTask(form="angle", position_weight=1e6)
    tip.set_target(near(tip.frame(c)))
    rel0 = rd.RelativeFrameTask(link_a=robot.n, link_b=2, target=np.eye(4), offset_b=off4,
                                position_weight=1e3, orientation_weight=10.0)  # fmt: skip
    rel = rd.RelativeFrameTask(link_a=robot.n, link_b=2, target=near(
        np.linalg.inv(rel0.frames(robot)[3]) @ np.linalg.inv(c.frames[2]) @ c.frames[-1]),
        offset_b=off4, position_weight=1e3, orientation_weight=10.0)  # fmt: skip
    post = rd.PostureTask(weight=rng.uniform(0.1, 2.0, robot.n), gain=2.0)
    joint = rd.JointTask([0, robot.joint_names[5]], rng.uniform(-0.5, 0.5, 2), weight=30.0)
    return [f1, f2, p3, o5, tip, rel, post, joint]


def _rel(a, b):
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


@pytest.mark.parametrize("name", ROBOTS)
def test_compiled_stack_equals_reference_wdls(request, name):
    robot = _robot(request, name)
    rng = np.random.default_rng(10)
    for trial in range(6):
        q = _random_q(robot, rng, spread=0.6)
        tasks = _stack(robot, q, rng)
        tasks = [tk for tk in tasks if rng.random() < 0.7] or tasks[:2]
        ctrl = rd.Controller(robot, tasks, rd.FixedDamping(W), solver="wdls")
        assert ctrl.n_levels == 1
        qd = ctrl.step(q, 0.0).copy()
        ref = rd.solve(_config(robot, q), tasks, rd.FixedDamping(W), 0.0)
        assert _rel(qd, ref) < 1e-9, (trial, qd, ref)
        c = _config(robot, q)
        for tk in tasks:  # every task's error, as the step saw it
            e = ctrl.task_error(tk)  # the shape of task.error's
            np.testing.assert_allclose(e, tk.error(c, 0.0), rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_compiled_stack_equals_reference_qp(request, name):
    robot = _robot(request, name)
    rng = np.random.default_rng(11)
    limits = [rd.JointVelocityLimit()]
    active = 0
    for trial, scale in enumerate((3e-4, 1e-3, 1e-2, 4e-2, 0.15, 0.4)):
        q = _random_q(robot, rng, spread=0.6)
        tasks = _stack(robot, q, rng, scale=scale)
        ctrl = rd.Controller(robot, tasks, rd.FixedDamping(W), solver="qp", limits=limits)
        qd = ctrl.step(q, 0.0).copy()
        ref, _ = rd.solve_limited(_config(robot, q), tasks, rd.FixedDamping(W), 0.0, limits)
        assert np.abs(qd - ref).max() < 1e-9 * max(1.0, np.abs(ref).max()), (trial, qd, ref)
        active += int(np.any(np.abs(ref) > robot.velocity * (1 - 1e-9)))
        assert np.all(np.abs(qd) <= robot.velocity * (1 + 1e-9))
    assert 0 < active < 6, "the speed limits are active in some trials, not all"


def test_table_tasks_follow_paths(panda):
    robot = panda
    rng = np.random.default_rng(12)
    q = _random_q(robot, rng, spread=0.4)
    c = _config(robot, q)
    T4, Tt = c.frames[4], c.frames[-1]
    R1 = Tt[:3, :3] @ rd.Path.hold(np.zeros(3), np.eye(3))(0.0)[1]
    p_main = rd.Path.linear(Tt[:3, 3], Tt[:3, :3], Tt[:3, 3] + [0.05, -0.02, 0.03], R1, 1.0)
    p_other = rd.Path.linear(T4[:3, 3], T4[:3, :3], T4[:3, 3] + [0.0, 0.04, -0.02],
                             T4[:3, :3] @ _pose(rng)[:3, :3], 2.0)  # fmt: skip
    Rb = Tt[:3, :3] @ _pose(rng)[:3, :3]
    p_ori = rd.Path.linear(Tt[:3, 3], Tt[:3, :3], Tt[:3, 3], Rb, 1.5)
    tasks = [
        rd.PositionTask(p_main),  # the book's main task: the pose stage
        rd.OrientationTask(p_ori),  # another path on the tip: the table
        rd.FrameTask(p_other, link=4, position_weight=1e5),
        rd.PositionTask(p_other, link=5, offset=[0.0, 0.05, 0.0], weight=1e4),
        rd.PostureTask(),
    ]
    ctrl = rd.Controller(robot, tasks, rd.FixedDamping(W))
    seen = []
    for t in (0.0, 0.3, 0.77, 1.2, 2.5):
        qd = ctrl.step(q, t).copy()
        ref = rd.solve(c, tasks, rd.FixedDamping(W), t)
        assert _rel(qd, ref) < 1e-9, t
        seen.append(qd)
        np.testing.assert_allclose(ctrl.task_error(tasks[2]), tasks[2].error(c, t), atol=1e-12)
    assert np.abs(seen[0] - seen[2]).max() > 1e-3, "the targets move along the paths"


def test_set_target_reaches_the_compiled_step(panda):
    robot = panda
    rng = np.random.default_rng(13)
    q = _random_q(robot, rng, spread=0.4)
    c = _config(robot, q)
    p0 = rd.Path.hold(c.frames[-1][:3, 3], c.frames[-1][:3, :3])
    main = rd.PositionTask(p0)
    frame = rd.FrameTask(target=c.frames[5], link=5, position_weight=1e5)
    pos = rd.PositionTask(target=c.frames[3][:3, 3], link=3, weight=1e4)
    pathed = rd.FrameTask(p0, link=6, offset=[0, 0, 0.1], position_weight=1e4)
    rel = rd.RelativeFrameTask(link_a=7, link_b=4, target=np.linalg.inv(c.frames[4]) @ c.frames[7])
    tasks = [main, frame, pos, pathed, rel, rd.PostureTask(weight=0.1)]
    for solver, limits in (("wdls", None), ("qp", [rd.JointVelocityLimit()])):
        ctrl = rd.Controller(robot, tasks, rd.FixedDamping(W), solver=solver, limits=limits)
        before = ctrl.step(q, 0.0).copy()
        for task, T in ((main, c.frames[-1][:3, 3] + [0.01, 0, -0.01]),
                        (frame, c.frames[5] @ _pose(rng, 0.01)),
                        (pos, c.frames[3][:3, 3] + [0.0, 0.01, 0.0]),
                        (pathed, c.frames[6] @ _pose(rng, 0.02)),
                        (rel, rel.target @ _pose(rng, 0.01))):  # fmt: skip
            task.set_target(T)
            qd = ctrl.step(q, 0.3).copy()
            if solver == "wdls":
                ref = rd.solve(c, tasks, rd.FixedDamping(W), 0.3)
            else:
                ref = rd.solve_limited(c, tasks, rd.FixedDamping(W), 0.3, limits)[0]
            assert _rel(qd, ref) < 1e-9, (solver, type(task).__name__)
            assert np.abs(qd - before).max() > 1e-6, "the new target changed the rates"
            before = qd
        for task in (main, frame, pos, pathed):  # back to the start for the next solver
            task.set_target(task.frame(c) if not isinstance(task, rd.PositionTask)
                            else task.frame(c)[:3, 3])  # fmt: skip
        rel.set_target(np.linalg.inv(c.frames[4]) @ c.frames[7])


# ------------------------------------------------------------------ bad input


def _one_line(exc, field):
    msg = str(exc.value)
    assert "\n" not in msg and field in msg, msg


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: rd.FrameTask(target=np.eye(4), link=99), "FrameTask.link"),
        (lambda: rd.FrameTask(target=np.eye(4), link="nolink"), "FrameTask.link"),
        (lambda: rd.PositionTask(target=np.zeros(3), link=99), "PositionTask.link"),
        (lambda: rd.OrientationTask(target=np.eye(4), link="nolink"), "OrientationTask.link"),
        (lambda: rd.RelativeFrameTask(link_a=99, link_b=2), "RelativeFrameTask.link_a"),
        (lambda: rd.RelativeFrameTask(link_a=7, link_b="nolink"), "RelativeFrameTask.link_b"),
        (lambda: rd.JointTask(["nojoint"], [0.0]), "JointTask.joints"),
        (lambda: rd.JointTask([99], [0.0]), "JointTask.joints"),
    ],
)
def test_unknown_link_or_joint_is_an_input_error(panda, make, field):
    task = make()
    with pytest.raises(rd.InputError) as e:
        rd.Controller(panda, [task])
    _one_line(e, field)
    with pytest.raises(rd.InputError) as e:
        rd.solve(_config(panda, panda.home), [task], rd.FixedDamping(W), 0.0)
    _one_line(e, field)


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: rd.FrameTask(target=np.eye(4), offset=np.zeros(2)), "FrameTask.offset"),
        (lambda: rd.FrameTask(target=np.eye(4), offset=np.eye(3)), "FrameTask.offset"),
        (lambda: rd.PositionTask(target=np.zeros(3), offset=np.zeros(2)), "PositionTask.offset"),
        (lambda: rd.OrientationTask(target=np.eye(4), offset=np.eye(3)), "OrientationTask.offset"),
        (lambda: rd.RelativeFrameTask(7, 2, offset_a=np.zeros(2)), "RelativeFrameTask.offset_a"),
        (lambda: rd.RelativeFrameTask(7, 2, offset_b=np.eye(3)), "RelativeFrameTask.offset_b"),
        (lambda: rd.FrameTask(target=np.eye(3)), "FrameTask.target"),
        (lambda: rd.FrameTask(target=np.zeros(3)), "FrameTask.target"),
        (lambda: rd.PositionTask(target=np.zeros(2)), "PositionTask.target"),
        (lambda: rd.OrientationTask(target=np.eye(3)), "OrientationTask.target"),
        (lambda: rd.RelativeFrameTask(7, 2, target=np.eye(3)), "RelativeFrameTask.target"),
        (lambda: rd.PositionTask(), "PositionTask.path"),
        (lambda: rd.OrientationTask(), "OrientationTask.path"),
        (lambda: rd.JointTask([0, 1], [0.0]), "JointTask.values"),
    ]
    + [
        (lambda p=p, mk=mk: mk(p), f"{nm}.priority")
        for p in (-1, 1.5, "0", True, 4, 7)
        for nm, mk in (
            ("FrameTask", lambda p: rd.FrameTask(target=np.eye(4), priority=p)),
            ("PositionTask", lambda p: rd.PositionTask(target=np.zeros(3), priority=p)),
            ("OrientationTask", lambda p: rd.OrientationTask(target=np.eye(4), priority=p)),
            ("PostureTask", lambda p: rd.PostureTask(priority=p)),
            ("JointTask", lambda p: rd.JointTask([0], [0.0], priority=p)),
            ("RelativeFrameTask", lambda p: rd.RelativeFrameTask(7, 2, priority=p)),
        )
    ],
)
def test_bad_task_fields_are_input_errors(make, field):
    with pytest.raises(rd.InputError) as e:
        make()
    _one_line(e, field)


def test_bad_set_target_is_an_input_error(panda):
    frame = rd.FrameTask(target=np.eye(4), link=4)
    pos = rd.PositionTask(target=np.zeros(3), link=4)
    ctrl = rd.Controller(panda, [frame, pos])
    for task, bad, field in ((frame, np.zeros(3), "FrameTask.target"),
                             (frame, np.eye(3), "FrameTask.target"),
                             (pos, np.zeros(2), "PositionTask.target")):  # fmt: skip
        with pytest.raises(rd.InputError) as e:
            task.set_target(bad)
        _one_line(e, field)
    ctrl.step(panda.home, 0.0)
    np.testing.assert_allclose(ctrl.task_error(frame)[:3], -panda.frames(panda.home)[4][:3, 3],
                               atol=1e-12)  # fmt: skip


def test_frame_task_without_path_or_target_is_an_input_error(panda):
    with pytest.raises(rd.InputError) as e:
        rd.Controller(panda, [rd.FrameTask(link=4)])
    _one_line(e, "FrameTask")
