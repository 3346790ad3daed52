"""Temporary shim (being written): plain-numpy reference of redundancy.compiled.distance."""

import numpy as np

from ..compiled import distance as _c


def prim_distance(a, b):
    out = np.empty(10)
    d = _c.prim_distance(np.asarray(a, float), np.asarray(b, float), out)
    return d, out[1:4].copy(), out[4:7].copy(), out[7:10].copy()


def bound_distance(a, b):
    return _c.bound_distance(np.asarray(a, float), np.asarray(b, float))
