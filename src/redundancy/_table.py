"""Field-by-field reading of TOML tables with one-line errors that name the field."""

from __future__ import annotations

import numpy as np

from .exceptions import RedundancyError, ScenarioError


class Table:
    """A TOML table read field by field; :meth:`done` rejects keys nobody read."""

    def __init__(self, data, where: str, error: type[RedundancyError] = ScenarioError):
        if not isinstance(data, dict):
            raise error(f"{where}: must be a table")
        self.data, self.where, self.used, self.error = data, where, set(), error

    def path(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default=...):
        self.used.add(key)
        if key not in self.data:
            if default is ...:
                raise self.error(f"{self.path(key)}: missing")
            return default
        return self.data[key]

    def number(self, key: str, default=..., *, minimum=None, positive=False) -> float:
        v = self.raw(key, default)
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.error(f"{self.path(key)}: must be a number, got {v!r}")
        v = float(v)
        if not np.isfinite(v):
            raise self.error(f"{self.path(key)}: must be finite, got {v}")
        if positive and v <= 0:
            raise self.error(f"{self.path(key)}: must be > 0, got {v:g}")
        if minimum is not None and v < minimum:
            raise self.error(f"{self.path(key)}: must be >= {minimum:g}, got {v:g}")
        return v

    def array(self, key: str, shape, default=..., *, minimum=None) -> np.ndarray:
        if key not in self.data and default is not ...:
            self.used.add(key)
            return np.asarray(default, dtype=float)  # defaults are ours, not checked
        v = self.raw(key, default)
        try:
            raw = np.asarray(v)
        except (TypeError, ValueError):
            raw = np.asarray([None], dtype=object)
        if raw.dtype.kind not in "iuf":
            raise self.error(f"{self.path(key)}: must be numbers, got {v!r}"[:200])
        a = raw.astype(float)
        if shape is not None and a.shape != tuple(shape):
            raise self.error(f"{self.path(key)}: must have shape {tuple(shape)}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise self.error(f"{self.path(key)}: must be finite")
        if minimum is not None and np.any(a < minimum):
            raise self.error(f"{self.path(key)}: must be >= {minimum:g}")
        return a

    def angles(self, key: str, shape, default=...) -> np.ndarray:
        """``key`` in rad or ``key_deg`` in degrees."""
        if self.has(key + "_deg"):
            return np.radians(self.array(key + "_deg", shape))
        return self.array(key, shape, default)

    def string(self, key: str, choices=None, default=...) -> str:
        v = self.raw(key, default)
        if not isinstance(v, str):
            raise self.error(f"{self.path(key)}: must be a string, got {v!r}")
        if choices is not None and v not in choices:
            raise self.error(f"{self.path(key)}: must be one of {list(choices)}, got {v!r}")
        return v

    def table(self, key: str, default=...) -> Table | None:
        v = self.raw(key, default)
        return None if v is None else Table(v, self.path(key), self.error)

    def done(self) -> None:
        extra = sorted(set(self.data) - self.used)
        if extra:
            raise self.error(f"{self.path(extra[0])}: unknown key")
