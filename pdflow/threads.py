"""One BLAS / OpenMP thread a rank, unless the user chose otherwise.

An MPI run already puts one rank on each core; a threaded BLAS (OpenBLAS starts one thread a
core) under every rank then competes with the other ranks for the same cores, and numpy's
vector operations of the flow solve run several times slower on a busy node. The thread
counts are read when the BLAS library loads, so ``limit_threads`` runs when pdflow is
imported, before its first numpy import; a variable the user has set (to any value) is left
as it is. ``report`` says what was found, for ``doctor``.
"""

import os
import sys

VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")

#: variable -> (value, who set it: "user" or "pdflow"), and whether numpy came first
FOUND = {"variables": {}, "numpy_loaded_first": False}


def limit_threads(environ=None):
    """Set each of VARIABLES the user left unset to 1; record who set what."""
    environ = os.environ if environ is None else environ
    found = {}
    for name in VARIABLES:
        if name in environ:
            found[name] = (environ[name], "user")
        else:
            environ[name] = "1"
            found[name] = ("1", "pdflow")
    FOUND["variables"] = found
    FOUND["numpy_loaded_first"] = "numpy" in sys.modules
    return found


def report():
    """Lines for ``doctor``: the variables and who set them, and the BLAS libraries' thread
    counts where threadpoolctl can read them."""
    chosen = ", ".join(f"{name}={value} ({who})"
                       for name, (value, who) in FOUND["variables"].items())
    lines = [f"threads     {chosen}"]
    if FOUND["numpy_loaded_first"]:
        lines.append("            numpy was imported before pdflow: its BLAS may keep its "
                     "own thread count")
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return lines
    for pool in threadpool_info():
        lines.append(f"            {pool['internal_api']} ({pool['filepath']}): "
                     f"{pool['num_threads']} thread(s)")
    return lines
