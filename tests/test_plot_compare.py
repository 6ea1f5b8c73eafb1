"""plot and compare on finished runs: a run's figures drawn again as its end drew them,
several runs on shared axes named by what differs in their scenes; compare's differences,
its tolerance and its exit codes (0 equal, 1 not, 2 bad input), also across rank counts."""

import matplotlib.image
import numpy as np
import pytest

from conftest import run_pdflow
from pdflow.analysis.histories import compare_histories
from pdflow.io import read_run
from pdflow.scene import load_scene
from pdflow.scene.differences import run_labels, scene_differences

TINY_DRY = ["--set", "time.dt=auto", "--set", "time.t_end=1e-4", "--set", "output.times=[1e-4]",
            "--set", "output.history_every=5"]


def tiny_dry_run(outdir, dx, ranks=None):
    result = run_pdflow(["run", "forerunning-dry", "-o", outdir, "--set", f"grid.dx={dx}",
                         *TINY_DRY], ranks=ranks)
    assert result.returncode == 0, result.stderr
    return outdir


@pytest.fixture(scope="module")
def dry_runs(tmp_path_factory):
    """Two short runs of the dry forerunning case, at dx = 0.01 and 0.02."""
    root = tmp_path_factory.mktemp("dry")
    return tiny_dry_run(root / "fine", 0.01), tiny_dry_run(root / "coarse", 0.02)


def test_compare_of_a_run_with_itself_exits_0(pdflow, dry_runs):
    fine, _ = dry_runs
    result = pdflow(["compare", fine, fine])
    assert result.returncode == 0, result.stdout + result.stderr
    assert "scenes: the same" in result.stdout
    assert "history: the same 7 times in both" in result.stdout
    assert "equal to rtol = 1e-10, atol = 0" in result.stdout
    assert "differs" not in result.stdout


def test_compare_of_two_grids_exits_1_naming_the_scene_path_and_the_columns(pdflow, dry_runs):
    fine, coarse = dry_runs
    result = pdflow(["compare", fine, coarse])
    assert result.returncode == 1, result.stdout + result.stderr
    assert "  grid.dx = 0.01 / 0.02" in result.stdout
    rows = {line.split()[0]: line.split()[1:] for line in result.stdout.splitlines()
            if line.startswith("  ") and len(line.split()) >= 3}
    a, b = read_run(fine).history, read_run(coarse).history
    # the coarse run interpolated onto the fine run's times, which lie in its span
    gap = np.abs(a["crack_length"] - np.interp(a["time"], b["time"], b["crack_length"]))
    assert float(rows["crack_length"][0]) == pytest.approx(gap.max(), rel=1e-3)
    assert gap.max() > 0.0
    scale = max(np.abs(a["broken_bonds"]).max(), np.abs(b["broken_bonds"]).max())
    broken = np.abs(a["broken_bonds"] - np.interp(a["time"], b["time"], b["broken_bonds"]))
    assert float(rows["broken_bonds"][1]) == pytest.approx(broken.max() / scale, rel=1e-3)
    for column in ("crack_length", "damage_front", "broken_bonds"):
        assert rows[column][-1] == "differs", column
    assert rows["tip_speed"][-1] != "differs"       # 0 in both: no growth yet at this dx
    not_equal = result.stdout.splitlines()[-1]
    assert not_equal.startswith("not equal to rtol = 1e-10, atol = 0: ")
    assert "crack_length" in not_equal and "tip_speed" not in not_equal


def test_a_tolerance_above_the_largest_difference_makes_them_equal(pdflow, dry_runs):
    fine, coarse = dry_runs
    assert pdflow(["compare", fine, coarse, "--rtol", "0.9"]).returncode == 0
    assert pdflow(["compare", fine, coarse, "--rtol", "0.01"]).returncode == 1


@pytest.mark.parametrize("make, message", [
    (lambda tmp: tmp / "missing", "no such run folder"),
    (lambda tmp: tmp, "not a pdflow run folder (no summary.json"),
])
def test_compare_of_a_folder_that_is_no_run_exits_2(pdflow, dry_runs, tmp_path, make, message):
    result = pdflow(["compare", dry_runs[0], make(tmp_path)])
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr.startswith("pdflow: error: ") and message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_compare_refuses_a_negative_tolerance(pdflow, dry_runs):
    result = pdflow(["compare", *dry_runs, "--atol", "-1"])
    assert result.returncode == 2 and "--atol = -1: must be a finite number >= 0" in result.stderr


def test_plot_of_one_run_draws_its_figures_again_pixel_for_pixel(pdflow, dry_runs, tmp_path):
    fine, _ = dry_runs
    result = pdflow(["plot", fine, "-o", tmp_path])
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == f"{tmp_path}: crack_length.png, damage_maps.png"
    for name in ("crack_length.png", "damage_maps.png"):
        again, first = matplotlib.image.imread(tmp_path / name), matplotlib.image.imread(fine / name)
        assert again.shape == first.shape and np.array_equal(again, first), name


def test_plot_of_two_grids_draws_one_crack_length_figure_with_both(pdflow, dry_runs, tmp_path):
    from pdflow.run_figures import overlay
    runs = [read_run(path) for path in dry_runs]
    figures = overlay(runs, tmp_path)
    assert list(figures) == ["crack_length.png", "crack_opening.png"]
    ax = figures["crack_length.png"].axes[0]
    assert ax.get_title() == "grid.dx = 0.01 / 0.02"
    lines = {line.get_gid(): line for line in ax.lines}
    for run, label in zip(runs, ("grid.dx = 0.01", "grid.dx = 0.02")):
        np.testing.assert_array_equal(lines[f"{label}:length"].get_ydata(),
                                      run.history["crack_length"])
        assert f"{label}:front" in lines
    assert (tmp_path / "crack_length.png").stat().st_size > 10000
    result = pdflow(["plot", *dry_runs, "-o", tmp_path / "cli"])
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "cli" / "crack_length.png").is_file()


@pytest.mark.mpi
def test_compare_of_one_and_two_ranks_exits_0(pdflow, tmp_path):
    one = tiny_dry_run(tmp_path / "n1", 0.01)
    two = tiny_dry_run(tmp_path / "n2", 0.01, ranks=2)
    result = pdflow(["compare", one, two])
    assert result.returncode == 0, result.stdout + result.stderr
    assert "2 ranks" in result.stdout and "scenes: the same" in result.stdout
    assert run_labels([read_run(one).scene] * 2, [{"mpi_size": 1}, {"mpi_size": 2}]) == \
        (["mpi_size = 1", "mpi_size = 2"], "mpi_size = 1 / 2")


# -- the numbers behind compare, on made-up histories --------------------------------------

def test_histories_at_the_same_times_are_compared_row_by_row():
    a = {"time": np.array([0.0, 1.0, 2.0]), "x": np.array([0.0, 2.0, 4.0])}
    b = {"time": np.array([0.0, 1.0, 2.0]), "x": np.array([0.0, 2.5, 4.0])}
    found = compare_histories(a, b, rtol=0.1)
    x = found.columns[1]
    assert found.same_times and (x.absolute, x.scale, x.relative) == (0.5, 4.0, 0.125)
    assert not x.equal and not found.equal and found.differing() == ["x"]
    assert compare_histories(a, b, rtol=0.125).equal           # |a - b| <= rtol x scale
    assert compare_histories(a, b, rtol=0.0, atol=0.5).equal


def test_other_times_are_read_off_by_interpolation_within_the_common_span():
    a = {"time": np.array([0.0, 0.5, 1.0, 3.0]), "x": np.array([0.0, 0.5, 1.0, 3.0])}
    b = {"time": np.array([0.0, 2.0]), "x": np.array([0.0, 4.0])}
    found = compare_histories(a, b, rtol=0.0)
    assert not found.same_times and list(found.times) == [0.0, 0.5, 1.0]
    time, x = found.columns
    assert x.absolute == 1.0 and x.scale == 2.0           # b = 2 t against a = t, at t <= 2
    assert time.absolute == 1.0 and not time.equal         # the spans end at 3 and 2


def test_nan_equals_only_nan_and_a_column_of_one_run_is_a_difference():
    nan = float("nan")
    a = {"time": np.array([0.0, 1.0]), "x": np.array([nan, 1.0]), "y": np.zeros(2)}
    b = {"time": np.array([0.0, 1.0]), "x": np.array([nan, 1.0]), "z": np.zeros(2)}
    found = compare_histories(a, b, rtol=0.0)
    assert found.columns[1].absolute == 0.0 and found.columns[1].equal
    assert (found.only_a, found.only_b, found.equal) == (["y"], ["z"], False)
    b["x"] = np.array([0.0, 1.0])
    assert compare_histories(a, b, rtol=1.0).columns[1].absolute == np.inf


def test_scene_differences_are_the_dotted_paths_of_set():
    a = load_scene("forerunning-dry")
    b = load_scene("forerunning-dry", ["grid.dx=0.005", "loads.0.value=2e7"])
    assert scene_differences(a, b) == [("grid.dx", 0.0025, 0.005),
                                       ("loads.0.value", 15e6, 2e7)]
    assert scene_differences(a, a) == []
    wet = load_scene("forerunning-saturated")
    paths = [path for path, _, _ in scene_differences(a, wet)]
    assert "flow" in paths and "output.fields" in paths        # a section, a list: one each
    assert not any(path.startswith("flow.") for path in paths)
    labels, title = run_labels([a, b])
    assert labels == ["grid.dx = 0.0025, loads.0.value = 1.5e+07",
                      "grid.dx = 0.005, loads.0.value = 2e+07"]
    assert title == "grid.dx = 0.0025 / 0.005, loads.0.value = 1.5e+07 / 2e+07"
    energy = load_scene("forerunning-dry", ["output.energy=true"])
    assert run_labels([a, energy])[1] == "output.energy = false / true"
