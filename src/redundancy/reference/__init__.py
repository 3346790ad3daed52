"""Plain-numpy references of the compiled kernels (:mod:`redundancy.compiled`).

Slow, readable, used by the tests as the definition of the math.
"""
