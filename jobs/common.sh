# Shared by the SLURM and PBS templates: set up once, smoke-test on 2 ranks, then sweep.
# Expects: LAUNCH (e.g. "srun -n" or "mpiexec -n"), RANKS_STRONG, RANKS_WEAK, RESULTS.
set -euo pipefail
cd "${PDFLOW_ROOT:?set PDFLOW_ROOT to the pdflow checkout}"
mkdir -p "$RESULTS"

# 1. set up once: a venv that sees the cluster's PETSc/petsc4py/mpi4py/h5py (modules loaded
#    by the template), pdflow installed editable; a second job reuses it.
if [ ! -x .venv-cluster/bin/python ]; then
  "${PYTHON:-python3}" -m venv --system-site-packages .venv-cluster
  .venv-cluster/bin/python -m pip install --quiet --no-build-isolation --no-deps -e .
fi
PY=$PWD/.venv-cluster/bin/python
$LAUNCH 2 $PY -m pdflow doctor

# 2. smoke test: the default scene, shortened, on 2 ranks
$LAUNCH 2 $PY -m pdflow run consolidation -o "$RESULTS/smoke" --set time.t_end=0.002 \
  --set output.times=[]

# 3. strong scaling: the 1e6-point scenes at each rank count, one CSV per point; the
#    coupled scene also with the flow multigrid, whose iteration count does not grow with
#    the ranks as block Jacobi's does
for case in scaling-pd scaling-coupled scaling-coupled:mg; do
  scene=${case%%:*}
  options=()
  label=$scene
  if [ "$case" != "$scene" ]; then options=(-flow_pc_type mg); label=$scene-mg; fi
  for n in $RANKS_STRONG; do
    out="$RESULTS/strong/$label-n$n"
    $LAUNCH "$n" $PY -m pdflow run "scripts/scenes/$scene.yaml" -o "$out" ${options[@]+"${options[@]}"}
    $PY scripts/bench_scaling.py --record "$out/summary.json" --csv "$out.csv" --label "$label"
  done
done

# 4. weak scaling: 1e6 points per rank (the domain grows with the rank count)
for n in $RANKS_WEAK; do
  side=$($PY -c "import math; print(round(math.sqrt($n), 6))")
  out="$RESULTS/weak/scaling-pd-n$n"
  $LAUNCH "$n" $PY -m pdflow run scripts/scenes/scaling-pd.yaml -o "$out" \
    --set domain.width="$side" --set domain.height="$side"
  $PY scripts/bench_scaling.py --record "$out/summary.json" --csv "$out.csv" \
    --label scaling-pd-weak
done

$PY scripts/scaling_report.py "$RESULTS" -o "$RESULTS/report"
