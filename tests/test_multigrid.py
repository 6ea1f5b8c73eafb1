"""The flow multigrid (-flow_pc_type mg): hierarchy, interpolation and solver under MPI.

The hierarchy is built by pdflow (pdflow/flow/multigrid.py), not by DMDA coarsening, so that
grids of any size coarsen; its interpolation must be exact for bilinear fields on every
level, on every layout, the stencils of its coarse levels must apply their Galerkin
operators as the AIJ products do, and the preconditioner's CG iteration count must not
depend on the number of ranks (the reason to offer it: block Jacobi's count grows with the
blocks).
"""

import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

from conftest import mpi_env, mpi_script_reports, read_history, read_summary

SCRIPT = pathlib.Path(__file__).with_name("mpi_multigrid.py")
FLOW_SCRIPT = pathlib.Path(__file__).with_name("mpi_flow_diffusion.py")
# every other node kept, plus the last where n - 1 is odd; an axis stops below 8 nodes
EXPECTED_LEVELS = {"37x23": [[10, 12], [19, 12], [37, 23]],
                   "36x24": [[10, 13], [19, 13], [36, 24]],
                   "column 3x70": [[3, 10], [3, 19], [3, 36], [3, 70]],
                   "17x17": [[9, 9], [17, 17]]}
#: the coarse levels above the coarsest, where the script's multigrid puts a stencil
STENCIL_LEVELS = {case: len(levels) - 2 for case, levels in EXPECTED_LEVELS.items()}
#: agreement asked of a coarse level's stencil product with its AIJ product (relative to
#: the largest value): the same weights summed in another order
STENCIL_TOLERANCE = 1e-14


def stencils_match(error):
    return error < STENCIL_TOLERANCE


@pytest.fixture(scope="module")
def multigrid_report(tmp_path_factory):
    """The report of tests/mpi_multigrid.py on n ranks, each run once."""
    run = mpi_script_reports(tmp_path_factory, SCRIPT, timeout=120)

    def report(n):
        found = run(n)
        assert len(found["results"]) == len(EXPECTED_LEVELS) * (1 if n == 1 else 2)
        return found
    return report


def coarse_stencil_cases(report):
    """(case, its coarse-stencil result) of the cases the stencils are checked on: all but
    the 3-node-wide column split across its width (a rank would own one node)."""
    if not report["compiled"]:
        pytest.skip("the compiled Q1 kernel is not built: the multigrid has no stencils")
    cases = []
    for case, result in report["results"].items():
        stencils = result["coarse_stencils"]
        assert stencils is not None or case.startswith("column 3x70 ranks (")
        if stencils is not None:
            cases.append((case, stencils))
    assert len(cases) >= len(EXPECTED_LEVELS)
    return cases


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("n", [1, 2, 3])
def test_interpolation_is_exact_for_bilinear_fields_on_every_layout(multigrid_report, n):
    for case, result in multigrid_report(n)["results"].items():
        print(f"-n {n} {case}: levels {result['levels']}, interpolation error "
              f"{result['max_error']:.1e}")
        assert result["levels"] == EXPECTED_LEVELS[case.split(" ranks")[0]]
        assert result["max_error"] < 1e-14


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("n", [1, 2, 3])
def test_coarse_level_stencils_apply_the_galerkin_operators(multigrid_report, n):
    for case, stencils in coarse_stencil_cases(multigrid_report(n)):
        print(f"-n {n} {case}: {stencils['levels']} coarse levels with a stencil, "
              f"error {stencils['error']:.1e}")
        assert stencils["levels"] == STENCIL_LEVELS[case.split(" ranks")[0]]
        if stencils["levels"]:
            assert stencils_match(stencils["error"]), (case, stencils["error"])


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("n", [1, 2, 3])
def test_the_coarse_stencil_check_detects_a_wrong_weight(multigrid_report, n):
    # one diagonal weight of the last rank changed by 1e-9 of itself (mpi_multigrid.py)
    checked = 0
    for case, stencils in coarse_stencil_cases(multigrid_report(n)):
        if not stencils["levels"]:
            continue
        print(f"-n {n} {case}: error {stencils['perturbed_error']:.1e} with a wrong weight")
        assert not stencils_match(stencils["perturbed_error"]), case
        checked += 1
    assert checked >= 3


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("n", [1, 2, 3])
def test_an_incremental_update_gives_the_rebuilt_system(multigrid_report, n):
    """After six random changes of a fifth of the elements (the mirror side's and the
    prescribed side's among them), the system, every coarse operator and every stencil that
    the changes were added to equal a rebuild from the coefficients to rounding."""
    if not multigrid_report(n)["compiled"]:
        pytest.skip("the compiled Q1 kernel is not built: the multigrid has no stencils")
    checked = 0
    for case, result in multigrid_report(n)["results"].items():
        errors = result["incremental"]
        if errors is None:
            assert case.startswith("column 3x70 ranks (")
            continue
        print(f"-n {n} {case}: A {errors['a']:.1e}, coarse {errors['coarse']:.1e}, "
              f"stencils {errors['stencils']:.1e}")
        assert errors["a"] < 1e-13 and errors["coarse"] < 1e-13, case
        assert errors["stencils"] < 1e-13, case
        checked += 1
    assert checked == (4 if n == 1 else 7)


# Two preconditioners stop at different iterates: compared at a tolerance below the
# difference asserted, each within ~1e-12 of the exact solution of its steps.
TIGHT = ("-flow_ksp_rtol", "1e-13")


def run_flow(tmp_path, n, *options):
    out = tmp_path / f"flow-n{n}.npz"
    command = ["mpirun", "--oversubscribe", "-n", str(n), sys.executable, str(FLOW_SCRIPT),
               str(out), *options]
    done = subprocess.run(command, env=mpi_env(), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]
    print(done.stdout.strip())
    iterations = dict(re.findall(r"(coupled_[xy]) ranks \([0-9, ]+\): (\d+) iterations",
                                 done.stdout))
    strip = re.search(r"KSP (\w+)/(\w+) .*?, (\d+) iterations over", done.stdout)
    return done.stdout, iterations, strip


@pytest.mark.slow
@pytest.mark.mpi
def test_multigrid_iterations_do_not_depend_on_the_ranks_and_the_answer_is_the_same(tmp_path):
    reference = np.load(_reference(tmp_path))
    counts = {}
    for n in (1, 2, 3):
        _, iterations, strip = run_flow(tmp_path, n, "-flow_pc_type", "mg", *TIGHT)
        assert strip.group(2) == "mg"
        counts[n] = (iterations["coupled_x"], iterations["coupled_y"], strip.group(3))
        run = np.load(tmp_path / f"flow-n{n}.npz")
        for field in reference.files:
            difference = np.abs(run[field] - reference[field]).max() / \
                np.abs(reference[field]).max()
            print(f"-n {n} mg {field}: max relative difference to -n 1 bjacobi {difference:.2e}")
            assert difference < 1e-9
    print("iterations (coupled_x, coupled_y, strip) by ranks:", counts)
    assert counts[1] == counts[2] == counts[3]


def _reference(tmp_path):
    """The -n 1 default-solver pressures."""
    path = tmp_path / "reference"
    path.mkdir()
    run_flow(path, 1, *TIGHT)
    return path / "flow-n1.npz"


@pytest.mark.slow
@pytest.mark.mpi
def test_consolidation_with_multigrid_on_1_2_and_3_ranks(pdflow, tmp_path):
    # the column coarsens along its length only, to the first level of at most
    # COARSE_MAX_NODES = 2000 nodes (12 x 400 -> 12 x 201 -> 12 x 101)
    args = ["--set", "time.t_end=0.004", "--set", "output.times=[0.004]"]
    result = pdflow(["run", "consolidation", "-o", tmp_path / "default", *args], ranks=1)
    assert result.returncode == 0, result.stderr
    reference = read_history(tmp_path / "default")
    totals = {}
    for ranks in (1, 2, 3):
        out = tmp_path / f"mg-n{ranks}"
        result = pdflow(["run", "consolidation", "-o", out, *args, "-flow_pc_type", "mg"],
                        ranks=ranks)
        assert result.returncode == 0, result.stderr
        solver = read_summary(out)["flow_solver"]
        assert solver["pc_type"] == "mg"
        assert solver["sub_pc"] == "3 levels (1 fused), 12x400 > 12x201 > 12x101"
        totals[ranks] = solver["iterations_total"]
        curves = read_history(out)
        for key in ("u_top", "p_bottom"):
            scale = np.abs(reference[key]).max()
            difference = np.abs(curves[key] - reference[key]).max() / scale
            print(f"-n {ranks} mg {key}: max difference to -n 1 bjacobi {difference:.1e}")
            assert scale > 0.0 and difference < 1e-8, key
    print("CG iterations over the run by ranks:", totals)
    assert totals[1] == totals[2] == totals[3]


FRACTURED = ["forerunning-saturated", "--set", "grid.dx=0.01", "--set", "time.dt=auto",
             "--set", "time.t_end=1e-4", "--set", "output.times=[1e-4]",
             "--set", "output.damage_map_times=[]", "--set", "output.pressure_map_times=[]",
             *TIGHT]


@pytest.mark.slow
@pytest.mark.mpi
def test_fractured_flow_under_multigrid_and_without_the_stencil(pdflow, tmp_path):
    # Damage changes the flow coefficients every 10 steps: the stencil weights and the
    # multigrid's coarse operators are read again from each rebuilt matrix. Same bonds
    # broken, same fields under the scene's multigrid as under block Jacobi; multigrid's
    # iterations rank-independent.
    from pdflow.io.fields import read_field
    runs = {"bjacobi -n 1": (1, ["-flow_pc_type", "bjacobi"]), "mg -n 1": (1, []),
            "mg -n 3": (3, []), "assembled -n 2": (2, ["-flow_stencil_operator", "false"])}
    results = {}
    for name, (ranks, options) in runs.items():
        out = tmp_path / name.replace(" ", "_")
        result = pdflow(["run", *FRACTURED, "-o", out, *options], ranks=ranks)
        assert result.returncode == 0, result.stderr
        results[name] = (out, read_summary(out)["flow_solver"], read_history(out))
    reference_out, solver, reference = results["bjacobi -n 1"]
    assert solver["operator"] == "stencil" and solver["pc_type"] == "bjacobi"
    assert reference["broken_bonds"][-1] > 0                 # the crack grew
    for name, (out, solver, history) in results.items():
        assert np.array_equal(history["broken_bonds"], reference["broken_bonds"]), name
        for field in ("displacement", "pressure"):
            expected = read_field(reference_out / "fields.h5", field, 0)
            difference = np.abs(read_field(out / "fields.h5", field, 0) - expected).max() / \
                np.abs(expected).max()
            print(f"{name}: {solver['pc_type']}/{solver['operator']}, "
                  f"{solver['iterations_mean']:.2f} CG its a step; {field} differs by "
                  f"{difference:.1e}")
            assert difference < 1e-9, (name, field)
    assert results["assembled -n 2"][1]["operator"] == "assembled"
    assert results["mg -n 1"][1]["pc_type"] == "mg"                    # the scene's choice
    assert results["mg -n 1"][1]["iterations_total"] == results["mg -n 3"][1]["iterations_total"]


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("options", [["-flow_stencil_operator", "false"],
                                     ["-flow_stencil_operator", "false", "-flow_pc_type", "mg"]])
def test_unfractured_flow_without_the_stencil_keeps_its_matrices(pdflow, tmp_path, options):
    # without the stencil nothing but S may be released: the same answer from AIJ products
    args = ["--set", "time.t_end=0.004", "--set", "output.times=[0.004]"]
    result = pdflow(["run", "consolidation", "-o", tmp_path / "default", *args], ranks=2)
    assert result.returncode == 0, result.stderr
    result = pdflow(["run", "consolidation", "-o", tmp_path / "aij", *args, *options], ranks=2)
    assert result.returncode == 0, result.stderr
    assert read_summary(tmp_path / "default")["flow_solver"]["operator"] == "stencil"
    assert read_summary(tmp_path / "aij")["flow_solver"]["operator"] == "assembled"
    reference, curves = read_history(tmp_path / "default"), read_history(tmp_path / "aij")
    for key in ("u_top", "p_bottom"):
        scale = np.abs(reference[key]).max()
        difference = np.abs(curves[key] - reference[key]).max() / scale
        print(f"{' '.join(options)}: {key} differs from the stencil run by {difference:.1e}")
        assert scale > 0.0 and difference < 1e-8, key


@pytest.mark.slow
@pytest.mark.mpi
def test_the_scene_chooses_the_preconditioner_and_the_command_line_wins(pdflow, tmp_path):
    args = ["consolidation", "--set", "time.t_end=0.0005", "--set", "output.times=[]"]
    chosen = {}
    for name, extra in (("default", []), ("scene", ["--set", "flow.preconditioner=mg"]),
                        ("command line", ["--set", "flow.preconditioner=mg",
                                          "-flow_pc_type", "bjacobi"])):
        out = tmp_path / name.replace(" ", "_")
        result = pdflow(["run", *args, *extra, "-o", out], ranks=2)
        assert result.returncode == 0, result.stderr
        chosen[name] = read_summary(out)["flow_solver"]["pc_type"]
    assert chosen == {"default": "bjacobi", "scene": "mg", "command line": "bjacobi"}


@pytest.mark.parametrize("sizes, limit, expected", [
    ((800, 160), 2000, ["51x11", "101x21", "201x41", "401x81", "800x160"]),
    ((800, 160), 0, ["8x11", "14x11", "26x11", "51x11", "101x21", "201x41", "401x81",
                     "800x160"]),
    ((12, 400), 2000, ["12x101", "12x201", "12x400"]),
    ((37, 23), 2000, ["19x12", "37x23"]),        # a level below the finest, always
])
def test_the_hierarchy_stops_at_the_first_level_of_at_most_the_coarse_bound(sizes, limit,
                                                                            expected):
    from petsc4py import PETSc
    from pdflow.flow.multigrid import hierarchy
    da = PETSc.DMDA().create(dim=2, sizes=sizes, dof=1, stencil_width=1, stencil_type="box",
                             comm=PETSc.COMM_SELF)
    levels, interpolations, _, _ = hierarchy(da, limit)
    assert ["x".join(map(str, level.getSizes())) for level in levels] == expected
    for obj in levels + interpolations:
        obj.destroy()
