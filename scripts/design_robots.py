"""Writes the built-in robot data files (src/redundancy/data/robots/*.toml).

Run ``python scripts/design_robots.py`` to regenerate them. The numbers it chooses are
documented in docs/rediestro.md; this script is the record of how they were derived.

REDIESTRO stand-in (the book's Table A-1 is not available):
  * standard DH (eq. 3.3.1), all twists +-90 deg alternating, every link length a_i and
    offset b_i equal to L, so each link carries two cylinders (the offset b_i along z_i and
    the length a_i along x_{i+1}): 14 cylinders, as in the book's collision model, plus one
    sphere for the end effector and tool;
  * L = 0.25 m: the reach is then about 2.08 m and both seed poses (|P| = 1.15 m and
    1.21 m) lie well inside it;
  * limits +-170 deg on every joint (a common figure for such arms);
  * home = an inverse-kinematics solution of the book's initial pose (position and
    orientation): among the solutions reached from 200 seeded random starts, the one
    furthest from the limits (smallest max |q_i|) with q4 > 0 (see pick_initial()).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from redundancy.model.dh import dh_chain
from redundancy.reference.kinematics import frames, jacobian

OUT = Path(__file__).resolve().parents[1] / "src" / "redundancy" / "data" / "robots"
L = 0.25
ALPHA_DEG = [90, -90, 90, -90, 90, -90, 90]
R_LINK = 0.055  # cylinder radius (m)
R_TOOL = 0.07  # end-effector + tool sphere radius (m)

P_INIT = np.array([61.8, 231.4, 1127.1]) / 1000.0
R_INIT = np.array([[0.143, -0.25, -0.958], [-0.93, 0.30, -0.22], [0.339, 0.921, -0.19]])


def polar(m: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(m)
    return u @ vt


def ik(P, axes, p, R, q0, iters=500):
    """Damped least-squares inverse kinematics to pose (p, R) from q0."""
    q = q0.copy()
    for _ in range(iters):
        F = frames(P, axes, q)
        T = F[-1]
        e = np.r_[p - T[:3, 3], 0.5 * sum(np.cross(T[:3, i], R[:, i]) for i in range(3))]
        if np.linalg.norm(e) < 1e-13:
            break
        J = jacobian(P, axes, q)
        q = q + J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), e)
    return (q + np.pi) % (2 * np.pi) - np.pi, np.linalg.norm(e)


def pick_initial(P, axes):
    """Among IK solutions of the initial pose from 200 seeded random starts, the one with
    the smallest max |q_i| (furthest from the +-170 deg limits) with q4 > 0."""
    rng = np.random.default_rng(1)
    best = None
    for _ in range(200):
        q, err = ik(P, axes, P_INIT, polar(R_INIT), rng.uniform(-2.0, 2.0, 7))
        if err > 1e-10 or q[3] <= 0:
            continue
        if best is None or np.abs(q).max() < np.abs(best).max():
            best = q
    return best


def rediestro_bodies(P, axes, q):
    """Two flat cylinders per link (offset along z_i, length along x_{i+1}) in the link's
    frame, plus the tool sphere on link 7."""
    F = frames(P, axes, q)
    rows = []
    for i in range(7):
        Fi, Fo = F[i], F[i + 1]  # frame {i+1} before the joint, {i+2} carried by link i+1
        p_i = Fi[:3, 3]
        c_i = p_i + L * (Fi[:3, :3] @ axes[i])  # end of the b-offset along z_i
        p_o = Fo[:3, 3]
        inv = np.linalg.inv(Fo)
        for a, b in ((p_i, c_i), (c_i, p_o)):
            la = inv[:3, :3] @ a + inv[:3, 3]
            lb = inv[:3, :3] @ b + inv[:3, 3]
            rows.append((i + 1, "cylinder", la, lb, R_LINK))
    rows.append((7, "sphere", np.zeros(3), np.zeros(3), R_TOOL))
    return rows


def fmt(v) -> str:
    return "[" + ", ".join(f"{x:.15g}" if abs(x) > 1e-12 else "0" for x in v) + "]"


def body_toml(rows) -> str:
    out = []
    for link, kind, p0, p1, r in rows:
        out.append("[[bodies]]")
        out.append(f'link = {link}\nkind = "{kind}"\np0 = {fmt(p0)}\np1 = {fmt(p1)}\nradius = {r}')
        out.append("")
    return "\n".join(out)


def write_rediestro():
    alpha = np.radians(ALPHA_DEG)
    P, axes = dh_chain([L] * 7, alpha, [L] * 7)
    q0 = pick_initial(P, axes)
    text = f"""# REDIESTRO stand-in -- NOT the book's Table A-1 (not available). Written by
# scripts/design_robots.py; see docs/rediestro.md. Replacing this file by the real
# table (same keys) is all it takes to run every experiment on the real arm.
name = "rediestro"
description = "REDIESTRO stand-in (our design, not the book's Table A-1): 7R, a_i = b_i = {L} m"
characteristic_length = {L}

[dh]
convention = "standard"   # the book's eq. (3.3.1), Angeles' notation
a = {fmt([L] * 7)}        # link lengths a_i (m)
d = {fmt([L] * 7)}        # offsets b_i (m)
alpha_deg = {fmt(ALPHA_DEG)}
offset_deg = [0, 0, 0, 0, 0, 0, 0]

[limits]
lower_deg = [-170, -170, -170, -170, -170, -170, -170]
upper_deg = [170, 170, 170, 170, 170, 170, 170]
velocity = [2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]   # rad/s

[home]
# inverse kinematics of the book's initial pose P = (61.8, 231.4, 1127.1) mm, R_initial
q_deg = {fmt(np.degrees(q0))}

[self_pairs]
auto = true        # every pair of bodies on links more than one apart
skip_links = 1

{body_toml(rediestro_bodies(P, axes, q0))}"""
    (OUT / "rediestro.toml").write_text(text)
    print("rediestro home (deg):", np.round(np.degrees(q0), 2))


def write_panda():
    # Franka's published modified-DH table and limits (Franka Control Interface docs).
    a = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
    d = [0.333, 0, 0.316, 0, 0.384, 0, 0]
    alpha = [0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2]
    tip = np.eye(4)
    tip[2, 3] = 0.107
    P, axes = dh_chain(a, alpha, d, convention="modified", tip=tip)
    zero = np.zeros(7)
    F = frames(P, axes, zero)
    # Capsules fitted to the published link meshes, as world segments at q = 0 (m), each
    # assigned to the link that carries it; converted to that link's frame below.
    segs = [
        (0, (0, 0, 0.03), (0, 0, 0.15), 0.08),  # base
        (1, (0, 0, 0.21), (0, 0, 0.333), 0.075),  # shoulder
        (2, (0, 0, 0.333), (0, 0, 0.46), 0.07),
        (3, (0, 0, 0.50), (0.0825, 0, 0.649), 0.07),  # upper arm to elbow
        (4, (0.0825, 0, 0.649), (0, 0, 0.80), 0.07),  # elbow to forearm
        (5, (0, 0, 0.84), (0, 0, 1.02), 0.055),  # forearm
        (6, (0, 0, 1.033), (0.088, 0, 1.033), 0.05),  # wrist
        (7, (0.088, 0, 1.0), (0.088, 0, 0.926), 0.035),  # flange
        (7, (0.088, 0, 0.86), (0.088, 0, 0.86), 0.085),  # hand (sphere)
    ]
    rows = []
    for link, w0, w1, r in segs:
        inv = np.linalg.inv(F[link])
        p0 = inv[:3, :3] @ np.array(w0, float) + inv[:3, 3]
        p1 = inv[:3, :3] @ np.array(w1, float) + inv[:3, 3]
        kind = "sphere" if np.allclose(w0, w1) else "capsule"
        rows.append((link, kind, p0, p1, r))
    home = [0, -np.pi / 4, 0, -3 * np.pi / 4, 0, np.pi / 2, np.pi / 4]
    text = f"""# Franka Emika Panda from its published modified (Craig) DH parameters and joint
# limits; flange 0.107 m past frame 7. Collision capsules fitted by
# scripts/design_robots.py (see docs/robots.md).
name = "panda"
description = "Franka Emika Panda, published modified DH parameters and limits"

[dh]
convention = "modified"
a = {fmt(a)}
d = {fmt(d)}
alpha = {fmt(alpha)}

tip = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.107], [0, 0, 0, 1]]

[limits]
lower = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
upper = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
velocity = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]

[home]
q = {fmt(home)}

[self_pairs]
auto = true
skip_links = 1

{body_toml(rows)}"""
    # tip must precede the tables in TOML: move it up
    text = text.replace(
        "\ntip = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.107], [0, 0, 0, 1]]\n", ""
    )
    text = text.replace(
        "[dh]\n", "tip = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.107], [0, 0, 0, 1]]\n\n[dh]\n"
    )
    (OUT / "panda.toml").write_text(text)


if __name__ == "__main__":
    OUT.mkdir(parents=True, exist_ok=True)
    write_rediestro()
    write_panda()
