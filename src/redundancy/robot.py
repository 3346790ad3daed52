"""The :class:`Robot`: a serial arm's constants and its kinematics, in SI units.

A ``Robot`` holds only constants (chain placements, joint axes, limits, collision
bodies); every method is a plain function of a joint vector ``q`` (rad). Frames and
Jacobians are computed by the compiled kernels in :mod:`redundancy.compiled.kinematics`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from os import PathLike
from typing import IO, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validate import as_array, as_index, cut, describe, holds_bool
from .compiled import warmup as _warmup
from .exceptions import InputError, ModelError
from .model.dh import dh_chain


# init=False: the __init__ written out takes array-likes (a generated one would be typed by
# the fields, which hold the checked float64 arrays); it does what the generated one did
@dataclass(frozen=True, eq=False, init=False)
class Robot:
    """A serial revolute arm.

    Attributes:
        name: a short name.
        P: (n+1, 4, 4) fixed placements of the chain (see :mod:`redundancy.compiled.kinematics`).
        axes: (n, 3) unit joint axes, each in its joint frame.
        lower, upper: (n,) joint limits (rad); ``-inf``/``inf`` for none.
        velocity: (n,) joint speed limits (rad/s); ``inf`` for none.
        home: (n,) a reference configuration (rad).
        bodies: (m, 9) collision primitives in their link frame,
            rows ``[link, kind, x0, y0, z0, x1, y1, z1, radius]`` (m); ``link`` k means the
            primitive is fixed to frame ``frames(q)[k]`` (link 0 = base); kind 0 sphere,
            1 capsule, 2 flat cylinder (see :mod:`redundancy.geometry`).
        self_pairs: (k, 2) indices into ``bodies`` checked for self collision.
        characteristic_length: length (m) that makes position and orientation rows of the
            Jacobian commensurable (used by the variable damping and ``cond_scaled``).
        joint_names: names of the joints.
        description: where the numbers come from.
        joint_types: per joint "revolute" (q in rad) or "prismatic" (q in m, translating
            along its axis); empty means all revolute.
        body_links: for URDF arms, the URDF link each body comes from (else empty).
        pair_report: for URDF arms, the body pairs left out of ``self_pairs`` and why,
            ``((i, j), reason)`` (see :mod:`redundancy.model.pairs`).
        named_frames: for URDF arms, each link rigid with the chain: name -> (k, T), the
            link's frame is ``frames(q)[k] @ T`` (see :meth:`link_frame`).
    """

    name: str
    P: np.ndarray
    axes: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    home: np.ndarray
    bodies: np.ndarray = field(default_factory=lambda: np.zeros((0, 9)))
    self_pairs: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    characteristic_length: float = 0.0
    joint_names: tuple[str, ...] = ()
    description: str = ""
    joint_types: tuple[str, ...] = ()
    body_links: tuple[str, ...] = ()
    pair_report: tuple[tuple[tuple[int, int], str], ...] = ()
    named_frames: dict = field(default_factory=dict)

    def __init__(
        self,
        name: str,
        P: ArrayLike,
        axes: ArrayLike,
        lower: ArrayLike,
        upper: ArrayLike,
        velocity: ArrayLike,
        home: ArrayLike,
        bodies: ArrayLike = (),  # () as the field's default: no bodies, (0, 9)
        self_pairs: ArrayLike = (),  # no pairs, (0, 2)
        characteristic_length: float = 0.0,
        joint_names: tuple[str, ...] = (),
        description: str = "",
        joint_types: tuple[str, ...] = (),
        body_links: tuple[str, ...] = (),
        pair_report: tuple[tuple[tuple[int, int], str], ...] = (),
        named_frames: dict | None = None,  # None: {}
    ) -> None:
        given = locals()  # each field from the parameter of its name
        for f in fields(self):
            object.__setattr__(self, f.name, given[f.name])
        if named_frames is None:
            object.__setattr__(self, "named_frames", {})
        self.__post_init__()

    def __post_init__(self) -> None:
        for nm in ("P", "axes", "lower", "upper", "velocity", "home", "bodies"):
            value = getattr(self, nm)
            try:
                raw = np.asarray(value)
            except (TypeError, ValueError):
                raise ModelError(f"{nm}: must be numeric, got {describe(value)}") from None
            if raw.dtype.kind not in "iuf" or holds_bool(value):
                raise ModelError(f"{nm}: must be numeric, got {describe(value)}")
            object.__setattr__(self, nm, raw.astype(float))
        sp = np.asarray(self.self_pairs)
        if sp.size and (sp.dtype.kind not in "iu" or sp.ndim != 2 or sp.shape[1] != 2):
            raise ModelError("self_pairs: must be integer pairs of body indices, shape (k, 2)")
        object.__setattr__(self, "self_pairs", sp.astype(np.int64).reshape(-1, 2))
        same = self.self_pairs[self.self_pairs[:, 0] == self.self_pairs[:, 1]]
        if same.size:
            raise ModelError(f"self_pairs: pairs body {same[0, 0]} with itself")
        if self.axes.ndim != 2 or self.axes.shape[1] != 3:
            raise ModelError(f"axes: must have shape (n, 3), got {self.axes.shape}")
        n = self.axes.shape[0]
        jt = tuple(self.joint_types) or ("revolute",) * n
        if len(jt) != n or any(x not in ("revolute", "prismatic") for x in jt):
            raise ModelError(
                f"joint_types must list 'revolute' or 'prismatic' for each of the {n} joints"
            )
        object.__setattr__(self, "joint_types", jt)
        object.__setattr__(self, "jtype", np.array([1.0 if x == "prismatic" else 0.0 for x in jt]))
        for nm in ("P", "axes", "home"):
            if not np.all(np.isfinite(getattr(self, nm))):
                raise ModelError(f"{nm}: must be finite")
        if self.P.shape == (n + 1, 4, 4):
            R = self.P[:, :3, :3]
            rigid = np.allclose(R @ np.swapaxes(R, 1, 2), np.eye(3), atol=1e-6) and np.allclose(
                self.P[:, 3], [0, 0, 0, 1]
            )
            if not rigid:
                raise ModelError("P: the placements (base, DH links, tip) must be rigid transforms")
        if np.any(np.isnan(self.lower)) or np.any(np.isnan(self.upper)):
            raise ModelError("lower/upper: joint limits must not be NaN")
        if np.any(np.isnan(self.velocity)) or np.any(self.velocity < 0):
            raise ModelError("velocity: joint speed limits must be >= 0 (inf for none)")
        if self.bodies.size:
            b = self.bodies
            if b.ndim != 2 or b.shape[1] != 9 or not np.all(np.isfinite(b)):
                raise ModelError("bodies: must be finite rows [link, kind, p0, p1, radius]")
            if np.any(b[:, 8] < 0) or not np.all(np.isin(b[:, 1], (0, 1, 2))):
                raise ModelError("bodies: need kind 0, 1 or 2 and a radius >= 0")
            if not np.all(b[:, 0] == np.round(b[:, 0])):
                raise ModelError("bodies: link indices must be whole numbers")
        cl = self.characteristic_length
        if isinstance(cl, bool) or not isinstance(cl, int | float) or not np.isfinite(cl) or cl < 0:
            raise ModelError(
                f"characteristic_length: must be a finite length >= 0, got {describe(cl)}"
            )
        if self.P.shape != (n + 1, 4, 4):
            raise ModelError(f"P: must have shape ({n + 1}, 4, 4), got {self.P.shape}")
        norms = np.linalg.norm(self.axes, axis=1)
        if not np.allclose(norms, 1.0, atol=1e-9):
            raise ModelError("axes: joint axes must be unit vectors")
        for nm in ("lower", "upper", "velocity", "home"):
            if getattr(self, nm).shape != (n,):
                raise ModelError(f"{nm}: must have shape ({n},), got {getattr(self, nm).shape}")
        if np.any(self.lower > self.upper):
            raise ModelError("lower/upper: a joint has lower limit > upper limit")
        if self.bodies.size == 0:
            object.__setattr__(self, "bodies", np.zeros((0, 9)))
        if self.bodies.size and (self.bodies[:, 0].max() > n or self.bodies[:, 0].min() < 0):
            raise ModelError(f"bodies: a body is attached to a link outside 0..{n}")
        m = self.bodies.shape[0]
        if self.self_pairs.size and (self.self_pairs.min() < 0 or self.self_pairs.max() >= m):
            raise ModelError(f"self_pairs: index a body outside 0..{m - 1}")
        # frozen before the first kinematics call: the kernels then see one array type
        for arr in (self.P, self.axes, self.lower, self.upper, self.velocity, self.home):
            arr.setflags(write=False)
        if self.characteristic_length <= 0.0:
            # Default: mean distance between consecutive joint origins at home, a length
            # of the arm's own scale.
            F = self.frames(self.home)
            steps = np.linalg.norm(np.diff(F[:, :3, 3], axis=0), axis=1)
            object.__setattr__(self, "characteristic_length", float(max(steps.mean(), 1e-3)))
        if not self.joint_names:
            object.__setattr__(self, "joint_names", tuple(f"q{i + 1}" for i in range(n)))

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_dh(
        cls,
        a: ArrayLike,
        alpha: ArrayLike,
        d: ArrayLike,
        offset: ArrayLike | None = None,
        *,
        convention: str = "standard",
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        velocity: ArrayLike | None = None,
        home: ArrayLike | None = None,
        base: ArrayLike | None = None,
        tip: ArrayLike | None = None,
        name: str = "dh-arm",
        **kwargs: Any,
    ) -> Robot:
        """Build an arm from a revolute DH table (metres, radians).

        ``convention="standard"`` is the book's eq. (3.3.1) (Angeles' notation, ``d`` is
        the book's offset ``b_i``); ``"modified"`` is Craig's. Limits default to none.
        """
        P, axes = dh_chain(a, alpha, d, offset, convention=convention, base=base, tip=tip)
        n = axes.shape[0]

        def col(x, default, name):
            if x is None:
                return np.full(n, default)
            try:
                raw = np.asarray(x)
            except (TypeError, ValueError):
                raise ModelError(f"{name}: must be {n} numbers, got {describe(x)}") from None
            if raw.dtype.kind not in "iuf" or raw.size != n or holds_bool(x):
                raise ModelError(f"{name}: must be {n} numbers, got {describe(x)}")
            return raw.astype(float).ravel()

        return cls(
            name=name,
            P=P,
            axes=axes,
            lower=col(lower, -np.inf, "lower"),
            upper=col(upper, np.inf, "upper"),
            velocity=col(velocity, np.inf, "velocity"),
            home=col(home, 0.0, "home"),
            **kwargs,
        )

    @classmethod
    def from_urdf(
        cls,
        source: str | bytes | PathLike[str] | IO[str] | IO[bytes],
        base_link: str,
        tip_link: str,
        package_dirs: Sequence[str | PathLike[str]] = (),
        bodies: Sequence[Mapping[str, Any]] | None = None,
        *,
        srdf: str | PathLike[str] | IO[str] | IO[bytes] | None = None,
        self_pairs: Mapping[str, Sequence[Sequence[str]]] | None = None,
        home: str | ArrayLike | None = None,
        name: str | None = None,
    ) -> Robot:
        """Build an arm from the serial chain ``base_link`` -> ``tip_link`` of a URDF given
        as a path, as its text (ROS 2 ``robot_description``) or as a file object (metres,
        radians); see :func:`redundancy.model.urdf.load_urdf_robot` for every argument."""
        from .model.urdf import load_urdf_robot  # needs yourdfpy; imports Robot back

        return load_urdf_robot(
            source, base_link, tip_link, package_dirs=package_dirs, bodies=bodies,
            srdf=srdf, self_pairs=self_pairs, home=home, name=name,
        )  # fmt: skip

    # ------------------------------------------------------------------ kinematics
    @property
    def n(self) -> int:
        """Number of joints."""
        return self.axes.shape[0]

    def _q(self, q: ArrayLike) -> np.ndarray:
        return as_array(q, "q", (self.n,))

    def frames(self, q: ArrayLike) -> NDArray[np.float64]:
        """World frames {1}..{n+1} at ``q`` (rad): array (n+1, 4, 4), metres.

        ``frames(q)[i-1]`` is the book's frame {i}: its origin is p_i and joint i turns
        about its z axis (for DH arms); the last is the end-effector frame.
        """
        F = np.empty((self.n + 1, 4, 4))
        qa = np.array(self._q(q), dtype=np.float64)  # writable, so one compiled signature
        _warmup.call(
            "kinematics", "frames_into", self.P, self.axes, self.jtype, qa, F, np.empty((4, 4)),
        )  # fmt: skip
        return F

    def fk(self, q: ArrayLike) -> NDArray[np.float64]:
        """End-effector pose (4, 4) at ``q`` (rad), world frame, metres."""
        return self.frames(q)[-1]

    def _kinematics(self, q: np.ndarray):
        """(frames, world axes Z, origins O, end-effector Jacobian J) at a checked ``q``."""
        n = self.n
        F, Z, O, J = np.empty((n + 1, 4, 4)), np.empty((n, 3)), np.empty((n, 3)), np.empty((6, n))
        qa = np.array(q, dtype=np.float64)  # writable, so one compiled signature
        _warmup.call(
            "kinematics", "kinematics_into", self.P, self.axes, self.jtype, qa, F,
            np.empty((4, 4)), Z, O, J,
        )  # fmt: skip
        return F, Z, O, J

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """Geometric Jacobian (6, n) at ``q``: rows linear velocity (m/s) of the
        end-effector origin, then angular velocity (rad/s), both in the world frame
        (eqs. 3.3.3 and 3.3.5)."""
        return self._kinematics(self._q(q))[3]

    def link_frame(self, link: int | str, name: str = "link") -> tuple[int, np.ndarray]:
        """(k, T): the frame of ``link`` is ``frames(q)[k] @ T`` (4x4, m).

        ``link`` is an index k into ``frames(q)`` (0 the base, n the end effector), the name
        ``"link<k>"`` of one, or, for URDF arms, the name of any link rigid with the chain
        (``named_frames``). An unknown link is a one-line error naming ``name``."""
        if isinstance(link, str):
            if link in self.named_frames:
                k, T = self.named_frames[link]
                return int(k), np.array(T, dtype=float)
            if link.startswith("link") and link[4:].isdigit() and int(link[4:]) <= self.n:
                return int(link[4:]), np.eye(4)
            known = list(self.named_frames) or [f"link0..link{self.n}"]
            raise InputError(
                f"{name}: {self.name} has no link {link!r} (links: {cut(', '.join(known))})"
            )
        if isinstance(link, bool) or not isinstance(link, int | np.integer):
            raise InputError(f"{name}: must be a link index or name, got {describe(link)}")
        if not 0 <= int(link) <= self.n:
            raise InputError(
                f"{name}: {self.name} has links 0..{self.n} (0 base, {self.n} end effector), "
                f"got {int(link)}"
            )
        return int(link), np.eye(4)

    def point_jacobian(self, q: ArrayLike, link: int, point: ArrayLike) -> NDArray[np.float64]:
        """Linear Jacobian (3, n) of a world ``point`` (m) fixed to ``link`` (0 = base):
        columns beyond the link are zero (eqs. 3.3.13-3.3.14)."""
        q = self._q(q)
        link = as_index(link, "link", 0, self.n)
        p = as_array(point, "point", (3,))
        n = self.n
        _, Z, O, _ = self._kinematics(q)
        Jp = np.empty((3, n))
        _warmup.call(
            "kinematics", "point_jacobian_into", Z, O, self.jtype, int(link),
            np.array(p, dtype=np.float64), Jp,
        )  # fmt: skip
        return Jp

    def bodies_world(self, q: ArrayLike) -> NDArray[np.float64]:
        """The collision bodies at ``q`` as world-frame packed rows (m, 8):
        ``[kind, x0, y0, z0, x1, y1, z1, radius]`` (m)."""
        F = self.frames(q)
        out = np.empty((self.bodies.shape[0], 8))
        for j, row in enumerate(self.bodies):
            T = F[int(row[0])]
            out[j, 0] = row[1]
            out[j, 1:4] = T[:3, :3] @ row[2:5] + T[:3, 3]
            out[j, 4:7] = T[:3, :3] @ row[5:8] + T[:3, 3]
            out[j, 7] = row[8]
        return out

    def with_self_pairs(
        self, add: Iterable[ArrayLike] = (), drop: Iterable[ArrayLike] = ()
    ) -> Robot:
        """A copy with self-collision pairs (body indices) added and/or dropped."""
        from dataclasses import replace

        def pair(p):
            if len(p) != 2 or not all(
                isinstance(i, int | np.integer) and not isinstance(i, bool) for i in p
            ):
                raise ModelError(f"self_pairs: must be pairs of body indices, got {describe(p)}")
            return tuple(sorted(int(i) for i in p))

        add = [pair(p) for p in add]
        drop = {pair(p) for p in drop}
        pairs = [tuple(p) for p in self.self_pairs.tolist() if tuple(p) not in drop]
        pairs += add
        arr = np.array(sorted(set(pairs)), dtype=np.int64).reshape(-1, 2)
        return replace(self, self_pairs=arr)

    def within_limits(self, q: ArrayLike, tol: float = 0.0) -> bool:
        """True when every joint of ``q`` is inside its limits (rad)."""
        q = self._q(q)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, n={self.n}, bodies={self.bodies.shape[0]})"
