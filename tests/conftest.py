"""Shared test helpers. MPI tests run ``python -m pdflow`` under mpirun in a subprocess, so
an abort cannot hang pytest, and compare with the serial run (after pySDC's practice)."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import petsc4py

petsc4py.init([])

import pytest  # noqa: E402

from shards import pytest_addoption, pytest_runtestloop  # noqa: E402, F401 (its hooks)
from pdflow.flow.solver_options import install_flow_options  # noqa: E402

# the flow solver's defaults, as the build step installs them for a run (tests that make a
# ThetaStep directly need them too)
install_flow_options({})

ROOT = Path(__file__).resolve().parents[1]


def pytest_configure(config):
    config.addinivalue_line("markers", "mpi: runs pdflow under mpirun (in a subprocess)")
    config.addinivalue_line("markers", "slow: takes more than a few seconds; `make test-fast` "
                                       "leaves it out")
SCENES = Path(__file__).resolve().parent / "scenes"


def mpi_env():
    env = dict(os.environ)
    env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1", PYTHONPATH=str(ROOT),
               OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    return env


def run_pdflow(args, ranks=None, timeout=600, cwd=None):
    """Run ``python -m pdflow ARGS`` (under ``mpirun -n ranks`` if given); CompletedProcess."""
    command = [sys.executable, "-m", "pdflow", *map(str, args)]
    if ranks is not None:
        command = ["mpirun", "--oversubscribe", "-n", str(ranks), *command]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout,
                          env=mpi_env(), cwd=cwd or ROOT)


def mpi_script_report(script, n, out, timeout=300):
    """Run a tests/mpi_*.py script on n ranks with its JSON report written to ``out``: the
    report, after checking a clean exit and its rank count."""
    command = ["mpirun", "--oversubscribe", "-n", str(n), sys.executable, str(script), str(out)]
    done = subprocess.run(command, env=mpi_env(), capture_output=True, text=True,
                          timeout=timeout)
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(Path(out).read_text())
    assert report["size"] == n
    return report


def mpi_script_reports(tmp_path_factory, script, timeout=300):
    """report(n): ``mpi_script_report`` of ``script`` on n ranks, each rank count run once."""
    reports = {}

    def report(n):
        if n not in reports:
            out = tmp_path_factory.mktemp(f"{Path(script).stem}-n{n}") / "report.json"
            reports[n] = mpi_script_report(script, n, out, timeout)
        return reports[n]
    return report


@pytest.fixture
def pdflow():
    return run_pdflow


def read_history(outdir):
    """A run's history.csv as {column: array}."""
    import numpy as np
    with open(Path(outdir) / "history.csv") as f:
        rows = list(csv.DictReader(f))
    return {key: np.array([float(r[key]) for r in rows]) for key in rows[0]}


def read_summary(outdir):
    return json.loads((Path(outdir) / "summary.json").read_text())
