"""The compiled hot path: every numba kernel of the library lives in this package.

Each module here has a plain-numpy twin of the same math in
:mod:`redundancy.reference`, which the tests compare against.
Kernels take plain arrays (no Python objects) and allocate nothing.
"""

from . import warmup as _warmup

# First import: drop kernels cached from older sources, then, on a cold cache with a second
# core, compile the distance kernel there while this process goes on (compiled.warmup).
_warmup.drop_stale_caches()
_warmup.start_background()
