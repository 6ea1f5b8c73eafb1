#!/bin/bash
#SBATCH --job-name=pdflow-scaling
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=64
#SBATCH --time=02:00:00
#SBATCH --output=pdflow-scaling-%j.out
# Strong scaling 1..256 ranks and weak scaling (1e6 points per rank) of pdflow.
# Edit the module line for your site; submit from the pdflow checkout: sbatch jobs/slurm/...
module load petsc py-petsc4py py-mpi4py py-h5py 2>/dev/null || true
export PDFLOW_ROOT=${PDFLOW_ROOT:-$SLURM_SUBMIT_DIR}
export LAUNCH="srun --cpu-bind=cores -n"
export RANKS_STRONG="1 2 4 8 16 32 64 128 256"
export RANKS_WEAK="1 4 16 64 256"
export RESULTS=${RESULTS:-$PDFLOW_ROOT/pdflow-out/scaling-$SLURM_JOB_ID}
source "$PDFLOW_ROOT/jobs/common.sh"
