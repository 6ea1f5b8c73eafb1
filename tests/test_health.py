"""Health checks (the reliability issue): a run either goes on with finite fields and bounded
energy or stops with exit 3 and a diagnosis (step, time, field, node), never silent garbage.

- NaN (or a value far beyond the scene-relative limit) in the pore pressure of a coupled run
  exits 3 naming the pressure, the step and the time.
- A time step above the stable bound (forced past pdflow's refusal by patching
  ``pdflow.build.time_step`` in the child process) is caught by the growth detector, well
  before |v| reaches its limit.
- The detector stays silent on stable loaded runs, and on synthetic growth that is not
  exponential (power laws from an onset, the rise of a beat) or does not flip sign.
- ``results.energy`` says what it measures: the drift of a free run, the balance
  E - E(0) - W_ext of a loaded dry run, null with a reason for a coupled one.
"""

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from mpi4py import MPI

from conftest import ROOT, mpi_env
from pdflow.health import GrowthDetector

# python -c DRIVER PATCH run ...: pdflow's command line with one patch applied after
# petsc4py.init: dt=F (dt = F x dt_crit, past the refusal), nan-pressure=K or
# big-pressure=K (the pressure's middle node spoiled after the K-th flow solve).
DRIVER = r"""
import sys
from pdflow import cli
patch, args = sys.argv[1], sys.argv[2:]
initialise = cli.init_petsc
def init(tokens):
    initialise(tokens)
    kind, _, value = patch.partition("=")
    if kind == "dt":
        from pdflow import build
        build.time_step = lambda requested, bound, poro: float(value) * bound.dt_critical
    else:
        from pdflow.flow.problem import FlowProblem
        at, calls, step = int(value), [0], FlowProblem.step
        def spoiled(self, *a):
            result = step(self, *a)
            calls[0] += 1
            if calls[0] == at:
                p = self.pressure()
                p.flat[p.size // 2] = float("nan") if kind == "nan-pressure" else 1e30
            return result
        FlowProblem.step = spoiled
cli.init_petsc = init
sys.argv = ["pdflow"] + args
cli.guarded_main()
"""

DIAGNOSIS = re.compile(r"numerical instability at step (\d+), t = (\S+) s: (\w+) is (.+?) at "
                       r"node \(i=(\d+), j=(\d+)\), x = (\S+) m, y = (\S+) m")

# the consolidation column two cells wide (symmetry sides: exactly 1D), no field output
COLUMN = ["--set", "domain.width=0.015", "--set", "probes.0.at=[0.0075,3.0]",
          "--set", "probes.1.at=[0.0075,0.0]", "--set", "output.times=[]"]
NO_FIELDS = ["--set", "output.times=[]"]


def run_patched(patch, scene, outdir, extra=(), ranks=None):
    command = [sys.executable, "-c", DRIVER, patch, "run", str(scene), "-o", str(outdir),
               *extra]
    if ranks is not None:
        command = ["mpirun", "--oversubscribe", "-n", str(ranks), *command]
    return subprocess.run(command, capture_output=True, text=True, timeout=300,
                          env=mpi_env(), cwd=ROOT)


def summary_of(outdir):
    return json.loads((outdir / "summary.json").read_text())


def diagnosis(result):
    """The one pdflow error line and its parts; no traceback."""
    assert "Traceback" not in result.stderr, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.startswith("pdflow: error:")]
    assert len(lines) == 1, result.stderr
    found = DIAGNOSIS.search(lines[0])
    assert found, lines[0]
    step, t, field, what = found.groups()[:4]
    return lines[0], int(step), float(t), field, what


# -- NaN / Inf and limits of the pressure --------------------------------------------------

@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("ranks", [None, 2])
def test_nan_in_the_pressure_exits_3_naming_pressure_step_and_time(tmp_path, ranks):
    result = run_patched("nan-pressure=37", "consolidation", tmp_path,
                         COLUMN + ["--set", "time.t_end=1e-3"], ranks)
    assert result.returncode == 3, result.stderr
    line, step, t, field, what = diagnosis(result)
    # caught at the step it appears (the per-step sums), not at the next check_every step
    assert (step, field, what) == (37, "pressure", "not finite")
    assert t == pytest.approx(37 * 5e-6, rel=1e-6)
    assert "also bad: velocity, displacement" in line     # what the NaN spoiled next
    assert summary_of(tmp_path)["status"] == "unstable"


@pytest.mark.slow
@pytest.mark.mpi
def test_pressure_beyond_its_scene_relative_limit_exits_3(tmp_path):
    result = run_patched("big-pressure=37", "consolidation", tmp_path,
                         COLUMN + ["--set", "time.t_end=1e-3"])
    assert result.returncode == 3, result.stderr
    line, step, t, field, what = diagnosis(result)
    # finite: found by the node-by-node check, every output.check_every = 100 steps
    assert (step, field) == (100, "pressure") and "beyond the limit 3.300e+12" in what
    limits = summary_of(tmp_path)["health"]["limits"]
    assert limits["pressure"] == pytest.approx(1e3 * 3.3e9)    # 1e3 x K_w, the stiffest here


# -- the growth detector ---------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("scene, factor, extra, ranks", [
    ("elastic-wave", 1.01, NO_FIELDS + ["--set", "time.t_end=2e-4"], None),
    ("elastic-wave", 1.01, NO_FIELDS + ["--set", "time.t_end=2e-4"], 2),
    ("elastic-wave", 1.1, NO_FIELDS + ["--set", "time.t_end=5e-5"], None),
    # the saturated column grows slowly (x1.08 a step in g): its bound is conservative
    ("consolidation", 1.1, COLUMN + ["--set", "time.t_end=8e-3"], None),
])
def test_dt_above_the_bound_is_caught_by_the_growth_detector(tmp_path, scene, factor, extra,
                                                             ranks):
    result = run_patched(f"dt={factor}", scene, tmp_path, extra, ranks)
    assert result.returncode == 3, result.stderr + result.stdout[-2000:]
    line, step, t, field, what = diagnosis(result)
    assert field == "velocity" and "growth detector" in what
    vmax, limit = map(float, re.search(r"max \|v\| = (\S+) m/s \(limit (\S+) m/s\)",
                                       line).groups())
    assert vmax < 0.05 * limit          # long before |v| reaches the P-wave speed
    summary = summary_of(tmp_path)
    assert summary["status"] == "unstable" and summary["steps"] == step
    assert summary["stable_step"]["dt_over_dt_critical"] == pytest.approx(factor)


# stable loaded runs, with energies: the detector must stay silent on them
STABLE = {"wave-at-the-bound": ("elastic-wave", 1.0, NO_FIELDS + ["--set", "time.t_end=1.5e-4"]),
          "column-0.99": ("consolidation", 0.99, COLUMN + ["--set", "time.t_end=3e-3"])}


@pytest.fixture(scope="module")
def stable_run(request, tmp_path_factory):
    scene, factor, extra = STABLE[request.param]
    outdir = tmp_path_factory.mktemp(request.param)
    result = run_patched(f"dt={factor}", scene, outdir,
                         extra + ["--set", "output.energy=true"])
    assert result.returncode == 0, result.stderr
    return result, summary_of(outdir)


@pytest.mark.slow
@pytest.mark.parametrize("stable_run", list(STABLE), indirect=True)
def test_the_growth_detector_stays_silent_on_stable_loaded_runs(stable_run):
    result, summary = stable_run
    assert summary["stable_step"]["dt_over_dt_critical"] >= 0.99
    assert summary["health"]["growth_detector"]["longest_run_of_growing_steps"] == 0


def alternating(g):
    """c_n = -sqrt(g_n g_{n-1}): every step flips the sign."""
    return [(n, x, -math.sqrt(x * g[n - 1]) if n else 0.0) for n, x in enumerate(g)]


def fires(detector, series):
    return [n for n, g, c in series if detector.update(n, g, c)]


@pytest.mark.parametrize("rate", [1.03, 1.08])
def test_growth_detector_fires_on_exponential_growth_that_flips_sign(rate):
    """A mode growing from 1e-12 of the motion: caught as it comes to dominate g."""
    detector = GrowthDetector()
    steps = fires(detector, alternating([1.0 + 1e-12 * rate ** n for n in range(2000)]))
    dominates = math.log(1e12) / math.log(rate)     # the mode's share of g reaches 1/2
    assert steps and dominates - 30 < steps[0] < dominates + 15
    assert "growing exponentially" in detector.describe()


def test_growth_detector_calls_a_fast_blow_up_after_half_its_window():
    detector = GrowthDetector()
    first = next(n for n, g, c in alternating([1e-30 * 6.0 ** n for n in range(60)])
                 if detector.update(n, g, c))
    assert first <= 10 and detector.span == detector.window // 2


@pytest.mark.parametrize("name, g", [
    ("t^4 from the start", [float(n) ** 4 for n in range(1, 3000)]),
    ("t^2 from a load at step 500", [1e-3] * 500 + [1e-3 + (n / 10.0) ** 2
                                                    for n in range(1, 2000)]),
    ("rise of a beat", [math.sin(0.003 * n) ** 2 + 1e-14 for n in range(1, 1000)]),
])
def test_growth_detector_ignores_growth_that_is_not_exponential(name, g):
    onsets = [500] if "load" in name else []
    detector = GrowthDetector(onsets=onsets)
    assert not fires(detector, alternating(g)), name


class ModeModel:
    """A model whose velocity is a mode that flips sign and grows 8 % a step from small."""

    def __init__(self):
        self.step = 0
        self.v = np.zeros((3, 4, 2))

    def advance(self):
        self.step += 1
        self.v[...] = 1.0 + 1e-6 * (-1.08) ** self.step

    def health_fields(self):
        return {"velocity": self.v}


class OneRankGrid:
    xs = ys = 0
    dx = 1.0


def watch(health, model, steps):
    """Step ``model`` under ``health`` as the stepper does; the step at which it stops."""
    from pdflow import parallel
    from pdflow.errors import InstabilityError
    for _ in range(steps):
        model.advance()
        try:
            health.after_step(model.step, 0.0, parallel.total(MPI.COMM_WORLD,
                                                             health.step_sums(model)), model)
        except InstabilityError:
            return model.step
    return None


def test_a_restart_continues_the_growth_detectors_window():
    """Stopped and resumed from its state in the middle of a growing run, the detector fires
    at the step the uninterrupted one does (a restart used to start its window again)."""
    from pdflow.health import HealthCheck

    def fresh():
        return HealthCheck(MPI.COMM_WORLD, OneRankGrid(), {}, GrowthDetector())
    model = ModeModel()
    uninterrupted = fresh()
    uninterrupted.begin(model)
    stop = watch(uninterrupted, model, 400)
    assert stop is not None and stop > 20

    model = ModeModel()
    first = fresh()
    first.begin(model)
    assert watch(first, model, stop - 8) is None
    assert len(first.growth.rates) >= 4          # stopped inside a run of growing steps
    arrays, scalars = first.state(model)
    resumed = fresh()
    resumed.resume(model, {name: a.copy() for name, a in arrays.items()},
                   json.loads(json.dumps(scalars)))
    assert watch(resumed, model, 400) == stop
    assert resumed.growth.longest == uninterrupted.growth.longest


def test_growth_detector_ignores_growth_without_sign_flips():
    detector = GrowthDetector()
    series = [(n, 1.1 ** n, 1.1 ** (n - 0.5)) for n in range(300)]    # c > 0: smooth in time
    assert not fires(detector, series)


# -- what results.energy measures ------------------------------------------------------------

@pytest.mark.parametrize("stable_run", ["wave-at-the-bound"], indirect=True)
def test_energy_balance_of_a_loaded_dry_run(stable_run):
    result, summary = stable_run
    energy = summary["results"]["energy"]
    assert energy["measure"] == "balance" and energy["max_relative_drift"] is None
    assert energy["external_work_final"] == pytest.approx(energy["final"] - energy["initial"],
                                                          rel=1e-6)
    assert energy["max_relative_imbalance"] < 1e-6     # E - E(0) = W_ext for constant loads
    assert "energy balance" in result.stdout


@pytest.mark.slow
def test_energy_of_a_free_run_is_its_drift(pdflow, tmp_path):
    result = pdflow(["run", ROOT / "tests" / "scenes" / "strip-small.yaml", "-o", tmp_path,
                     "--set", "output.energy=true", "--set", "loads=[]",
                     "--set", "boundaries.left=free"])
    assert result.returncode == 0, result.stderr
    energy = summary_of(tmp_path)["results"]["energy"]
    assert energy["measure"] == "drift" and energy["max_relative_drift"] < 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("stable_run", ["column-0.99"], indirect=True)
def test_energy_of_a_coupled_loaded_run_balances(stable_run):
    """The consolidation column under its load: the solid's balance (loads' and pressure's
    work = mechanical energy, no damping, no breaking) holds to 1e-4 of the work (measured
    5e-6 here, 7e-5 at 0.9 of the bound: the half step at the ends), the fluid's
    (stored + coupling + viscous = 0 sources) to the solver's tolerance, and the two meet up
    to the staggering's mismatch (about 0.1 %); the loads' work summed step by step is the
    closed form sum V b . u to the half step at the ends."""
    result, summary = stable_run
    energy = summary["results"]["energy"]
    assert energy["measure"] == "coupled" and energy["max_relative_drift"] is None
    c = energy["coupled"]
    work = c["final"]["load_work"]
    assert work == pytest.approx(energy["external_work_final"], rel=2e-3)
    assert abs(c["breaking_energy"]) < 1e-4 * work
    assert abs(c["fluid_residual_over_work"]) < 1e-9
    assert 0.0 < c["final"]["viscous_dissipation"] < work
    assert abs(c["coupling_mismatch_over_work"]) < 2e-3
    assert abs(c["residual_over_work"]) < 2e-3
    assert "energy: residual / work" in result.stdout


SLIVER = """name: sliver
description: a free strip one point row thick, m_r = 1.5
domain: {width: 0.02, height: 0.001}
grid: {dx: 0.001, m_r: 1.5}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
boundaries: {left: free, right: free, bottom: free, top: free}
initial:
  velocity: {amplitude: [0.1, 0.0], center: [0.01, 0.0005], width: 0.005}
time: {dt: auto, t_end: 1.0e-6}
probes:
  - {name: ux, field: u_x, at: [0.01, 0.0005]}
"""


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("ranks", [None, 2])
def test_points_with_few_bonds_get_a_warning(pdflow, tmp_path, ranks):
    # One row of points at m_r = 1.5: a point keeps its two horizontal bonds of a family of
    # eight, a quarter of its weighted volume (moment-fitted quadrature), the two end points
    # one bond, an eighth: they are below the warning's fifth, the others not.
    scene = tmp_path / "sliver.yaml"
    scene.write_text(SLIVER)
    result = pdflow(["run", scene, "-o", tmp_path / "out"], ranks=ranks)
    assert result.returncode == 0, result.stderr
    assert result.stdout.count("warning: 2 point(s) have less than 20% of a full family") == 1
    coverage = json.loads((tmp_path / "out" / "summary.json").read_text())["family_coverage"]
    print(coverage)
    assert coverage["count"] == 2
    assert coverage["min_fraction"] == pytest.approx(0.125, rel=1e-12)
    assert coverage["at"][0] in (0.0005, 0.0195)


@pytest.mark.slow
def test_a_corner_of_free_sides_gets_no_warning(pdflow, tmp_path):
    result = pdflow(["run", "elastic-wave", "-o", tmp_path / "out", "--set", "time.t_end=1e-6",
                     "--set", "output.times=[]"])
    assert result.returncode == 0, result.stderr
    assert "warning" not in result.stdout
    coverage = json.loads((tmp_path / "out" / "summary.json").read_text())["family_coverage"]
    assert coverage["count"] == 0 and 0.2 < coverage["min_fraction"] < 1.0
