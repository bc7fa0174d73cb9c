"""numba options in one place.

cache=True so a second start loads compiled code from __pycache__ instead of recompiling.
fastmath without 'nnan'/'ninf': the divergence guard must still see NaN and inf.
"""
import os

import numba   # importing numba does not load the threading layer: the setting below still wins

# Passive OpenMP workers: a worker spinning between parallel regions holds a core that another
# process (the node beside a simulation, a viewer, a second simulation) needs, which slows a
# shared machine by orders of magnitude. Set before libgomp loads, i.e. before the first
# parallel call; a user's own OMP_WAIT_POLICY wins (ACTIVE is fastest on a machine of one's own).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
# The price: a parallel region after a pause starts only once its sleeping worker is woken, so a
# small scene, whose step is a few short regions, runs faster on one thread (pass_threads).
SPINNING = os.environ["OMP_WAIT_POLICY"].strip().upper() == "ACTIVE"

# Threading layer: TBB where it is installed (setup.py installs it on x86-64), else OpenMP
# (passive, above), else workqueue; a user's NUMBA_THREADING_LAYER wins. TBB's idle workers
# sleep (no core held between frames), a region starts in microseconds right after another,
# and its work stealing lets the calling thread take the chunks of a worker that another
# process has descheduled, where an OpenMP team waits for it (docs/dfsph_speed.md).
if "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER_PRIORITY = ["tbb", "omp", "workqueue"]

# The particle count from which two threads beat one with passive OpenMP workers (sph_bench
# throughput measures the break-even; docs/ has the figures); smaller scenes step on one thread
# there. TBB's sleeping workers start a region in microseconds, so on TBB every size uses all.
SERIAL_BELOW = 8000


def threading_layer() -> str:
    """The threading layer numba runs parallel regions on (starts its threads if needed)."""
    try:
        return numba.threading_layer()
    except ValueError:              # no parallel region yet: launch the layer to find out
        numba.get_num_threads()
        return numba.threading_layer()


def pass_threads(n: int) -> int:
    """Threads for the passes of an n-particle step: all of them on TBB or with spinning
    OpenMP workers; with passive OpenMP workers, one below SERIAL_BELOW (waking a sleeping
    worker costs more than a small scene's loop). Every layer gives the same result on any
    number of threads: the passes write per particle, and the solves' sums go in fixed
    chunks (solvers/dfsph/passes.py)."""
    if SPINNING or n >= SERIAL_BELOW or threading_layer() == "tbb":
        return numba.config.NUMBA_NUM_THREADS
    return 1


# Only the neighbour loops run in parallel. Even with awake workers a parallel region costs
# microseconds to start, more than a whole O(N) loop such as a kick takes for 1 000 particles,
# so the memory-bound per-particle loops stay serial.
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
JIT = dict(cache=True, fastmath=FASTMATH)

# The solves' pair loops (a neighbour's value gathered, times a stored gradient, summed):
# without 'reassoc' LLVM keeps each sum a scalar chain instead of vectorising it with AVX
# gathers, which on the development VM's Xeon ran 1.55x slower (docs/dfsph_speed.md). The
# kernel-evaluating passes keep JIT: their arithmetic vectorises and pays.
JIT_GATHER = dict(cache=True, fastmath=FASTMATH - {"reassoc"})

# Compiled control flow that must round as Python does (solvers/dfsph/one_level.py, a solve's
# loop moved out of Python with the same iterations): no fastmath, so no reassociated sums and
# no division by a reciprocal in its scalar arithmetic.
JIT_EXACT = dict(cache=True)
