#!/bin/bash
# The long study commands of QUEUE (default jobs/study_queue.txt: a script of scripts/ and its
# arguments a line, # for comments) one after another on a workstation. Run it again after a
# kill or a reboot: finished runs are read again and killed ones continue from their
# checkpoints (pdflow.verification.runs.study_run), so no run is made twice.
#   nohup jobs/study_queue.sh > pdflow-out/study_queue.log 2>&1 &
# To keep the code under study fixed while you work on the checkout, run the queue of a
# worktree of that commit (its kernels built in place):
#   git worktree add ../study HEAD && (cd ../study && .venv/bin/python setup.py build_ext --inplace)
#   PY=$PWD/.venv/bin/python ../study/jobs/study_queue.sh
set -uo pipefail
PDFLOW_ROOT=${PDFLOW_ROOT:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$PDFLOW_ROOT"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OPENBLAS_NUM_THREADS=1
PY=${PY:-$PDFLOW_ROOT/.venv/bin/python}
QUEUE=${QUEUE:-$PDFLOW_ROOT/jobs/study_queue.txt}
grep -v -e '^[[:space:]]*#' -e '^[[:space:]]*$' "$QUEUE" | while read -r line; do
  echo "=== $(date +%T) $line"
  # eval: a line quotes its variant names; /dev/null: mpirun would read the queue's lines
  eval "$PY scripts/$line" > /dev/null < /dev/null
  rc=$?
  echo "=== $(date +%T) rc=$rc"
done
echo "=== $(date +%T) queue done"
