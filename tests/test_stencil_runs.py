"""The stencil loops over regular runs give the general loop's results to the bit.

tests/mpi_stencil_runs.py builds a homogeneous flow system with a crack twice under the
fused multigrid, with and without ``-flow_stencil_regular_runs``, and compares every level's
stencil product, the preconditioner's apply and a CG solve, before and after the crack grows
by the incremental update (which must find the runs of the rows it changed again); and the
ring exchange fills a patch as the DMDA's scatter does on every layout of the ranks (4 ranks:
2 x 2, where a ring's corners come from the diagonal neighbour).
"""

import pathlib

import pytest

from conftest import mpi_script_reports

SCRIPT = pathlib.Path(__file__).with_name("mpi_stencil_runs.py")
STATES = ("initial", "grown")
#: the finest level's regular share: all but the sides' nodes and the crack's two rows
#: (121 x 61 nodes, a crack a third / two thirds of the width long)
SHARE = {"initial": 0.9324, "grown": 0.9216}


@pytest.fixture(scope="module")
def runs_report(tmp_path_factory):
    run = mpi_script_reports(tmp_path_factory, SCRIPT)

    def report(n):
        found = run(n)
        if not found["compiled"]:
            pytest.skip("the compiled stencil loops are not built")
        assert len(found["results"]) == len(STATES) * (1 if n == 1 else 2)
        return found
    return report


@pytest.mark.mpi
@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_the_ring_exchange_fills_the_patch_as_the_dmda_does(runs_report, n):
    ring = runs_report(n)["ring"]
    assert len(ring) == {1: 1, 2: 2, 3: 2, 4: 3}[n]
    assert all(difference == 0.0 for difference in ring.values()), ring


@pytest.mark.mpi
@pytest.mark.parametrize("n", [1, 2, 3])
def test_regular_runs_give_the_general_loops_bits(runs_report, n):
    for name, result in runs_report(n)["results"].items():
        state = name.rsplit(", ", 1)[1]
        with_runs, without = result["share"]
        assert with_runs == pytest.approx(SHARE[state], abs=1e-4), name
        assert without == 0.0, name
        assert result["fused_levels"] == 3, name
        for kind in ("product", "apply", "solution"):
            assert result[kind] == 0.0, (name, kind)
        a, b = result["iterations"]
        assert a == b and a > 1, name
        # the runs are what the product reads: their diagonal perturbed shows
        assert result["perturbed"] > 0.0, name
