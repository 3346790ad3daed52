"""The compiled layer run by the Python interpreter: the same source files, numba's ``njit``
made the identity, so a first run can step while numba compiles in the background
(:mod:`redundancy.compiled.warmup`).

:func:`module` returns the twin of ``redundancy.compiled.<name>``: the module's source
executed again under the name ``redundancy._interpreted.<name>``, its ``import numba``
answered by a stand-in whose ``njit`` returns the function itself. The two intrinsics of the
layer (stack buffers in the distance kernel, shaped views of flat buffers) have numpy
equivalents here; an intrinsic without one stops the load with an error naming it. Same
code, same buffers, so a controller can switch from the twin to the compiled kernels between
two steps and carry on: the tests hold the two to 1e-9 (floating point differs only where
LLVM and CPython round differently). About 2 ms a step on the README's controller, against
7 µs compiled. numpy's floating-point warnings are off inside the twin, as in compiled code
(a 0/0 becomes NaN, then the step's own status).

Our design: numba's own ``NUMBA_DISABLE_JIT`` does the same for a whole process, but it is
read once at import and would turn off the compiled kernels too.
"""

from __future__ import annotations

import builtins
import functools
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import types
from pathlib import Path

import numpy as np

_HERE = Path(__file__).resolve().parent
_PKG = "redundancy._interpreted"
_SKIP = {"warmup", "interpreted"}  # first-run machinery, not kernels


def _shaped(a, shape):
    return a.reshape(shape)


def _stack_f64(n):
    return np.zeros(n)


def _stack_i64(n):
    return np.zeros(n, dtype=np.int64)


# the interpreter's version of each intrinsic of the compiled layer, by name
_INTRINSICS = {"_shaped": _shaped, "_stack_f64": _stack_f64, "_stack_i64": _stack_i64}


def _njit(*args, **kwargs):
    """``numba.njit`` as the identity: ``@njit`` and ``@njit(...)`` both give the function."""
    if len(args) == 1 and callable(args[0]) and not kwargs:
        return args[0]
    return lambda f: f


def _intrinsic(fn):
    try:
        return _INTRINSICS[fn.__name__]
    except KeyError:
        raise ImportError(
            f"interpreted kernels: no Python equivalent for the intrinsic {fn.__name__!r} "
            "(add one to redundancy.compiled.interpreted._INTRINSICS)"
        ) from None


class _Numba(types.ModuleType):
    """Stands in for ``numba`` in the twin: njit is the identity, carray reshapes the
    stand-in stack buffer; any other name is numba's own (types, for intrinsic typing)."""

    def __init__(self) -> None:
        super().__init__("numba")
        self.njit = _njit
        self.carray = lambda a, shape: a[: int(np.prod(shape))].reshape(shape)

    def __getattr__(self, name):
        import numba

        return getattr(numba, name)


_NUMBA = _Numba()
_EXTENDING = types.ModuleType("numba.extending")
_EXTENDING.intrinsic = _intrinsic


def _import(name, globals=None, locals=None, fromlist=(), level=0):
    if level == 0 and name == "numba":
        return _NUMBA
    if level == 0 and name == "numba.extending" and fromlist:
        return _EXTENDING
    return builtins.__import__(name, globals, locals, fromlist, level)


_BUILTINS = dict(vars(builtins), __import__=_import)


class _Loader(importlib.abc.Loader):
    def __init__(self, path: Path, package: bool) -> None:
        self.path, self.package = path, package

    def create_module(self, spec):
        return None

    def exec_module(self, module) -> None:
        module.__dict__["__builtins__"] = _BUILTINS
        if self.package and self.path.parent == _HERE:
            return  # the layer's own __init__ starts the first-run machinery: not here
        code = compile(self.path.read_bytes(), str(self.path), "exec")
        exec(code, module.__dict__)


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname, path=None, target=None):
        if fullname != _PKG and not fullname.startswith(_PKG + "."):
            return None
        rel = fullname[len(_PKG) :].lstrip(".").split(".") if fullname != _PKG else []
        folder = _HERE.joinpath(*rel)
        if folder.is_dir():
            file = folder / "__init__.py"
            spec = importlib.util.spec_from_file_location(
                fullname, file, loader=_Loader(file, True), submodule_search_locations=[]
            )
            return spec
        file = _HERE.joinpath(*rel[:-1], rel[-1] + ".py")
        if not file.is_file() or rel[-1] in _SKIP:
            return None
        return importlib.util.spec_from_file_location(fullname, file, loader=_Loader(file, False))


_FINDER = _Finder()


@functools.cache
def module(name: str) -> types.ModuleType:
    """The interpreted twin of ``redundancy.compiled.<name>`` (e.g. "step", "distance",
    "stages.limits"), loaded once per process."""
    if _FINDER not in sys.meta_path:  # first: the package's __path__ is the real folder
        sys.meta_path.insert(0, _FINDER)
    return importlib.import_module(f"{_PKG}.{name}")


def call(fn, *args):
    """``fn(*args)`` with numpy's floating-point warnings off, as in compiled code."""
    with np.errstate(all="ignore"):
        return fn(*args)
