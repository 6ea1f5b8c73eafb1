"""The fused V-cycle (pdflow/flow/vcycle.py) is PCMG's V(1,1) cycle, on every layout.

tests/mpi_vcycle.py builds the same heterogeneous flow system twice under multigrid, once
with the fused cycle and once with PCMG (-flow_mg_fused false), and compares the two
preconditioners' applies, CG's iteration counts and solutions, before and after a
coefficient change of contrast 10^5, and the same for a third system whose fused levels run
in single precision; it ends with a fused solver left alive at exit, which must not crash
the exit.
"""

import pathlib

import pytest

from conftest import mpi_script_reports

SCRIPT = pathlib.Path(__file__).with_name("mpi_vcycle.py")
#: fused levels per case: all the stencil levels but the inner PCMG's two, or the finest;
#: the default hierarchy of 161 x 81 stops at 41 x 21 (3 levels: only the finest to fuse)
EXPECTED_FUSED = {("161x81", "all stencil levels fused"): 3, ("161x81", "finest fused"): 1,
                  ("161x81", "default hierarchy"): 1,
                  ("64x37", "all stencil levels fused"): 2, ("64x37", "finest fused"): 1}
EXPECTED_LEVELS = {"161x81": 5, "64x37": 4}
#: the same arithmetic in another order: a few roundings of the largest value
APPLY_TOLERANCE = 1e-14
#: a change of the smoothers' damping by 1e-9 of itself moves the apply by ~1e-10
PERTURBED_AT_LEAST = 1e-11
#: two CG runs to rtol 1e-12 through applies equal to rounding
SOLUTION_TOLERANCE = 1e-11
#: the single-precision cycle: float's rounding (6e-8) over a few operations, not less
#: (it would not be float) and not more (a wrong weight shows at 1e-3 or more)
SINGLE_APPLY = (1e-8, 1e-6)


@pytest.fixture(scope="module")
def vcycle_report(tmp_path_factory):
    run = mpi_script_reports(tmp_path_factory, SCRIPT, timeout=600)

    def report(n):
        found = run(n)
        if not found["compiled"]:
            pytest.skip("the compiled multigrid cycle is not built")
        assert len(found["results"]) == len(EXPECTED_FUSED) * (1 if n == 1 else 2)
        return found
    return report


def cases(report):
    for name, result in report["results"].items():
        grid, rest = name.split(" ranks ")
        yield name, (grid, rest.split("), ", 1)[1]), result


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("n", [1, 2, 3])
def test_the_fused_cycle_applies_pcmgs_preconditioner(vcycle_report, n):
    for name, key, result in cases(vcycle_report(n)):
        assert result["fused_levels"] == EXPECTED_FUSED[key], name
        assert result["levels"] == (3 if key[1] == "default hierarchy"
                                    else EXPECTED_LEVELS[key[0]]), name
        changed, rows = result["band rows"]
        assert 0 < changed <= 2, name         # one element row: its two rows of nodes
        for stage in ("initial", "changed", "band"):
            compared = result[stage]
            print(f"-n {n} {name}, {stage}: {result['fused_levels']} of {result['levels']} "
                  f"levels fused, apply {compared['apply']:.1e} (perturbed "
                  f"{compared['perturbed']:.1e})")
            assert compared["apply"] < APPLY_TOLERANCE, (name, stage)
            assert compared["perturbed"] > PERTURBED_AT_LEAST, (name, stage)


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("n", [1, 2, 3])
def test_cg_takes_the_same_iterations_to_the_same_solution(vcycle_report, n):
    for name, _, result in cases(vcycle_report(n)):
        for stage in ("initial", "changed", "band"):
            compared = result[stage]
            print(f"-n {n} {name}, {stage}: iterations {compared['iterations']}, solutions "
                  f"differ by {compared['solution']:.1e}")
            fused, reference = compared["iterations"]
            assert fused == reference, (name, stage)
            assert compared["solution"] < SOLUTION_TOLERANCE, (name, stage)


@pytest.mark.parametrize("settings, fused", [
    ({}, True),
    ({"mg_levels_ksp_max_it": "2"}, False),            # two sweeps: not the fused cycle
    ({"mg_levels_pc_type": "sor"}, False),
    ({"pc_mg_cycle_type": "w"}, False),
])
def test_a_cycle_other_than_the_fused_one_is_left_to_pcmg(settings, fused):
    from mpi_vcycle import build
    flow, step = build((161, 81), (1, 1), dict(settings, mg_coarse_max_nodes="0"), True)
    try:
        assert (step.vcycle is not None) == fused
        assert step.ksp.getPC().getType() == ("python" if fused else "mg")
        assert step.pc_name() == "mg"
    finally:
        step.destroy()
        flow.destroy()


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("n", [1, 2, 3])
def test_the_single_precision_cycle_is_pcmgs_to_floats_rounding_and_cg_does_not_notice(
        vcycle_report, n):
    """CG stays double: a preconditioner within float's rounding of the double one reaches
    the same solution to the same tolerance, before and after the contrast change, and on
    the first system (15 iterations) in as many iterations. (On the 200-300 iterations of the
    changed systems CG through a map that is not the same linear one at every apply drifts
    from exact conjugacy: a few iterations more or fewer, printed.)"""
    found = [(name, result) for name, key, result in cases(vcycle_report(n))
             if key[1] == "all stencil levels fused"]
    assert len(found) == (2 if n == 1 else 4)             # both grids, both layouts
    for name, result in found:
        for stage in ("single initial", "single changed", "single band"):
            compared = result[stage]
            print(f"-n {n} {name}, {stage}: apply {compared['apply']:.1e}, iterations "
                  f"{compared['iterations']}, solutions differ by {compared['solution']:.1e}")
            assert SINGLE_APPLY[0] < compared["apply"] < SINGLE_APPLY[1], (name, stage)
            if stage == "single initial":
                single, reference = compared["iterations"]
                assert single == reference, (name, stage)
            assert compared["solution"] < SOLUTION_TOLERANCE, (name, stage)
