"""Built-in arms, each defined by one data file in ``redundancy/data/robots/``.

* :func:`rediestro` -- a stand-in for REDIESTRO (the book's Table A-1 is not available):
  see ``data/robots/rediestro.toml`` and docs/rediestro.md for how it was chosen.
  Replacing it by the real table is a change to that one file.
* :func:`panda` -- the Franka Emika Panda from its published modified-DH parameters.
* :func:`panda_urdf` -- the same arm from the Panda URDF of the ``example-robot-data``
  package (installed from PyPI, not copied here); see docs/urdf.md.
"""

from __future__ import annotations

import dataclasses
import sys
from importlib import metadata, resources
from pathlib import Path

import numpy as np

from .exceptions import ModelError
from .model.files import load_robot_file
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


_ERD = "example-robot-data"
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


def example_robot_data_dir() -> Path:
    """The ``example-robot-data`` ROS package directory (it holds ``robots/``).

    Its PyPI wheel is a cmeel package: the data sit in ``<site-packages>/cmeel.prefix/
    share/example-robot-data``. The wheel's own metadata locates it; failing that (a prefix
    on ``sys.path`` without metadata), every ``sys.path`` entry is tried.
    """
    rel = Path("cmeel.prefix") / "share" / _ERD
    cands = []
    try:
        cands.append(Path(metadata.distribution(_ERD).locate_file(rel)))
    except metadata.PackageNotFoundError:
        pass
    cands += [Path(p) / rel for p in sys.path if p]
    for d in cands:
        if (d / _PANDA_URDF).is_file():
            return d
    raise ModelError(f"panda_urdf needs the {_ERD!r} package: pip install {_ERD}")


def panda_urdf() -> Robot:
    """The Franka Emika Panda from example-robot-data's ``panda.urdf``, ``panda_link0`` to
    ``panda_link8`` (the flange: the same tip frame as :func:`panda`), with the capsules
    of :func:`panda` given through the ``bodies`` override (the hand rides on link 7);
    home is the ready pose of :func:`panda`."""
    from .model.urdf import load_urdf_robot

    d = example_robot_data_dir()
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
    )
    # characteristic_length=0 recomputes it for the new home.
    return dataclasses.replace(r, home=np.array(_PANDA_READY), characteristic_length=0.0)


def load(name: str) -> Robot:
    """A built-in robot by name, or a robot TOML file by path."""
    if not isinstance(name, str):
        raise ModelError(f"robot must be a name or a .toml path, got {type(name).__name__}")
    if name in BUILTIN:
        return {"rediestro": rediestro, "panda": panda, "panda_urdf": panda_urdf}[name]()
    if name.endswith(".toml"):
        return load_robot_file(name)
    raise ModelError(f"unknown robot {name!r}: use one of {BUILTIN} or a .toml robot file")
