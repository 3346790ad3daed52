"""Exceptions raised by redundancy.

Every error a user can cause (bad input, unreachable target, a run that
diverges) is a subclass of :class:`RedundancyError`, so the CLI can print it as
one line and exit non-zero without a traceback.
"""

from __future__ import annotations


class RedundancyError(Exception):
    """Base class of every error this library raises on purpose."""


class InputError(RedundancyError, ValueError):
    """An argument has the wrong shape, type or value (NaN, negative weight...)."""


class ResourceError(InputError):
    """A run would need more memory or disk than the machine has; the message gives the
    size, the limit and what to change (:mod:`redundancy.resources`)."""


class ModelError(RedundancyError):
    """A robot model (DH table, URDF, data file) is malformed or unsupported."""


class ScenarioError(RedundancyError):
    """A scenario file is malformed; the message names the offending field."""


class UnreachableError(RedundancyError):
    """A target pose cannot be reached by the arm."""


class DivergenceError(RedundancyError):
    """A simulation produced non-finite joint rates or left the workspace."""


class LimitWarning(UserWarning):
    """A run in which a hard limit was relaxed or the arm penetrated an obstacle or itself
    (:func:`redundancy.simulate` warns once per run, with the numbers)."""
