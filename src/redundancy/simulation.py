"""Kinematic simulation (Sec. 3.3.2.3): integrate the controller's q_dot with a fixed step.

    q_{k+1} = q_k + dt q_dot(q_k, t_k)       (explicit Euler, dt = 10 ms in the book)

The simulator drives the same compiled :class:`~redundancy.Controller` a robot would run.
A run that is interrupted (Ctrl-C) or diverges (non-finite rates, a tracked target that
runs out of reach) keeps every step logged so far and says where and why it stopped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._validate import as_array, as_scalar
from .compiled import layout as L
from .controller import Controller
from .exceptions import DivergenceError, InputError


@dataclass
class SimResult:
    """The log of a run.

    Attributes:
        columns: name -> array over the steps taken (see :data:`LOG_COLUMNS`).
        frames: (T, n+1, 4, 4) world frames at each logged step (m).
        obstacles, obstacle_soi: (T, o, 8) world obstacle rows per step.
        desired: (T, 3) desired end-effector positions (m).
        critical: (T, c, 7) active critical-point pairs [pa, pb, h] (NaN rows when unused).
        active: per step, a ';'-joined list of the active constraints.
        completed: True when the run reached its end time.
        stop_reason: why it stopped early ('' when completed).
    """

    columns: dict
    frames: np.ndarray
    obstacles: np.ndarray
    obstacle_soi: np.ndarray
    desired: np.ndarray
    critical: np.ndarray
    active: list = field(default_factory=list)
    completed: bool = True
    stop_reason: str = ""

    @property
    def t(self) -> np.ndarray:
        return self.columns["t"]

    def __len__(self) -> int:
        return len(self.columns["t"])


def _names(n: int) -> list[str]:
    return (
        ["t"]
        + [f"q{i + 1}" for i in range(n)]
        + [f"qd{i + 1}" for i in range(n)]
        + [
            "px",
            "py",
            "pz",
            "ep_norm",
            "eo_norm",
            "cond",
            "wv",
            "cond_scaled",
            "sigma_min",
            "epx",
            "epy",
            "epz",
            "eox",
            "eoy",
            "eoz",
            "pdx",
            "pdy",
            "pdz",
            "dmin_obstacle",
            "dmin_self",
            "qd_norm",
            "n_active",
            "penetration",
        ]
    )


def simulate(
    controller: Controller,
    q0,
    duration: float,
    dt: float = 0.01,
    *,
    max_position_error: float | None = None,
    progress: bool = False,
) -> SimResult:
    """Run ``controller`` from ``q0`` (rad) for ``duration`` s with step ``dt`` s.

    Args:
        max_position_error: stop with 'target out of reach' when |e_P| exceeds it (m);
            None never stops on the error.
        progress: show a progress bar (tqdm) when the run takes longer than about 1 s.
    """
    if not isinstance(controller, Controller):
        raise InputError(
            f"simulate needs a controller (redundancy.Controller), got {type(controller).__name__}"
        )
    robot = controller.robot
    n = robot.n
    q = as_array(q0, "q0", (n,)).copy()
    T = as_scalar(duration, "duration", positive=True)
    h = as_scalar(dt, "dt", positive=True)
    if h > T:
        raise InputError(f"dt ({h} s) must not exceed the duration ({T} s)")
    controller.dt = h  # the hard limits look one control period ahead
    steps = int(round(T / h)) + 1
    if steps > 10_000_000:
        raise InputError(f"duration / dt = {steps - 1} steps: more than the 1e7 a run may take")
    if max_position_error is not None:
        max_position_error = as_scalar(max_position_error, "max_position_error", positive=True)
    names = _names(n)
    data = np.full((steps, len(names)), np.nan)
    o = controller.obst.shape[0]
    frames = np.full((steps, n + 1, 4, 4), np.nan)
    obst = np.zeros((steps, o, 8))
    soi = np.zeros((steps, o, 8))
    cmax = controller.crit.shape[0]
    crit = np.full((steps, cmax, 7), np.nan)
    active: list[str] = []
    bar = None
    if progress:
        from tqdm import tqdm

        try:  # compile (or load) the kernel first, so the bar's rate means something
            controller.update_obstacles(0.0)
            controller.step(q, 0.0)
        except DivergenceError:
            pass  # reported by the loop below

        bar = tqdm(total=steps, unit="step", delay=1.0, leave=False)
    stop = ""
    k = 0
    d = controller.diag
    try:
        for k in range(steps):
            t = k * h
            controller.update_obstacles(t)
            try:
                qd = controller.step(q, t)
            except DivergenceError as exc:
                stop = str(exc)
                break
            frames[k] = controller.frames  # computed by the step itself
            row = data[k]
            row[0] = t
            row[1 : 1 + n] = q
            row[1 + n : 1 + 2 * n] = qd
            j = 1 + 2 * n
            row[j : j + 3] = d[L.D_P : L.D_P + 3]
            row[j + 3] = d[L.D_EPN]
            row[j + 4] = d[L.D_EON]
            row[j + 5] = d[L.D_COND]
            row[j + 6] = d[L.D_WV]
            row[j + 7] = d[L.D_CONDS]
            row[j + 8] = d[L.D_SMIN]
            row[j + 9 : j + 12] = d[L.D_EP : L.D_EP + 3]
            row[j + 12 : j + 15] = d[L.D_EO : L.D_EO + 3]
            row[j + 15 : j + 18] = d[L.D_PD : L.D_PD + 3]
            row[j + 18] = d[L.D_DOBS]
            row[j + 19] = d[L.D_DSELF]
            row[j + 20] = d[L.D_QDN]
            row[j + 21] = d[L.D_NACT]
            row[j + 22] = d[L.D_PEN]
            if o:
                obst[k] = controller.obst[:, L.O_REAL : L.O_REAL + 8]
                soi[k] = controller.obst[:, L.O_SOI : L.O_SOI + 8]
            tags = []
            for c, con in enumerate(controller.active()):
                if con.kind == "joint":
                    tags.append(f"joint{con.i + 1}")
                else:
                    tags.append(f"{con.kind}:{con.i}-{con.j}")
                    crit[k, c, :3], crit[k, c, 3:6], crit[k, c, 6] = con.pa, con.pb, con.h
            active.append(";".join(tags))
            if max_position_error is not None and d[L.D_EPN] > max_position_error:
                stop = (
                    f"target out of reach at t={t:.3f} s: position error "
                    f"{d[L.D_EPN]:.3f} m > {max_position_error} m"
                )
                k += 1
                break
            if not np.all(np.isfinite(qd)):
                stop = f"non-finite joint rates at t={t:.3f} s"
                k += 1
                break
            q += h * qd
            if bar is not None:
                bar.update(1)
        else:
            k = steps
    except KeyboardInterrupt:
        stop = f"interrupted (Ctrl-C) at t={k * h:.3f} s"
    finally:
        if bar is not None:
            bar.close()
    cols = {name: data[:k, i].copy() for i, name in enumerate(names)}
    return SimResult(
        columns=cols,
        frames=frames[:k],
        obstacles=obst[:k],
        obstacle_soi=soi[:k],
        desired=data[:k, names.index("pdx") : names.index("pdx") + 3].copy(),
        critical=crit[:k],
        active=active[:k],
        completed=stop == "",
        stop_reason=stop,
    )
