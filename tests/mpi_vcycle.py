"""The fused V-cycle (pdflow.flow.vcycle) against PCMG's under any number of ranks.

    mpirun -n N python3 tests/mpi_vcycle.py OUT.json

For each case (grid, rank layout, how many levels carry a stencil) two identical
heterogeneous flow systems are built under -flow_pc_type mg, one with the fused cycle and
one with ``-flow_mg_fused false`` (PCMG on the same hierarchy and options). Both
preconditioners are applied to the same random vectors, and CG solves the same system with
each; then both systems take the same random coefficient changes (a contrast of 10^5, as a
crack makes) through the incremental update, and the comparison is repeated, which checks
that the fused cycle's smoother and inner PCMG follow the operator; then a band of elements
changes as a crack's do ("band": the set-up renews the changed rows only). Writes, per case, the
number of fused levels, the largest relative difference of the two applies, the two
iteration counts and the relative difference of the two solutions to OUT.json; the same
for a third system whose fused levels run in single precision (``-flow_mg_fused_single``)
against PCMG's double cycle ("single initial", "single changed"; with every stencil level
fused, where each of its loops runs). Last, a
fused system is left alive at exit, undestroyed, as a run may leave its solver, and the PC
of a destroyed one is kept by a script: the process must still exit cleanly (the
interpreter's teardown hands its PETSc objects to PetscFinalize, when a Python PC can no
longer call back).
"""

import json
import sys

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from mpi_multigrid import heterogeneous_system  # noqa: E402
from pdflow.flow.vcycle import LIBRARY  # noqa: E402

CASES = {"161x81": (161, 81), "64x37": (64, 37)}
#: the solver options of each setting: mg_stencil_min_nodes 0 gives every coarse level above
#: the coarsest a stencil (all levels are then fused but the inner PCMG's two), its default
#: the finest level alone here; mg_coarse_max_nodes 0 coarsens as far as the grid goes
SETTINGS = {"all stencil levels fused": {"mg_stencil_min_nodes": "0", "mg_coarse_max_nodes": "0"},
            "finest fused": {"mg_coarse_max_nodes": "0"},
            "default hierarchy": {}}
APPLIES = 3
RTOL = "1e-12"
#: the relative change of the smoothers' damping that the comparison must detect
PERTURBATION = 1e-9


def build(sizes, layout, settings, fused, single=False):
    """(flow, step) under ``settings`` and multigrid, fused or not (in single precision or
    not); the options database is left as it was found (the defaults installed for a run
    among it)."""
    given = dict(settings, pc_type="mg", mg_fused=str(fused), mg_fused_single=str(single),
                 ksp_rtol=RTOL)
    options = PETSc.Options("flow_")
    before = {key: options.getString(key) for key in given if options.hasName(key)}
    for key, value in given.items():
        options[key] = value
    flow, step = heterogeneous_system(sizes, layout, 0.01)
    for key in given:
        if key in before:
            options[key] = before[key]
        else:
            del options[key]
    return flow, step


def change(flow, step, seed):
    rng = np.random.default_rng(seed + 100 * PETSc.COMM_WORLD.getRank())
    changed = rng.random(flow.element_shape) < 0.2
    flow.update(changed, storage=1e-9 * rng.uniform(0.5, 2.0, changed.shape),
                mobility=1e-10 * 10.0 ** rng.uniform(-1.0, 4.0, changed.shape))
    step._build_system()


def change_band(flow, step, sizes):
    """A crack's change: the elements of one row across the grid (at half its height, on
    the rank boundary of a y-split layout of two ranks) as mobile as the most mobile of the
    random change (1e-8), so that the weights change in a few rows only and the fused
    cycle's set-up renews just those."""
    _, J = flow.element_grid()
    changed = J == (sizes[1] - 1) // 2
    flow.update(changed, mobility=np.where(changed, 1e-8, 0.0))
    step._build_system()


def compare(fused, reference, perturb=True):
    """{apply: largest relative difference of the PC applies, perturbed (with ``perturb``):
    the same with the fused cycle's damping changed by PERTURBATION, iterations: [fused,
    reference], solution: relative difference of the CG solutions}."""
    pcs = [step.ksp.getPC() for step in (fused, reference)]
    for step in (fused, reference):
        step.ksp.setUp()
    b = fused.A.createVecLeft()
    y = [b.duplicate(), b.duplicate()]
    worst = 0.0
    for _ in range(APPLIES):
        b.setRandom()
        worst = max(worst, apply_difference(pcs, b, y))
    result = {"apply": worst}
    if perturb:
        cycle = fused.vcycle
        cycle.omega *= 1.0 + PERTURBATION
        cycle.setUp(pcs[0])
        result["perturbed"] = apply_difference(pcs, b, y)
        cycle.omega /= 1.0 + PERTURBATION
        cycle.setUp(pcs[0])
    iterations = []
    for step, x in zip((fused, reference), y):
        x.set(0.0)
        step.ksp.solve(b, x)
        iterations.append(step.ksp.getIterationNumber())
    scale = y[1].norm()
    y[0].axpy(-1.0, y[1])
    result.update(iterations=iterations, solution=y[0].norm() / scale)
    for vec in [b] + y:
        vec.destroy()
    return result


def compare_single(single, reference):
    """``compare`` of the single-precision cycle with PCMG's, without the perturbation (a
    change of 1e-9 in omega is below float's rounding)."""
    return compare(single, reference, perturb=False)


def apply_difference(pcs, b, y):
    """Relative difference (max norm) of the two PCs applied to b, into y."""
    for pc, out in zip(pcs, y):
        pc.apply(b, out)
    scale = y[1].norm(PETSc.NormType.INFINITY)
    y[0].axpy(-1.0, y[1])
    return y[0].norm(PETSc.NormType.INFINITY) / scale


def case(sizes, layout, settings):
    fused, reference = build(sizes, layout, settings, True), \
        build(sizes, layout, settings, False)
    # the single-precision cycle where every fused loop runs (coarse levels' post too)
    singles = [build(sizes, layout, settings, True, single=True)] \
        if settings is SETTINGS["all stencil levels fused"] else []
    if fused[1].vcycle is None or reference[1].vcycle is not None or \
            any(not step.vcycle.in_single for _, step in singles) or fused[1].vcycle.in_single:
        raise SystemExit(f"{sizes} {layout}: the fused cycle was not installed as asked")
    result = {"fused_levels": fused[1].vcycle.levels(),
              "levels": len(fused[1].multigrid.levels),
              "initial": compare(fused[1], reference[1])}
    for _, step in singles:
        result["single initial"] = compare_single(step, reference[1])
    for flow, step in [fused, reference] + singles:
        change(flow, step, 5)
    result["changed"] = compare(fused[1], reference[1])
    for _, step in singles:
        result["single changed"] = compare_single(step, reference[1])
    for flow, step in [fused, reference] + singles:
        change_band(flow, step, sizes)
    lo, hi = fused[1].stencil.changed_rows        # (a rank away from the band has none)
    result["band rows"] = [PETSc.COMM_WORLD.tompi4py().allreduce(hi - lo, op=MPI.MAX),
                           fused[1].stencil.owned_shape[0] + 2]
    result["band"] = compare(fused[1], reference[1])
    for _, step in singles:
        result["single band"] = compare_single(step, reference[1])
    for flow, step in [fused, reference] + singles:
        step.destroy()
        flow.destroy()
    return result


def main(out):
    comm = PETSc.COMM_WORLD
    size = comm.getSize()
    report = {"size": size, "compiled": LIBRARY is not None, "results": {}}
    if LIBRARY is not None:
        for name, sizes in CASES.items():
            for layout in ((size, 1), (1, size)):
                for label, settings in SETTINGS.items():
                    if label == "default hierarchy" and name != "161x81":
                        continue              # 64x37 makes two levels: nothing to fuse
                    report["results"][f"{name} ranks {layout}, {label}"] = \
                        case(sizes, layout, settings)
    if comm.getRank() == 0:
        with open(out, "w") as f:
            json.dump(report, f, indent=1)
    if LIBRARY is not None:
        LEFT_AT_EXIT.extend(build(CASES["64x37"], (size, 1), SETTINGS["finest fused"], True))
        LEFT_AT_EXIT[1].ksp.setUp()
        flow, step = build(CASES["64x37"], (size, 1), SETTINGS["finest fused"], True)
        step.ksp.setUp()
        LEFT_AT_EXIT.append(step.ksp.getPC())      # a wrapper that outlives its solver
        step.destroy()
        flow.destroy()


LEFT_AT_EXIT = []


if __name__ == "__main__":
    main(sys.argv[1])
