"""The library's whole step kernel (``redundancy.compiled.step.step``: every stage, the QP,
the distance kernels) compiled ahead of time by ``numba.pycc``, unchanged, into
``OUTDIR/full_pycc*.so``: does the deprecated AOT mode take the layer as it is?

    PYTHONPATH=src python benchmarks/aot/full_step_pycc.py OUTDIR
"""

from __future__ import annotations

import sys

import numba as nb
from numba.pycc import CC

from redundancy.compiled.step import step

SIG = "i8(f8[::1], i8[::1], f8[::1], f8)"


@nb.njit
def step_loop(buf, idx, q, t, reps):
    s = 0
    for _ in range(reps):
        s = step(buf, idx, q, t)
    return s


def main(outdir: str) -> None:
    cc = CC("full_pycc")
    cc.output_dir = outdir
    cc.export("step", SIG)(step.py_func)
    cc.export("step_loop", "i8(f8[::1], i8[::1], f8[::1], f8, i8)")(step_loop.py_func)
    cc.compile()


if __name__ == "__main__":
    main(sys.argv[1])
