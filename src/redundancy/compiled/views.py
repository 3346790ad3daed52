"""Shaped views of flat buffers, for the compiled layer: ``view2(a, r, c)`` is
``a.reshape((r, c))`` and ``view3(a, p, r, c)`` is ``a.reshape((p, r, c))`` for a contiguous
1-D float or int array ``a`` of exactly that many elements.

Why not ``reshape``: numba's ``reshape`` carries an error path that formats the shapes into
its message, and that string-formatting code (about a quarter of a megabyte of LLVM IR) is
linked into, optimised in and emitted with every kernel that reshapes. The step carves all its
scratch out of one buffer, so it reshapes a few dozen times; these views cost a size check
with a fixed message instead (docs/performance.md, "First run").
"""

from __future__ import annotations

import numba as nb
from numba.core import cgutils, types
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array


@intrinsic
def _shaped(typingctx, arr, shape):
    """The C-ordered view of the 1-D contiguous ``arr`` with the tuple ``shape`` (unchecked)."""
    if not (isinstance(arr, types.Array) and arr.ndim == 1 and arr.layout == "C"):
        return None
    if not isinstance(shape, types.BaseTuple) or not all(
        isinstance(t, types.Integer) for t in shape
    ):
        return None
    nd = len(shape)
    rettype = arr.copy(ndim=nd, layout="C")
    sig = rettype(arr, shape)

    def codegen(context, builder, sig, args):
        src = make_array(sig.args[0])(context, builder, args[0])
        dims = [
            context.cast(builder, d, t, types.intp)
            for d, t in zip(cgutils.unpack_tuple(builder, args[1], nd), sig.args[1], strict=True)
        ]
        strides = []
        s = src.itemsize
        for d in reversed(dims):
            strides.insert(0, s)
            s = builder.mul(s, d)
        out = make_array(rettype)(context, builder)
        populate_array(
            out,
            data=src.data,
            shape=dims,
            strides=strides,
            itemsize=src.itemsize,
            meminfo=src.meminfo,
            parent=src.parent,
        )
        return impl_ret_borrowed(context, builder, rettype, out._getvalue())

    return sig, codegen


@nb.njit(cache=True, inline="always")
def view2(a, r, c):
    """``a.reshape((r, c))`` for a contiguous 1-D ``a`` of ``r * c`` elements."""
    if a.shape[0] != r * c:
        raise ValueError("view2: the buffer does not hold r * c elements")
    return _shaped(a, (r, c))


@nb.njit(cache=True, inline="always")
def view3(a, p, r, c):
    """``a.reshape((p, r, c))`` for a contiguous 1-D ``a`` of ``p * r * c`` elements."""
    if a.shape[0] != p * r * c:
        raise ValueError("view3: the buffer does not hold p * r * c elements")
    return _shaped(a, (p, r, c))
