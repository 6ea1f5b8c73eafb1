"""One BLAS thread a rank unless the user chose: pdflow sets the thread variables the user
left unset before numpy loads its BLAS, and leaves the user's alone."""

import os
import subprocess
import sys

from pdflow.threads import VARIABLES, limit_threads

THREADS_OF_A_NUMPY_PROCESS = (
    "import pdflow, numpy\n"
    "print([l.split()[1] for l in open('/proc/self/status') if l.startswith('Threads')][0])")


def test_unset_variables_become_one_and_set_ones_stay():
    environ = {"OMP_NUM_THREADS": "4"}
    found = limit_threads(environ)
    assert environ["OMP_NUM_THREADS"] == "4" and found["OMP_NUM_THREADS"] == ("4", "user")
    for name in VARIABLES[1:]:
        assert environ[name] == "1" and found[name] == ("1", "pdflow")


def threads_of_a_process(**variables):
    env = {k: v for k, v in os.environ.items() if k not in VARIABLES}
    env.update(variables)
    result = subprocess.run([sys.executable, "-c", THREADS_OF_A_NUMPY_PROCESS], env=env,
                            capture_output=True, text=True, check=True)
    return int(result.stdout)


def test_a_pdflow_process_runs_numpy_on_one_thread_unless_asked_for_more():
    """The process's own thread count (Linux /proc): one with nothing set, one more when the
    user asks the BLAS for two."""
    assert threads_of_a_process() == 1
    assert threads_of_a_process(OPENBLAS_NUM_THREADS="2", OMP_NUM_THREADS="2") == 2
