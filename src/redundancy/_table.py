"""Field-by-field reading of TOML tables with one-line errors that name the field.

Every message is ``field: problem``; a value echoed in it is cut to a readable length, and
an unknown key gets a "did you mean" suggestion from the keys the reader asked about.
"""

from __future__ import annotations

import difflib

import numpy as np

from ._validate import cut, describe, holds_bool
from .exceptions import RedundancyError, ScenarioError


def suggest(word: str, known) -> str:
    """`` (did you mean 'xxx'?)`` for the closest of ``known`` to ``word``, or ``''``."""
    close = difflib.get_close_matches(str(word), sorted(set(known)), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


class Table:
    """A TOML table read field by field; :meth:`done` rejects keys nobody read."""

    def __init__(self, data, where: str, error: type[RedundancyError] = ScenarioError):
        if not isinstance(data, dict):
            raise error(f"{where or 'file'}: must be a table, got {describe(data)}")
        self.data, self.where, self.error = data, where, error
        self.used: set[str] = set()
        self.asked: set[str] = set()  # keys looked for (has), for the suggestion

    def path(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def has(self, key: str) -> bool:
        self.asked.add(key)
        return key in self.data

    def raw(self, key: str, default=...):
        self.used.add(key)
        if key not in self.data:
            if default is ...:
                # a key nobody read that looks like this one is a typo of it: name that
                unread = [k for k in self.data if k not in self.used | self.asked]
                typo = difflib.get_close_matches(key, [str(k) for k in unread], n=1, cutoff=0.6)
                if typo:
                    hint = suggest(typo[0], [key])
                    raise self.error(f"{self.path(cut(typo[0]))}: unknown key{hint}")
                raise self.error(f"{self.path(key)}: missing")
            return default
        return self.data[key]

    def boolean(self, key: str, default=...) -> bool:
        v = self.raw(key, default)
        if not isinstance(v, bool):
            raise self.error(f"{self.path(key)}: must be true or false, got {v!r}")
        return v

    def _scaled(self, key: str, v, scale: float, unit: str):
        """``v * scale`` (a unit conversion), refused when it overflows to inf."""
        if scale == 1.0:
            return v
        with np.errstate(over="ignore", invalid="ignore"):
            out = v * scale
        if not np.all(np.isfinite(out)):
            raise self.error(
                f"{self.path(key)}: too large, overflows when converted to SI units{unit}"
            )
        return out

    def number(self, key: str, default=..., *, minimum=None, positive=False,
               scale: float = 1.0, unit: str = "") -> float:  # fmt: skip
        """A finite number (no booleans), times ``scale`` (a unit conversion)."""
        v = self.raw(key, default)
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.error(f"{self.path(key)}: must be a number, got {describe(v)}")
        v = float(v)
        if not np.isfinite(v):
            raise self.error(f"{self.path(key)}: must be finite, got {v}")
        if positive and v <= 0:
            raise self.error(f"{self.path(key)}: must be > 0, got {v:g}")
        if minimum is not None and v < minimum:
            raise self.error(f"{self.path(key)}: must be >= {minimum:g}, got {v:g}")
        return float(self._scaled(key, v, scale, unit))

    def array(self, key: str, shape, default=..., *, minimum=None,
              scale: float = 1.0, unit: str = "") -> np.ndarray:  # fmt: skip
        """A finite float array of ``shape`` (None: any), no booleans, times ``scale``."""
        if key not in self.data and default is not ...:
            self.used.add(key)
            return np.asarray(default, dtype=float)  # defaults are ours, not checked
        v = self.raw(key, default)
        try:
            raw = np.asarray(v)
        except (TypeError, ValueError):  # ragged, or deeper than numpy's 64 dimensions
            raw = np.asarray([None], dtype=object)
        if raw.dtype.kind not in "iuf" or holds_bool(v):
            raise self.error(f"{self.path(key)}: must be numbers, got {describe(v)}")
        a = raw.astype(float)
        if shape is not None and a.shape != tuple(shape):
            raise self.error(f"{self.path(key)}: must have shape {tuple(shape)}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise self.error(f"{self.path(key)}: must be finite, got {describe(v)}")
        if minimum is not None and np.any(a < minimum):
            raise self.error(f"{self.path(key)}: must be >= {minimum:g}, got {describe(v)}")
        return np.asarray(self._scaled(key, a, scale, unit), dtype=float)

    def angles(self, key: str, shape, default=...) -> np.ndarray:
        """``key`` in rad or ``key_deg`` in degrees."""
        self.asked.add(key)
        if self.has(key + "_deg"):
            return np.radians(self.array(key + "_deg", shape))
        return self.array(key, shape, default)

    def integers(self, key: str, lo: int, hi: int, default=...) -> list[int]:
        """A non-empty list of whole numbers in lo..hi (no booleans, no floats)."""
        v = self.raw(key, default)
        ok = (
            isinstance(v, list)
            and v
            and all(isinstance(j, int) and not isinstance(j, bool) and lo <= j <= hi for j in v)
        )
        if not ok:
            raise self.error(f"{self.path(key)}: must list whole numbers {lo}..{hi}, "
                             f"got {describe(v)}")  # fmt: skip
        return list(v)

    def string(self, key: str, choices=None, default=...) -> str:
        v = self.raw(key, default)
        if not isinstance(v, str):
            raise self.error(f"{self.path(key)}: must be a string, got {describe(v)}")
        if choices is not None and v not in choices:
            raise self.error(f"{self.path(key)}: must be one of {list(choices)}, got "
                             f"{describe(v)}{suggest(v, choices)}")  # fmt: skip
        return v

    def table(self, key: str, default=...) -> Table | None:
        v = self.raw(key, default)
        return None if v is None else Table(v, self.path(key), self.error)

    def done(self, known=()) -> None:
        """Refuse a key nobody read, with the closest known key as a suggestion."""
        extra = sorted(set(self.data) - self.used)
        if extra:
            keys = (self.used | self.asked | set(known)) - set(self.data)
            raise self.error(f"{self.path(cut(extra[0]))}: unknown key"
                             f"{suggest(extra[0], keys)}")  # fmt: skip


#: Deepest nesting of tables and arrays a scenario or robot file may have (the formats
#: need 5): deeper files are refused whatever Python's recursion limit is.
MAX_DEPTH = 64


def too_deep(doc, limit: int = MAX_DEPTH) -> bool:
    """True when ``doc`` (parsed TOML) nests tables/arrays deeper than ``limit``; iterative,
    so it cannot itself hit the recursion limit."""
    stack = [(doc, 0)]
    while stack:
        obj, depth = stack.pop()
        if depth > limit:
            return True
        if isinstance(obj, dict):
            stack.extend((v, depth + 1) for v in obj.values())
        elif isinstance(obj, list):
            stack.extend((v, depth + 1) for v in obj)
    return False


def read_toml(path, what: str, error: type[RedundancyError] = ScenarioError) -> dict:
    """Parse the TOML file ``path`` (a ``what`` file: "scenario", "robot", "sweep"...), every
    failure a one-line ``error`` naming the file: missing, a directory, unreadable, not
    UTF-8, not TOML, or nested deeper than :data:`MAX_DEPTH`."""
    import tomllib
    from pathlib import Path

    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise error(f"{path}: {what} file not found") from None
    except IsADirectoryError:
        raise error(f"{path}: is a directory, not a {what} file") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path.name}: not valid TOML ({cut(exc, 160)})") from None
    except UnicodeDecodeError:
        raise error(f"{path.name}: not a UTF-8 text file") from None
    except RecursionError:
        raise error(f"{path.name}: nested too deeply to read") from None
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} file ({exc.strerror})") from None
    if too_deep(doc):
        raise error(f"{path.name}: nested too deeply to read")
    return doc
