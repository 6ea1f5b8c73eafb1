#!/bin/bash
# The same sequence on this 2-core machine (strong 1, 2; weak 1), as a check of the templates.
export PDFLOW_ROOT=${PDFLOW_ROOT:-$(cd "$(dirname "$0")/.." && pwd)}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export LAUNCH="mpirun --oversubscribe -n"
export RANKS_STRONG="1 2"
export RANKS_WEAK="1"
export PYTHON=${PYTHON:-/usr/bin/python3}   # Debian's, which sees its PETSc
export RESULTS=${RESULTS:-$PDFLOW_ROOT/pdflow-out/scaling-local}
source "$PDFLOW_ROOT/jobs/common.sh"
