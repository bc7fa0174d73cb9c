"""numba options in one place.

cache=True so a second start loads compiled code from __pycache__ instead of recompiling.
fastmath without 'nnan'/'ninf': the divergence guard must still see NaN and inf.
"""
import os

import numba   # importing numba does not load the threading layer: the setting below still wins

# numba's OpenMP threading layer spins for a while between parallel regions by default. When
# another process competes for the 2 cores (the node beside a test, a viewer, a second
# simulation) a spinning thread holds a core the other one needs: measured 0.7 ms -> 108 ms per
# step at 800 particles (first session); two simulations sharing the cores, 0.22 ms/step each
# passive, 3.2 with a bounded spin, 0.38 spinning forever (ACTIVE, which also burns a core
# between the node's frames). Must be set before libgomp loads, i.e. before the first parallel
# call; a user's own OMP_WAIT_POLICY wins (ACTIVE is the fastest on a machine of one's own).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
# The price of passive waiting: a parallel region after a pause of 20 us - 1 ms starts in
# 12-100 us (the worker must be woken) instead of ~2 us with spinning workers (measured). A
# small scene's step is a few such regions, so it runs faster on one thread (pass_threads).
SPINNING = os.environ["OMP_WAIT_POLICY"].strip().upper() == "ACTIVE"


# Break-even size, dam break, 1 thread / 2 threads ms per step (passive workers): WCSPH 0.56 at
# 800 particles, 0.90 at 5 000, 1.21 at 16 000; DFSPH (~50 regions per step) 0.28, 0.70, and
# 0.92-1.5 at 16 000 depending on the run.
SERIAL_BELOW = 8000


def pass_threads(n: int) -> int:
    """Threads for the passes of an n-particle step: 1 below SERIAL_BELOW when workers sleep
    between regions, else all of them."""
    if not SPINNING and n < SERIAL_BELOW:
        return 1
    return numba.config.NUMBA_NUM_THREADS


# Only the neighbour loops run in parallel. Even with awake workers a parallel region costs
# microseconds to start, more than a whole O(N) loop such as a kick takes for 1 000 particles,
# so the memory-bound per-particle loops stay serial.
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
JIT = dict(cache=True, fastmath=FASTMATH)
