"""The test suite on every core (`make test`, `make test-fast`): first the serial tests, in
one pytest process a core, each running the test modules it claims first
(tests/shards.py); then the tests marked mpi, in one process, since each of them runs
pdflow under mpirun on the cores itself.

    python scripts/run_tests.py [--jobs N] [-m EXPR] [PYTEST ARGS ...]

-m EXPR selects within both parts (e.g. -m "not slow"); the other arguments go to every
pytest process (default: the tests folder). Exit status: 0 when every part passed, else the
first non-zero pytest status. A serial process's output is printed when it ends.
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def available_cores():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:       # not on Linux
        return os.cpu_count() or 1


def marker(part, expression):
    return part if not expression else f"{part} and ({expression})"


def pytest_command(expression, extra, *options):
    return [sys.executable, "-m", "pytest", "-q", "-m", expression, *options, *extra]


def run_serial_part(jobs, expression, extra):
    """The tests not marked mpi in ``jobs`` processes sharing out the modules; their exit
    statuses (5, no test selected, is 0 for a process that found every module taken)."""
    print(f"--- tests not marked mpi, in {jobs} pytest processes (each one's output when it "
          f"ends)", flush=True)
    with tempfile.TemporaryDirectory(prefix="pdflow-test-claims-") as claims:
        processes = []
        for k in range(jobs):
            log = open(os.path.join(claims, f"process{k}.log"), "w+")
            command = pytest_command(marker("not mpi", expression), extra,
                                     f"--claim-dir={claims}", "-p", "no:cacheprovider",
                                     f"--basetemp={os.path.join(claims, f'tmp{k}')}")
            processes.append((subprocess.Popen(command, cwd=ROOT, stdout=log,
                                               stderr=subprocess.STDOUT), log))
        statuses = []
        for k, (process, log) in enumerate(processes):
            status = process.wait()
            log.seek(0)
            print(f"--- serial tests, process {k + 1} of {jobs}", flush=True)
            sys.stdout.write(log.read())
            log.close()
            statuses.append(0 if status == 5 else status)
    return statuses


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=available_cores(),
                        help="pytest processes for the serial tests (default: the cores)")
    parser.add_argument("-m", dest="expression", default="",
                        help="pytest marker expression, applied to both parts")
    args, extra = parser.parse_known_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs must be at least 1, got {args.jobs}")
    extra = extra or ["tests"]
    start = time.perf_counter()
    statuses = run_serial_part(args.jobs, args.expression, extra)
    serial = time.perf_counter() - start
    print(f"--- tests marked mpi (serial part: {serial:.0f} s on {args.jobs} processes)",
          flush=True)
    mpi = subprocess.run(pytest_command(marker("mpi", args.expression), extra), cwd=ROOT)
    statuses.append(0 if mpi.returncode == 5 else mpi.returncode)
    print(f"--- suite: {time.perf_counter() - start:.0f} s; pytest exit statuses {statuses}",
          flush=True)
    return next((s for s in statuses if s != 0), 0)


if __name__ == "__main__":
    sys.exit(main())
