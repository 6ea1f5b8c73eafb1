#!/usr/bin/env bash
# Set up pdflow on a Debian 12 machine: Debian's PETSc/MPI/HDF5 stack, then a venv that sees
# it, with pdflow installed in editable mode. Idempotent: a second run only checks.
# Cluster users with their own PETSc skip this: see README, "Installing on a cluster".
set -euo pipefail
cd "$(dirname "$0")/.."

VENV=${VENV:-.venv}
SYSTEM_PYTHON=${SYSTEM_PYTHON:-/usr/bin/python3}
APT_PACKAGES="python3-petsc4py python3-mpi4py python3-h5py-mpi python3-numpy python3-scipy
  python3-matplotlib python3-pytest python3-yaml python3-meshio python3-venv petsc-dev
  openmpi-bin gcc libc6-dev"

stack_ok() {
  "$SYSTEM_PYTHON" - <<'PY' 2>/dev/null
import mpi4py, yaml, scipy, matplotlib, pytest, meshio, numpy
import petsc4py; petsc4py.init([]); from petsc4py import PETSc
import h5py._debian_h5py_mpi
PY
}

if ! stack_ok || ! command -v mpirun >/dev/null || ! command -v cc >/dev/null; then
  if ! command -v apt-get >/dev/null; then
    echo "setup: $SYSTEM_PYTHON lacks the PETSc/MPI/HDF5 stack and this is not a Debian" \
         "machine; see README, 'Installing on a cluster'" >&2
    exit 1
  fi
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "setup: installing Debian packages (about a minute)"
  $SUDO apt-get update -qq
  # shellcheck disable=SC2086
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends \
    $APT_PACKAGES >/dev/null
fi

if [ ! -x "$VENV/bin/python" ]; then
  echo "setup: creating $VENV (sees Debian's packages)"
  "$SYSTEM_PYTHON" -m venv --system-site-packages "$VENV"
fi
if ! "$VENV/bin/python" -c "import pdflow" 2>/dev/null \
   || [ setup.py -nt "$VENV/.pdflow-installed" ] \
   || [ pdflow/peridynamics/kernels/osb_kernel.c -nt "$VENV/.pdflow-installed" ] \
   || [ pdflow/flow/q1_kernel.c -nt "$VENV/.pdflow-installed" ]; then
  "$VENV/bin/python" -m pip install --quiet --no-build-isolation --no-deps -e .
  touch "$VENV/.pdflow-installed"
fi
echo "setup: ready ($VENV/bin/python)"
