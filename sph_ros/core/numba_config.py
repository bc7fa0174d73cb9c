"""numba options in one place.

cache=True so a second start loads compiled code from __pycache__ instead of recompiling.
fastmath without 'nnan'/'ninf': the divergence guard must still see NaN and inf.
"""
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
JIT = dict(cache=True, fastmath=FASTMATH)
