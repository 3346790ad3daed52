"""Built-in arms, each defined by one data file in ``redundancy/data/robots/``.

* :func:`rediestro` -- a stand-in for REDIESTRO (the book's Table A-1 is not available):
  see ``data/robots/rediestro.toml`` and docs/rediestro.md for how it was chosen.
  Replacing it by the real table is a change to that one file.
* :func:`panda` -- the Franka Emika Panda from its published modified-DH parameters.
* :func:`panda_urdf` -- the same arm from the Panda URDF of the ``example-robot-data``
  package (installed from PyPI, not copied here); see docs/urdf.md.
* :func:`arm` -- any arm of :data:`ARMS` (UR3/5/10, xArm7, Kinova, Panda, Tiago, Talos,
  PR2, Baxter, z1) from example-robot-data, with its fitted bodies, pairs and home.
"""

from __future__ import annotations

import dataclasses
from importlib import resources
from typing import Any, NamedTuple

from .exceptions import ModelError
from .model.files import auto_self_pairs, load_robot_file
from .model.urdf import example_robot_data_dir
from .robot import Robot

BUILTIN = ("rediestro", "panda", "panda_urdf")


def data_file(name: str):
    """Path of a built-in robot's data file."""
    return resources.files("redundancy") / "data" / "robots" / f"{name}.toml"


def rediestro() -> Robot:
    """The 7-DOF REDIESTRO stand-in (standard DH, eq. 3.3.1)."""
    return load_robot_file(data_file("rediestro"))


def panda() -> Robot:
    """The Franka Emika Panda (modified DH, flange at 0.107 m), with capsule bodies."""
    return load_robot_file(data_file("panda"))


_PANDA_URDF = "robots/panda_description/urdf/panda.urdf"
# The ready pose of panda(), so that panda scenarios run unchanged on panda_urdf (rad).
_PANDA_READY = (
    0.0,
    -0.785398163397448,
    0.0,
    -2.35619449019234,
    0.0,
    1.5707963267949,
    0.785398163397448,
)
# panda()'s capsules (data/robots/panda.toml) re-expressed in the URDF link frames (m): one
# primitive fitted to each L-shaped collision mesh is conservative enough that links 5 and 7
# overlap at the ready pose, which would start every self-collision run in contact.
_PANDA_BODIES = (
    ("panda_link0", "capsule", (0, 0, 0.03), (0, 0, 0.15), 0.08),
    ("panda_link1", "capsule", (0, 0, -0.123), (0, 0, 0), 0.075),
    ("panda_link2", "capsule", (0, 0, 0), (0, -0.127, 0), 0.07),
    ("panda_link3", "capsule", (0, 0, -0.149), (0.0825, 0, 0), 0.07),
    ("panda_link4", "capsule", (0, 0, 0), (-0.0825, 0.151, 0), 0.07),
    ("panda_link5", "capsule", (0, 0, -0.193), (0, 0, -0.013), 0.055),
    ("panda_link6", "capsule", (0, 0, 0), (0.088, 0, 0), 0.05),
    ("panda_link7", "capsule", (0, 0, 0.033), (0, 0, 0.107), 0.035),
    ("panda_hand", "sphere", (0, 0, 0.066), (0, 0, 0.066), 0.085),
)


def panda_urdf() -> Robot:
    """The Franka Emika Panda from example-robot-data's ``panda.urdf``, ``panda_link0`` to
    ``panda_link8`` (the flange: the same tip frame as :func:`panda`), with the capsules
    of :func:`panda` given through the ``bodies`` override (the hand rides on link 7);
    home is the ready pose of :func:`panda`."""
    from .model.urdf import load_urdf_robot

    d = example_robot_data_dir()
    if not (d / _PANDA_URDF).is_file():
        raise ModelError(f"panda_urdf: {_PANDA_URDF} is missing from {d}")
    bodies = [
        {"link": lk, "kind": kind, "p0": list(p0), "p1": list(p1), "radius": r}
        for lk, kind, p0, p1, r in _PANDA_BODIES
    ]
    r = load_urdf_robot(
        d / _PANDA_URDF,
        "panda_link0",
        "panda_link8",
        package_dirs=[d],
        bodies=bodies,
        name="panda_urdf",
        home=_PANDA_READY,
        samples=0,
    )
    # The pairs of panda(): every body pair more than one link apart, so runs match it.
    return dataclasses.replace(r, self_pairs=auto_self_pairs(r.bodies, 1), pair_report=())


class Arm(NamedTuple):
    """Where an arm of example-robot-data is: files relative to the package directory."""

    urdf: str
    base_link: str
    tip_link: str
    srdf: str | None = None
    note: str = ""


# Arms of example-robot-data with a serial revolute chain of 6 or more joints, base to
# flange or tool frame. Arms on a mobile or humanoid body start at the link they are
# mounted on (Tiago and PR2 above their prismatic torso lift).
ARMS: dict[str, Arm] = {
    "ur3": Arm("robots/ur_description/urdf/ur3_robot.urdf", "base_link", "tool0"),
    "ur5": Arm(
        "robots/ur_description/urdf/ur5_robot.urdf", "base_link", "tool0",
        "robots/ur_description/srdf/ur5.srdf",
    ),
    "ur10": Arm("robots/ur_description/urdf/ur10_robot.urdf", "base_link", "tool0"),
    "xarm7": Arm(
        "robots/xarm_description/urdf/xarm7.urdf", "link_base", "link_eef",
        "robots/xarm_description/srdf/xarm7.srdf",
    ),
    "kinova": Arm(
        "robots/kinova_description/robots/kinova.urdf", "base", "j2s6s200_end_effector",
        "robots/kinova_description/srdf/kinova.srdf", "Kinova Jaco j2s6s200",
    ),
    "panda": Arm(
        "robots/panda_description/urdf/panda.urdf", "panda_link0", "panda_hand_tcp",
        "robots/panda_description/srdf/panda.srdf", "its own fitted bodies, unlike panda_urdf",
    ),
    "tiago_arm": Arm(
        "robots/tiago_description/robots/tiago.urdf", "torso_lift_link", "arm_tool_link",
        None, "above the prismatic torso lift",
    ),
    "tiago_pro_arm": Arm(
        "robots/tiago_pro_description/robots/tiago_pro.urdf", "torso_lift_link",
        "arm_left_tool_link", None, "left arm, above the prismatic torso lift",
    ),
    "talos_arm": Arm(
        "robots/talos_data/robots/talos_reduced.urdf", "torso_2_link",
        "wrist_left_ft_tool_link", "robots/talos_data/srdf/talos.srdf", "left arm",
    ),
    "pr2_arm": Arm(
        "robots/pr2_description/urdf/pr2.urdf", "torso_lift_link", "r_gripper_tool_frame",
        "robots/pr2_description/srdf/pr2.srdf", "right arm, above the prismatic torso lift",
    ),
    "baxter_arm": Arm(
        "robots/baxter_description/urdf/baxter.urdf", "torso", "left_gripper", None,
        "left arm (its SRDF names joints 'baxter/...', not the URDF's names)",
    ),
    "z1": Arm("robots/z1_description/urdf/z1.urdf", "link00", "link06",
              "robots/z1_description/srdf/z1.srdf"),
}  # fmt: skip


def arm(name: str, **kwargs: Any) -> Robot:
    """An arm of example-robot-data by its name in :data:`ARMS` (``"ur5"``, ``"xarm7"``,
    ``"kinova"``, ``"panda"``, ``"tiago_arm"``, ...), loaded from the installed package's
    URDF (and SRDF when it has one) with :meth:`Robot.from_urdf`; ``kwargs`` go to
    :func:`redundancy.model.urdf.load_urdf_robot` (e.g. ``bodies``, ``home``)."""
    from .model.urdf import load_urdf_robot

    if name not in ARMS:
        raise ModelError(f"unknown arm {name!r}: use one of {sorted(ARMS)}")
    a = ARMS[name]
    d = example_robot_data_dir()
    kwargs.setdefault("name", name)
    if a.srdf is not None:
        kwargs.setdefault("srdf", d / a.srdf)
    return load_urdf_robot(d / a.urdf, a.base_link, a.tip_link, **kwargs)


def load(name: str) -> Robot:
    """A built-in robot by name, or a robot TOML file by path."""
    if not isinstance(name, str):
        raise ModelError(f"robot must be a name or a .toml path, got {type(name).__name__}")
    if name in BUILTIN:
        return {"rediestro": rediestro, "panda": panda, "panda_urdf": panda_urdf}[name]()
    if name in ARMS:
        return arm(name)
    if name.endswith(".toml"):
        return load_robot_file(name)
    raise ModelError(
        f"unknown robot {name!r}: use one of {BUILTIN}, an arm of {sorted(ARMS)} "
        "or a .toml robot file"
    )
