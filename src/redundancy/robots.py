"""Built-in arms, each defined by one data file in ``redundancy/data/robots/``.

* :func:`rediestro` -- a stand-in for REDIESTRO (the book's Table A-1 is not available):
  see ``data/robots/rediestro.toml`` and docs/rediestro.md for how it was chosen.
  Replacing it by the real table is a change to that one file.
* :func:`panda` -- the Franka Emika Panda from its published modified-DH parameters.
"""

from __future__ import annotations

from importlib import resources

from .exceptions import ModelError
from .model.files import load_robot_file
from .robot import Robot

BUILTIN = ("rediestro", "panda")


def data_file(name: str):
    """Path of a built-in robot's data file."""
    return resources.files("redundancy") / "data" / "robots" / f"{name}.toml"


def rediestro() -> Robot:
    """The 7-DOF REDIESTRO stand-in (standard DH, eq. 3.3.1)."""
    return load_robot_file(data_file("rediestro"))


def panda() -> Robot:
    """The Franka Emika Panda (modified DH, flange at 0.107 m), with capsule bodies."""
    return load_robot_file(data_file("panda"))


def load(name: str) -> Robot:
    """A built-in robot by name, or a robot TOML file by path."""
    if name in BUILTIN:
        return {"rediestro": rediestro, "panda": panda}[name]()
    if name.endswith(".toml"):
        return load_robot_file(name)
    raise ModelError(f"unknown robot {name!r}: use one of {BUILTIN} or a .toml robot file")
