"""numba's two ways with the plain-Python kernel of ``pose_kernel.py``: just in time and ahead
of time (``numba.pycc``).

:func:`jitted` loads ``pose_kernel.py`` afresh and wraps each of its functions in
``numba.njit`` (numba resolves the calls between them through the module's globals, so the
source needs no decorator and stays Pythran's and CPython's too). ``python numba_variants.py
OUTDIR`` compiles it ahead of time with ``numba.pycc`` into ``OUTDIR/pose_pycc*.so``, which
imports without numba.
"""

from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path

HERE = Path(__file__).resolve().parent
SIG = "i8(f8[::1], i8[::1], f8[::1], f8)"
LOOP_SIG = "i8(f8[::1], i8[::1], f8[::1], f8, i8)"


def jitted(name: str = "pose_kernel_numba", cache: bool = False) -> types.ModuleType:
    """``pose_kernel.py`` loaded as module ``name`` with every function numba-jitted."""
    import numba as nb

    spec = importlib.util.spec_from_file_location(name, HERE / "pose_kernel.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    for key, val in list(vars(mod).items()):
        if isinstance(val, types.FunctionType) and val.__module__ == name:
            setattr(mod, key, nb.njit(cache=cache)(val))
    return mod


def build_pycc(outdir: Path) -> None:
    """pose_step, empty and pose_loop compiled ahead of time into ``pose_pycc``."""
    from numba.pycc import CC

    mod = jitted("pose_kernel_pycc")
    cc = CC("pose_pycc")
    cc.output_dir = str(outdir)
    cc.export("pose_step", SIG)(mod.pose_step.py_func)
    cc.export("empty", SIG)(mod.empty.py_func)
    cc.export("pose_loop", LOOP_SIG)(mod.pose_loop.py_func)
    cc.compile()


if __name__ == "__main__":
    build_pycc(Path(sys.argv[1]))
