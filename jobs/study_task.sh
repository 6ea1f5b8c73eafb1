# One task of the forerunning study's array job (sourced by the SLURM and PBS templates):
# task N makes the N-th run of `scripts/forerunning_study.py --list`; the task "assemble"
# writes the study's tables and figures from the finished runs (--read-only).
# Expects: LAUNCH (e.g. "srun -n"), RANKS, TASK (a number or "assemble"), STUDY_ARGS (the
# grids and steps, the same for every task: "--dx 0.005 0.0025 --dt-factors 1 0.5").
set -euo pipefail
cd "${PDFLOW_ROOT:?set PDFLOW_ROOT to the pdflow checkout}"
if [ ! -x .venv-cluster/bin/python ]; then   # the first task of a site sets up, as common.sh
  "${PYTHON:-python3}" -m venv --system-site-packages .venv-cluster
  .venv-cluster/bin/python -m pip install --quiet --no-build-isolation --no-deps -e .
fi
PY=$PWD/.venv-cluster/bin/python
export PDFLOW_LAUNCH="$LAUNCH"                # what the study's runs are launched with
OUT=${STUDY_OUT:-$PDFLOW_ROOT/pdflow-out/forerunning-study}
# shellcheck disable=SC2086  # STUDY_ARGS is a list of arguments
if [ "$TASK" = assemble ]; then
  $PY scripts/forerunning_study.py -o "$OUT" $STUDY_ARGS --read-only \
    --data "$OUT/forerunning_convergence.csv"
else
  $PY scripts/forerunning_study.py -o "$OUT" --ranks "$RANKS" $STUDY_ARGS --task "$TASK"
fi
