"""URDF files to the chain arrays of a :class:`~redundancy.Robot` (lengths in metres, angles
in radians).

The file is parsed with `yourdfpy <https://github.com/clemense/yourdfpy>`_ (a plain-Python
URDF parser on lxml, no ROS or C++ needed) and meshes are read with trimesh; both are runtime
dependencies of this module only. The serial chain from ``base_link`` to ``tip_link`` maps
onto the chain convention of :mod:`redundancy.compiled.kinematics`:

* ``P[0]``: ``base_link`` to the frame of the first movable joint (fixed joints folded in,
  then the joint's ``<origin>``);
* ``axes[i]``: the joint's ``<axis>`` (normalised), in the joint frame;
* ``P[i]``: the child link of movable joint i to the frame of movable joint i+1;
* ``P[n]``: the child link of the last movable joint to ``tip_link``.

So ``robot.frames(q)[k]`` (k >= 1) is the URDF child link of movable joint k times ``P[k]``;
the world frame is the frame of ``base_link``. Collision shapes of a link are re-expressed in
that frame (multiplied by ``inv(P[k])``). See docs/urdf.md for the details and limitations.
"""

from __future__ import annotations

import dataclasses
import io
import math
import os
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ModelError
from .files import KINDS

if TYPE_CHECKING:
    from ..robot import Robot

SUPPORTED = ("revolute", "continuous", "prismatic", "fixed")
_PAD = 1e-9  # m added to fitted radii so every vertex stays inside after rounding
_OVERRIDE_KEYS = {"link", "kind", "p0", "p1", "center", "radius"}
_ERD = "example-robot-data"
# Fitted primitive per (mesh file, scale), with the file's mtime: a mesh shared by several
# links or arms (and every reload of an arm) is fitted once per process.
_FITS: dict[tuple[str, str], tuple[tuple[int, np.ndarray, np.ndarray, float], int]] = {}


@dataclass(frozen=True)
class _Chain:
    """The chain between two links: placements, the movable joints and which links ride on
    which chain link (``groups[link_name] = (k, T)``, T the link's frame in the URDF frame
    ``anchors[k]``)."""

    P: np.ndarray
    joints: list
    anchors: list[str]
    groups: dict[str, tuple[int, np.ndarray]]


# ----------------------------------------------------------------------------- parsing
def _read_source(source) -> tuple[bytes | None, Path | None, str]:
    """``(text, file, label)`` of a URDF given as a path, as its text or as a file object:
    text is None for a path (read later), file is None for text without a file."""
    if hasattr(source, "read"):
        data = source.read()
        name = getattr(source, "name", None)
        f = Path(name) if isinstance(name, str) and Path(name).is_file() else None
        data = data.encode() if isinstance(data, str) else data
        return data, f, f.name if f else "<urdf file object>"
    if isinstance(source, bytes):
        return source, None, "<urdf string>"
    if isinstance(source, str) and (source.lstrip().startswith("<") or "<robot" in source):
        return source.encode(), None, "<urdf string>"
    f = Path(source)
    return None, f, f.name


def _parse(source):
    """Parse a URDF (path, text or file object) with yourdfpy; returns
    ``(urdf, capsules, file or None, label)``, where ``capsules`` holds
    ``(link name, collision index)`` of the ``<capsule>`` shapes.

    yourdfpy rejects ``<capsule>`` (a Gazebo/Drake extension), so such shapes are renamed to
    ``<cylinder>`` (same ``radius`` and ``length`` attributes) before parsing and remembered.
    """
    try:
        import yourdfpy
        from lxml import etree
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ModelError(f"URDF support needs yourdfpy ({exc})") from None
    data, path, label = _read_source(source)
    try:
        if data is None:
            if not path.is_file():
                raise ModelError(f"URDF file not found: {path}")
            root = etree.parse(str(path), etree.XMLParser(remove_blank_text=True)).getroot()
        else:
            root = etree.fromstring(data, etree.XMLParser(remove_blank_text=True))
    except etree.XMLSyntaxError as exc:
        raise ModelError(f"{label}: not valid XML ({_line(exc)})") from None
    capsules = set()
    for link in root.findall("link"):
        for k, col in enumerate(link.findall("collision")):
            for g in col.findall("geometry/capsule"):
                g.tag = "cylinder"
                capsules.add((link.get("name"), k))
    try:
        urdf = yourdfpy.URDF.load(
            io.BytesIO(etree.tostring(root)), build_scene_graph=False, load_meshes=False
        )
    except Exception as exc:  # yourdfpy raises bare KeyError/ValueError/AttributeError
        raise ModelError(
            f"{label}: malformed URDF ({type(exc).__name__}: {_line(exc)})"
        ) from None
    return urdf, capsules, path, label


def _line(exc: BaseException) -> str:
    """First line of an exception's message (errors here are one line)."""
    msg = str(exc).strip()
    return msg.splitlines()[0] if msg else type(exc).__name__


def _origin(T) -> np.ndarray:
    return np.eye(4) if T is None else np.asarray(T, dtype=float)


def _chain(urdf, fname: str, base_link: str, tip_link: str) -> _Chain:
    """Walk from ``tip_link`` up to ``base_link`` and fold fixed joints into placements."""
    links = {lk.name for lk in urdf.robot.links}
    for role, nm in (("base_link", base_link), ("tip_link", tip_link)):
        if nm not in links:
            raise ModelError(f"{fname}: {role} {nm!r} is not a link of the URDF")
    parent_joint: dict[str, object] = {}
    children: dict[str, list] = {}
    for j in urdf.robot.joints:
        if j.child in parent_joint:
            raise ModelError(f"{fname}: link {j.child!r} has two parent joints (not a tree)")
        parent_joint[j.child] = j
        children.setdefault(j.parent, []).append(j)
    path = []
    link = tip_link
    while link != base_link:
        j = parent_joint.get(link)
        if j is None or len(path) > len(parent_joint):
            raise ModelError(
                f"{fname}: tip_link {tip_link!r} is not downstream of base_link "
                f"{base_link!r} (they are not on one serial chain)"
            )
        path.append(j)
        link = j.parent
    path.reverse()
    for j in path:
        if j.type not in SUPPORTED:
            raise ModelError(f"{fname}: joint {j.name!r} has unsupported type {j.type!r}")
        if j.type != "fixed" and j.mimic is not None:
            raise ModelError(f"{fname}: joint {j.name!r} is a mimic joint (unsupported)")
    movable = [j for j in path if j.type != "fixed"]
    if not movable:
        raise ModelError(
            f"{fname}: no revolute, continuous or prismatic joint between base_link "
            f"{base_link!r} and tip_link {tip_link!r}"
        )

    P: list[np.ndarray] = []
    anchors = [base_link]
    groups: dict[str, tuple[int, np.ndarray]] = {base_link: (0, np.eye(4))}
    T = np.eye(4)  # current link in the frame of the current anchor link
    for j in path:
        O = _origin(j.origin)
        if j.type == "fixed":
            T = T @ O
            groups[j.child] = (len(P), T)
        else:
            P.append(T @ O)
            T = np.eye(4)
            anchors.append(j.child)
            groups[j.child] = (len(P), T)
    P.append(T)

    # Links hanging off the chain by fixed joints only are rigid with their chain link.
    on_path = {id(j) for j in path}
    todo = list(groups)
    while todo:
        nm = todo.pop()
        k, Tl = groups[nm]
        for j in children.get(nm, []):
            if id(j) not in on_path and j.type == "fixed" and j.child not in groups:
                groups[j.child] = (k, Tl @ _origin(j.origin))
                todo.append(j.child)
    return _Chain(np.array(P), movable, anchors, groups)


def _limits(joints: list, fname: str) -> tuple[np.ndarray, ...]:
    """Axes, lower/upper (rad), velocity (rad/s) of the movable joints."""
    n = len(joints)
    axes = np.empty((n, 3))
    lower = np.full(n, -np.inf)
    upper = np.full(n, np.inf)
    vel = np.full(n, np.inf)
    for i, j in enumerate(joints):
        a = np.asarray(j.axis if j.axis is not None else (1.0, 0.0, 0.0), dtype=float)
        na = float(np.linalg.norm(a))
        if a.shape != (3,) or not np.isfinite(na) or na < 1e-12:
            raise ModelError(f"{fname}: joint {j.name!r} has an invalid axis {a.tolist()}")
        axes[i] = a / na
        lim = j.limit
        if j.type in ("revolute", "prismatic"):  # prismatic limits in m, m/s
            if lim is None:
                raise ModelError(f"{fname}: {j.type} joint {j.name!r} has no <limit>")
            # The URDF spec defaults missing lower/upper to 0.
            lower[i] = 0.0 if lim.lower is None else float(lim.lower)
            upper[i] = 0.0 if lim.upper is None else float(lim.upper)
            if not lower[i] < upper[i]:
                raise ModelError(
                    f"{fname}: joint {j.name!r} has lower limit {lower[i]:g} >= "
                    f"upper limit {upper[i]:g}"
                )
        if lim is not None and lim.velocity is not None:
            v = float(lim.velocity)
            if v < 0 or not math.isfinite(v):
                raise ModelError(f"{fname}: joint {j.name!r} has velocity limit {v:g}")
            vel[i] = v if v > 0 else np.inf  # velocity="0" is a common "unspecified"
    return axes, lower, upper, vel


# ----------------------------------------------------------------------------- meshes
def installed_share_dirs() -> list[Path]:
    """``share/`` directories of installed packages: cmeel wheels (``cmeel.prefix/share``
    under each ``sys.path`` entry, where example-robot-data installs), ``AMENT_PREFIX_PATH``
    entries, and ``sys.prefix/share``. Existing directories only, without duplicates."""
    cands = [Path(p) / "cmeel.prefix" / "share" for p in sys.path if p]
    ament = os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)
    cands += [Path(p) / "share" for p in ament if p]
    cands.append(Path(sys.prefix) / "share")
    out: list[Path] = []
    for d in cands:
        if d.is_dir() and d not in out:
            out.append(d)
    return out


def example_robot_data_dir() -> Path:
    """The installed ``example-robot-data`` package directory (it holds ``robots/``).

    Its PyPI wheel is a cmeel package: the data sit in ``<site-packages>/cmeel.prefix/
    share/example-robot-data``. The wheel's metadata locates it; failing that, every
    :func:`installed_share_dirs` entry is tried. ModelError when it is not installed.
    """
    cands = []
    try:
        rel = Path("cmeel.prefix") / "share" / _ERD
        cands.append(Path(metadata.distribution(_ERD).locate_file(rel)))
    except metadata.PackageNotFoundError:
        pass
    cands += [d / _ERD for d in installed_share_dirs()]
    for d in cands:
        if (d / "robots").is_dir():
            return d
    raise ModelError(f"the {_ERD!r} package is not installed: pip install {_ERD}")


def _search_dirs(urdf_dir: Path | None, package_dirs: Iterable[str | Path]):
    """Where ``package://`` URIs are looked up, in order, as ``(label, [dirs])``."""
    ros = [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    above = [] if urdf_dir is None else [urdf_dir.resolve(), *urdf_dir.resolve().parents]
    return (
        ("package_dirs", [Path(d) for d in package_dirs]),
        ("ROS_PACKAGE_PATH", ros),
        ("folders above the URDF", above),
        ("installed packages", installed_share_dirs()),
    )


def resolve_uri(
    uri: str, urdf_dir: Path | None, package_dirs: Iterable[str | Path] = ()
) -> Path:
    """File of a URDF mesh reference.

    ``package://pkg/rest`` is looked up in a directory ``d`` as ``d/pkg/rest`` (or
    ``d/rest`` when ``d`` is named ``pkg``), trying in order: ``package_dirs``, the
    ``ROS_PACKAGE_PATH`` entries, the URDF's folder and every folder above it, and the
    ``share/`` folders of installed packages (:func:`installed_share_dirs`, where
    example-robot-data lives). ``file://`` and absolute paths are used as they are, other
    paths are relative to the URDF's folder (the working directory for a URDF string).
    An unresolved package is a one-line ModelError that lists where it looked.
    """
    if uri.startswith("package://"):
        pkg, _, rest = uri[len("package://") :].partition("/")
        looked = []
        for label, dirs in _search_dirs(urdf_dir, package_dirs):
            for d in dirs:
                for cand in (d / pkg / rest, d / rest if d.name == pkg else None):
                    if cand is not None and cand.is_file():
                        return cand
            looked.append(f"{label} [{', '.join(str(d) for d in dirs) or 'none'}]")
        raise ModelError(
            f"cannot resolve {uri!r}: no package {pkg!r} holding it; looked in "
            + "; ".join(looked)
            + " (pass package_dirs=[the folder that holds "
            + f"{pkg!r}])"
        )
    if uri.startswith("file://"):
        uri = uri[len("file://") :]
    p = Path(uri)
    return p if p.is_absolute() or urdf_dir is None else urdf_dir / p


def _mesh_vertices(mesh, urdf_dir: Path | None, package_dirs: Sequence[str | Path]) -> np.ndarray:
    """Vertices (k, 3) of a ``<mesh>`` in its own frame (m), scale applied."""
    import trimesh

    f = resolve_uri(mesh.filename, urdf_dir, package_dirs)
    if not f.is_file():
        raise ModelError(f"mesh file not found: {f} (from {mesh.filename!r})")
    try:
        V = np.asarray(trimesh.load(str(f), force="mesh").vertices, dtype=float)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise ModelError(f"cannot load mesh {f}: {_line(exc)}") from None
    if V.ndim != 2 or V.shape[0] == 0 or not np.all(np.isfinite(V)):
        raise ModelError(f"cannot load mesh {f}: no (finite) vertices")
    scale = 1.0 if mesh.scale is None else np.asarray(mesh.scale, dtype=float)
    if np.shape(scale) not in ((), (3,)):
        raise ModelError(f"mesh {mesh.filename!r}: scale must be 1 or 3 numbers")
    return V * scale


# ----------------------------------------------------------------------------- fitting
def _circumcircle(a, b, c):
    """Circle through three 2-D points, or None when they are collinear."""
    bx, by = b[0] - a[0], b[1] - a[1]
    cx, cy = c[0] - a[0], c[1] - a[1]
    d = 2.0 * (bx * cy - by * cx)
    if abs(d) < 1e-300:
        return None
    b2, c2 = bx * bx + by * by, cx * cx + cy * cy
    ux, uy = (cy * b2 - by * c2) / d, (bx * c2 - cx * b2) / d
    return (a[0] + ux, a[1] + uy), math.hypot(ux, uy)


def min_enclosing_circle(pts: np.ndarray) -> tuple[np.ndarray, float]:
    """Smallest circle enclosing 2-D points (k, 2): ``(centre, radius)``.

    Randomised incremental construction (Welzl's idea, iterative): expected linear time.
    It runs on the 2-D convex hull of the points when scipy is there (the circle is set by
    hull points only; a mesh projects to far fewer of them). The radius is recomputed from
    all points at the end, so enclosure is exact.
    """
    all_pts = pts
    if len(pts) > 16:
        pts = _hull(pts)
    order = np.random.default_rng(0).permutation(len(pts))
    p = [(float(x), float(y)) for x, y in pts[order]]

    def inside(q, c, r):
        return math.hypot(q[0] - c[0], q[1] - c[1]) <= r * (1 + 1e-12) + 1e-15

    c, r = p[0], 0.0
    for i in range(1, len(p)):
        if inside(p[i], c, r):
            continue
        c, r = p[i], 0.0
        for j in range(i):
            if inside(p[j], c, r):
                continue
            c = ((p[i][0] + p[j][0]) / 2, (p[i][1] + p[j][1]) / 2)
            r = math.hypot(p[i][0] - c[0], p[i][1] - c[1])
            for k in range(j):
                if not inside(p[k], c, r):
                    cc = _circumcircle(p[i], p[j], p[k])
                    if cc is not None:
                        c, r = cc
    c = np.array(c)
    return c, float(np.max(np.linalg.norm(all_pts - c, axis=1)))


def _capsule_along(t: np.ndarray, d: np.ndarray, rc: float) -> tuple[float, float, float, float]:
    """Least-volume capsule around an axis: ``(volume, r, lo, hi)`` for vertices at axial
    coordinates ``t`` and distances ``d`` from the axis (``rc = max d``).

    For a radius r every vertex lies within r of the segment [lo, hi] with
    ``hi = max(t - s)``, ``lo = min(t + s)``, ``s = sqrt(r^2 - d^2)``; the volume
    ``pi r^2 (hi - lo) + 4/3 pi r^3`` is minimised over r by two nested grid scans.
    """
    half = 0.5 * float(t.max() - t.min())

    def scan(R: np.ndarray):
        s = np.sqrt(np.maximum(R[:, None] ** 2 - d[None, :] ** 2, 0.0))
        hi, lo = np.max(t - s, axis=1), np.min(t + s, axis=1)
        vol = math.pi * R**2 * np.maximum(hi - lo, 0.0) + 4.0 / 3.0 * math.pi * R**3
        k = int(np.argmin(vol))
        return k, (float(vol[k]), float(R[k]), float(lo[k]), float(hi[k]))

    r_hi = math.hypot(rc, half)  # a sphere on the axis at mid-extent encloses everything
    if r_hi <= rc:
        return scan(np.array([rc]))[1]
    R = np.linspace(rc, r_hi, 48)
    k, coarse = scan(R)
    _, fine = scan(np.linspace(R[max(k - 1, 0)], R[min(k + 1, 47)], 48))
    return min(coarse, fine)


def _along(Y: np.ndarray, mu: np.ndarray, u: np.ndarray) -> tuple:
    """Best capsule or cylinder of centred vertices ``Y`` around unit axis ``u``:
    ``(volume, kind, r, lo, hi, point on the axis, u)``."""
    v = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    v /= np.linalg.norm(v)
    w = np.cross(u, v)
    t = Y @ u
    c2, rc = min_enclosing_circle(np.column_stack([Y @ v, Y @ w]))
    off = c2[0] * v + c2[1] * w
    d = np.linalg.norm(Y - np.outer(t, u) - off, axis=1)
    rc = max(rc, float(d.max()))
    cyl = (math.pi * rc * rc * float(t.max() - t.min()), 2, rc, float(t.min()), float(t.max()))
    vol, r, lo, hi = _capsule_along(t, d, rc)
    best = cyl if cyl[0] <= vol else (vol, 1, r, lo, hi)
    return (*best, mu + off, u)


def _hull(X: np.ndarray) -> np.ndarray:
    """The convex-hull vertices of X when scipy is there (same enclosing shapes, fewer
    points); all of X otherwise or for flat sets."""
    try:
        from scipy.spatial import ConvexHull

        return X[ConvexHull(X).vertices]
    except Exception:  # no scipy, or a degenerate (flat, collinear) set
        return X


def fit_primitive(vertices) -> tuple[int, np.ndarray, np.ndarray, float]:
    """Smallest capsule, flat cylinder (or sphere) enclosing ``vertices`` (k, 3) (m).

    Candidate axes are the three principal axes of the vertices (PCA) and the three axes of
    their own frame; the best one is then refined by a pattern search on the axis direction.
    For an axis, the axis line passes through the centre of the smallest circle enclosing
    the projected vertices; the cylinder spans the axial extent with that circle's radius,
    and the capsule radius and segment minimise its volume. The least volume wins (a
    capsule whose segment shrinks to a point is returned as a sphere). Radii get 1 nm of
    padding against rounding. Returns ``(kind, p0, p1, radius)``, kind as in ``Robot.bodies``.
    """
    X = np.unique(np.asarray(vertices, dtype=float).reshape(-1, 3), axis=0)
    if X.shape[0] > 4:
        X = _hull(X)
    mu = X.mean(axis=0)
    Y = X - mu
    _, vecs = np.linalg.eigh(Y.T @ Y)
    best = min(
        (_along(Y, mu, u / np.linalg.norm(u)) for u in [*vecs.T, *np.eye(3)]), key=lambda b: b[0]
    )
    # PCA axes of a squat or sampled shape can be off by degrees; a pattern search on the
    # direction (tilts about two perpendicular axes, halving the step) removes that.
    step = 0.2
    while step > 1e-3:
        u = best[-1]
        v = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
        v /= np.linalg.norm(v)
        w = np.cross(u, v)
        trial = min(
            (
                _along(Y, mu, (u + e) / np.linalg.norm(u + e))
                for e in (step * v, -step * v, step * w, -step * w)
            ),
            key=lambda b: b[0],
        )
        if trial[0] < best[0] * (1 - 1e-9):
            best = trial
        else:
            step *= 0.5
    _, kind, r, lo, hi, base, u = best
    if kind == 1 and hi <= lo:
        c = base + 0.5 * (lo + hi) * u
        return 0, c, c.copy(), r + _PAD
    if kind == 2 and hi - lo < 1e-9:  # a flat shape: keep the cylinder axis non-degenerate
        lo, hi = lo - 5e-10, hi + 5e-10
    return kind, base + lo * u, base + hi * u, r + _PAD


# ----------------------------------------------------------------------------- bodies
def _shape_rows(
    col, capsule: bool, k: int, M: np.ndarray, where: str, urdf_dir: Path | None, package_dirs
) -> list[list[float]]:
    """Rows ``[link, kind, p0, p1, r]`` of one ``<collision>``; ``M`` maps the URDF link
    frame to the frame of chain link ``k``."""
    G = M @ _origin(col.origin)
    g = col.geometry

    def pt(x) -> list[float]:
        return list(G[:3, :3] @ np.asarray(x, dtype=float) + G[:3, 3])

    def positive(x: float, what: str) -> float:
        if not (math.isfinite(x) and x > 0):
            raise ModelError(f"{where}: {what} must be > 0, got {x:g}")
        return float(x)

    if g.sphere is not None:
        c = pt((0, 0, 0))
        return [[k, 0, *c, *c, positive(g.sphere.radius, "sphere radius")]]
    if g.cylinder is not None:
        h = 0.5 * positive(g.cylinder.length, "length")
        return [
            [
                k,
                1 if capsule else 2,
                *pt((0, 0, -h)),
                *pt((0, 0, h)),
                positive(g.cylinder.radius, "radius"),
            ]
        ]
    if g.box is not None:
        s = np.asarray(g.box.size, dtype=float)
        if s.shape != (3,) or not np.all(s > 0):
            raise ModelError(f"{where}: box size must be 3 positive lengths")
        V = 0.5 * s * np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    elif g.mesh is not None:
        f = resolve_uri(g.mesh.filename, urdf_dir, package_dirs)
        key = (str(f.resolve()) if f.is_file() else str(f), repr(g.mesh.scale))
        stamp = f.stat().st_mtime_ns if f.is_file() else 0
        if _FITS.get(key, (None, -1))[1] != stamp:
            _FITS[key] = (fit_primitive(_mesh_vertices(g.mesh, urdf_dir, package_dirs)), stamp)
        kind, p0, p1, r = _FITS[key][0]
        return [[k, kind, *pt(p0), *pt(p1), r]]
    else:
        raise ModelError(f"{where}: empty <geometry>")
    kind, p0, p1, r = fit_primitive(V)
    return [[k, kind, *pt(p0), *pt(p1), r]]


def _override_rows(bodies, ch: _Chain, fname: str) -> dict[str, list[list[float]]]:
    """User bodies by URDF link name, as rows in chain-link frames (coordinates given in
    the URDF link's frame; an integer link k names the child link of movable joint k)."""
    if not isinstance(bodies, (list, tuple)):
        raise ModelError("bodies: must be a list of tables")
    out: dict[str, list[list[float]]] = {}
    for i, b in enumerate(bodies):
        where = f"bodies[{i}]"
        if not isinstance(b, dict):
            raise ModelError(f"{where}: must be a table")
        bad = set(b) - _OVERRIDE_KEYS
        if bad:
            raise ModelError(f"{where}: unknown key {sorted(bad)[0]!r}")
        link = b.get("link")
        if isinstance(link, int) and not isinstance(link, bool):
            if not 0 <= link < len(ch.anchors):
                raise ModelError(f"{where}.link: must be in 0..{len(ch.anchors) - 1}, got {link}")
            link = ch.anchors[link]
        if not isinstance(link, str) or link not in ch.groups:
            raise ModelError(f"{where}.link: {link!r} is not a link of the chain in {fname}")
        rows = out.setdefault(link, [])
        kind = b.get("kind")
        if kind == "none":  # drop the link's URDF shapes without adding any
            continue
        if kind not in KINDS:
            raise ModelError(f"{where}.kind: must be one of {[*KINDS, 'none']}, got {kind!r}")
        try:
            p0 = np.asarray(b["p0"] if "p0" in b else b["center"], dtype=float)
            p1 = np.asarray(b.get("p1", p0), dtype=float)
            r = float(b["radius"])
        except KeyError as exc:
            raise ModelError(f"{where}: missing {exc.args[0]!r}") from None
        except (TypeError, ValueError):
            raise ModelError(f"{where}: p0, p1 and radius must be numbers") from None
        if p0.shape != (3,) or p1.shape != (3,) or not (math.isfinite(r) and r > 0):
            raise ModelError(f"{where}: p0 and p1 need 3 coordinates and radius must be > 0")
        if not (np.all(np.isfinite(p0)) and np.all(np.isfinite(p1))):
            raise ModelError(f"{where}: p0 and p1 must be finite")
        k, T = ch.groups[link]
        M = np.linalg.inv(ch.P[k]) @ T
        rows.append([k, KINDS[kind], *(M[:3, :3] @ p0 + M[:3, 3]), *(M[:3, :3] @ p1 + M[:3, 3]), r])
    return out


# ----------------------------------------------------------------------------- entry point
def _pair_names(spec, key: str, links: Sequence[str]) -> list[tuple[int, int]]:
    """Body pairs named by URDF link pairs ``[[link_a, link_b], ...]`` (every body of a
    with every body of b)."""
    v = spec.get(key, [])
    ok = isinstance(v, (list, tuple)) and all(
        isinstance(p, (list, tuple)) and len(p) == 2 and all(isinstance(x, str) for x in p)
        for p in v
    )
    if not ok:
        raise ModelError(f"self_pairs.{key}: must be a list of [link_a, link_b] link names")
    out = []
    for a, b in v:
        for nm in (a, b):
            if nm not in links:
                raise ModelError(f"self_pairs.{key}: link {nm!r} carries no collision body")
        out += [
            (min(i, j), max(i, j))
            for i, la in enumerate(links)
            for j, lb in enumerate(links)
            if i != j and la == a and lb == b
        ]
    return out


def _uri(source, package_dirs):
    """A URDF/SRDF given as a ``package://`` or ``file://`` URI: its file (as mesh URIs
    resolve, from the working directory); any other source as it is."""
    if isinstance(source, str) and source.startswith(("package://", "file://")):
        return resolve_uri(source, None, package_dirs)
    return source


def _home(home: object) -> str | np.ndarray:
    if isinstance(home, str):
        return home
    try:
        return np.asarray(home, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"home: must be angles (rad) or a group_state name, got {home!r}") \
            from None


def load_urdf_robot(
    source: str | bytes | os.PathLike[str] | IO[str] | IO[bytes],
    base_link: str,
    tip_link: str,
    package_dirs: Sequence[str | os.PathLike[str]] = (),
    bodies: Sequence[Mapping[str, Any]] | None = None,
    name: str | None = None,
    *,
    srdf: str | os.PathLike[str] | IO[str] | IO[bytes] | None = None,
    self_pairs: Mapping[str, Sequence[Sequence[str]]] | None = None,
    home: str | ArrayLike | None = None,
    samples: int = 1000,
    margin: float = 0.05,
    seed: int = 0,
) -> Robot:
    """Build a :class:`~redundancy.Robot` from the serial chain ``base_link`` -> ``tip_link``
    of a URDF (metres, radians; the world frame is ``base_link``'s frame).

    Args:
        source: the URDF as a path (or a ``package://pkg/...`` URI, resolved as mesh URIs
            are: :func:`resolve_uri`), as its text (e.g. ROS 2's ``robot_description``: a
            string starting with ``<`` or holding ``<robot``) or as a file object.
        base_link, tip_link: link names; ``tip_link`` must be downstream of ``base_link``.
        package_dirs: directories searched first for ``package://pkg/...`` mesh URIs
            (then ``ROS_PACKAGE_PATH``, the folders above the URDF, installed packages:
            :func:`resolve_uri`).
        bodies: optional list of dicts ``{link, kind, p0, p1, radius}`` (``link`` a URDF
            link name, or an int k for the child link of movable joint k, 0 = ``base_link``;
            coordinates in that URDF link's frame, m; ``kind = "none"`` drops the link's
            shapes) that replace the ``<collision>`` shapes of the links they name.
        name: robot name (default: the URDF ``<robot name>``).
        srdf: optional SRDF (path, text or file object): its ``<disable_collisions>`` pairs
            are not checked, its ``<group_state>``s are candidates for the home.
        self_pairs: optional ``{"include": [[link_a, link_b], ...], "exclude": [...]}``
            by URDF link names; wins over the automatic choice.
        home: a start (n angles, rad) or the name of an SRDF group state; default
            :func:`redundancy.model.home.choose_home`.
        samples, margin, seed: the sampled pair test (:mod:`redundancy.model.pairs`):
            number of configurations, the "never closer than" margin (m), the seed.

    Joints on the chain must be revolute, continuous (no limits), prismatic (q in m) or
    fixed; a revolute or prismatic joint needs a ``<limit>``. Collision shapes of the chain
    links and of links fixed to them become bodies: spheres, cylinders (flat, kind 2) and
    capsules as they are, boxes and meshes as the smallest enclosing capsule or cylinder
    (:func:`fit_primitive`). The
    self pairs and the disabled ones (``robot.pair_report``) follow
    :mod:`redundancy.model.pairs`; the home follows :mod:`redundancy.model.home`.
    Every problem is a one-line :class:`~redundancy.exceptions.ModelError`.
    """
    from ..robot import Robot
    from . import home as hm
    from . import pairs as pr

    source, srdf = _uri(source, package_dirs), _uri(srdf, package_dirs)
    urdf, capsules, path, fname = _parse(source)
    urdf_dir = None if path is None else path.parent
    ch = _chain(urdf, fname, base_link, tip_link)
    axes, lower, upper, vel = _limits(ch.joints, fname)
    overrides = {} if bodies is None else _override_rows(bodies, ch, fname)

    links = {lk.name: lk for lk in urdf.robot.links}
    rows: list[tuple[list[float], str]] = []
    for nm, (k, T) in ch.groups.items():
        if nm in overrides:
            rows += [(r, nm) for r in overrides[nm]]
            continue
        M = np.linalg.inv(ch.P[k]) @ T
        for c, col in enumerate(links[nm].collisions):
            where = f"{fname}: link {nm!r} collision {c}"
            try:
                got = _shape_rows(
                    col, (nm, c) in capsules, k, M, where, urdf_dir, list(package_dirs)
                )
            except ModelError as exc:
                msg = str(exc)
                raise ModelError(msg if msg.startswith(where) else f"{where}: {msg}") from None
            rows += [(r, nm) for r in got]
    rows.sort(key=lambda r: r[0][0])
    B = np.array([r for r, _ in rows], dtype=float).reshape(-1, 9)
    body_links = tuple(nm for _, nm in rows)
    sr = None
    if srdf is not None:
        from .srdf import read_srdf

        sr = read_srdf(srdf)
    robot = Robot(
        name=name or urdf.robot.name or (path.stem if path else "urdf-arm"),
        P=ch.P,
        axes=axes,
        lower=lower,
        upper=upper,
        velocity=vel,
        home=hm.mid_range_of(lower, upper),
        bodies=B,
        joint_names=tuple(j.name for j in ch.joints),
        description=f"URDF {fname}: {base_link} -> {tip_link}",
        body_links=body_links,
        named_frames={nm: (k, np.linalg.inv(ch.P[k]) @ T) for nm, (k, T) in ch.groups.items()},
        joint_types=tuple("prismatic" if j.type == "prismatic" else "revolute" for j in ch.joints),
    )
    pairs, report = pr.sampled_pairs(
        robot, body_links, sr.disabled if sr else (), samples, seed, margin
    )
    q0, how = hm.choose_home(
        robot, pairs, sr.group_states if sr else {}, None if home is None else _home(home), seed
    )
    pairs, at_home = pr.disable_at(robot, q0, pairs)
    spec = self_pairs or {}
    if not isinstance(spec, Mapping) or set(spec) - {"include", "exclude"}:
        raise ModelError("self_pairs: must be a table with 'include' and/or 'exclude'")
    arr, rep = pr.apply_overrides(
        pairs,
        report + at_home,
        _pair_names(spec, "include", body_links),
        _pair_names(spec, "exclude", body_links),
    )
    # characteristic_length=0 recomputes it for the chosen home.
    return dataclasses.replace(
        robot,
        home=q0,
        characteristic_length=0.0,
        self_pairs=arr,
        pair_report=rep,
        description=f"{robot.description}; home: {how}",
    )
