"""numpy, loaded before anything else minimill imports, with one BLAS thread unless the user chose a number.

numpy's OpenBLAS otherwise starts a worker thread per extra CPU when it loads
(≈ 20 ms), and each then spins (sched_yield) for about 2**28 TSC cycles
(≈ 0.1 s of a CPU) waiting for work before it sleeps: on a 2-CPU machine a core
taken from a job's two simulation threads, for BLAS work minimill does not
ask for. Its numpy work is element-wise, and its few matrix calls (eigenvalues
of state-space models of tens of states, a ballbar's 3-column least squares)
are far below the sizes where BLAS threads pay (BENCHMARKS.md, the
whole-process section, session 11).

OpenBLAS reads the variable once, when it loads; it is taken out of the
environment again at once, so that programs this process starts see the
user's environment. A user's own ``OPENBLAS_NUM_THREADS``,
``GOTO_NUM_THREADS`` or ``OMP_NUM_THREADS`` (the variables OpenBLAS reads, in
its order), or a numpy imported before minimill, is left as it is;
``threadpoolctl.threadpool_limits(n)`` raises the count at run time.
"""

from __future__ import annotations

import importlib
import os
import sys

BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")


def load_numpy() -> None:
    """Import numpy, with one BLAS thread where nobody chose a number."""
    if "numpy" in sys.modules or any(v in os.environ for v in BLAS_THREAD_VARIABLES):
        importlib.import_module("numpy")
        return
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    try:
        importlib.import_module("numpy")
    finally:
        del os.environ["OPENBLAS_NUM_THREADS"]


load_numpy()
