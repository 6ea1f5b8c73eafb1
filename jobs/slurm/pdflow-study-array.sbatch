#!/bin/bash
#SBATCH --job-name=pdflow-study
#SBATCH --ntasks=16
#SBATCH --time=24:00:00
#SBATCH --output=pdflow-study-%A_%a.out
# The forerunning study as an array job, one run a task, then its tables. From the checkout:
#   STUDY_ARGS="--dx 0.005 0.0033333333333333335 0.0025 0.0016666666666666668 --dt-factors 1 0.5"
# (1/300 and 1/600 m written in full, as the docs' tables have them: 0.00166667 is another
# scene; the 1.25 mm pair of cases 1 and 2, default and with the cavitation floor:
#   STUDY_ARGS="--dx 0.00125 --only default cavitation --cases dry saturated")
#   n=$(python3 scripts/forerunning_study.py $STUDY_ARGS --list | wc -l)
#   id=$(sbatch --parsable --array=0-$((n - 1)) --export=ALL,STUDY_ARGS="$STUDY_ARGS" \
#        jobs/slurm/pdflow-study-array.sbatch)
#   sbatch --dependency=afterany:$id --ntasks=1 --time=00:30:00 \
#        --export=ALL,STUDY_ARGS="$STUDY_ARGS",TASK=assemble jobs/slurm/pdflow-study-array.sbatch
# Edit the module line for your site.
module load petsc py-petsc4py py-mpi4py py-h5py 2>/dev/null || true
export PDFLOW_ROOT=${PDFLOW_ROOT:-$SLURM_SUBMIT_DIR}
export LAUNCH="srun --cpu-bind=cores -n"
export RANKS=${SLURM_NTASKS:-16}
export TASK=${TASK:-${SLURM_ARRAY_TASK_ID:?submit as an array job, or set TASK=assemble}}
source "$PDFLOW_ROOT/jobs/study_task.sh"
