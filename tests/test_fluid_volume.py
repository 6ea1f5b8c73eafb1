"""Fluid-driven fracture you can check: load histories, the crack-face load, the fracture
permeability laws in the flow solver, the fluid volume balance of both volume couplings,
and the injection case at its nominal rate on 1, 2 and 3 ranks."""

import numpy as np
import pytest
from mpi4py import MPI

import mpi_flow_diffusion as problems
from conftest import read_history, read_summary, run_pdflow
from pdflow.build import build_solid
from pdflow.flow import domains
from pdflow.flow.assembly import FlowMatrices, side_nodes
from pdflow.flow.theta import ThetaStep
from pdflow.loads import Loads, mean_ramp_factor, ramp_factor
from pdflow.scene import load_scene

# case 3 coarsened: dx = 5 mm, dt auto, to 0.1 ms, no field output
INJECTION = ["forerunning-injection", "--set", "grid.dx=0.005", "--set", "time.dt=auto",
             "--set", "output.times=[]", "--set", "output.damage_map_times=[]",
             "--set", "output.pressure_map_times=[]"]


# -- load histories --------------------------------------------------------------------------

def test_ramp_factor_rises_linearly_then_holds():
    assert [ramp_factor(t, 1.0, 2.0) for t in (0.5, 1.0, 2.0, 3.0, 9.0)] == \
        [0.0, 0.0, 0.5, 1.0, 1.0]
    assert [ramp_factor(t, 1.0, 0.0) for t in (0.999, 1.0)] == [0.0, 1.0]


@pytest.mark.parametrize("t0, t1", [(0.0, 0.5), (0.5, 1.5), (1.2, 2.0), (2.5, 3.5), (4.0, 5.0)])
def test_mean_ramp_factor_is_the_integral_of_the_history(t0, t1):
    t = np.linspace(t0, t1, 200001)
    numeric = np.trapz([ramp_factor(s, 1.0, 2.0) for s in t], t) / (t1 - t0)
    assert mean_ramp_factor(t0, t1, 1.0, 2.0) == pytest.approx(numeric, abs=1e-9)


def test_a_ramped_load_is_the_scaled_step_load():
    scene = load_scene("elastic-wave", ["grid.dx=0.01", "loads.0.ramp=1e-4",
                                        "loads.0.start=2e-5"])
    grid, family, _ = build_solid(scene, MPI.COMM_WORLD)
    loads = Loads(grid, family, scene["loads"])
    full = loads.body_force(1.0).copy()
    assert np.abs(full).max() > 0.0
    for t, factor in ((1e-5, 0.0), (7e-5, 0.5), (1.2e-4, 1.0)):
        np.testing.assert_allclose(loads.body_force(t), factor * full, rtol=1e-14, atol=0)


# -- the crack-face load ------------------------------------------------------------------------

def test_crack_face_pressure_pushes_each_face_away_with_the_pressure_times_its_length():
    scene = load_scene("forerunning-dry", ["grid.dx=0.005", "time.dt=auto"])
    grid, family, _ = build_solid(scene, MPI.COMM_WORLD)
    load = scene["loads"][0]
    b = Loads(grid, family, scene["loads"]).body_force(0.0)
    _, y = grid.owned_coordinates()
    V = grid.dx * grid.dx
    above = float(b[..., 1][y > load["y"]].sum()) * V
    below = float(b[..., 1][y < load["y"]].sum()) * V
    # the loaded columns: points with x in [from, to] (5 of them at dx = 5 mm over 25 mm)
    length = 5 * grid.dx
    assert above == pytest.approx(load["value"] * length, rel=1e-12)
    assert below == pytest.approx(-load["value"] * length, rel=1e-12)
    assert np.all(b[..., 0] == 0.0)


# -- fracture permeability in the flow solver ----------------------------------------------

@pytest.mark.parametrize("law", ["cubic", "transmissivity"])
def test_steady_flow_through_an_open_slot_follows_its_law(law):
    """A slot of aperture a, one element high, between impermeable rock, under a pressure
    drop dp over L: the flow rate is the parallel-plate a^3/(12 mu) dp/L with the
    transmissivity law, and dx/a times more with the cubic law on a dx-high element."""
    nx, ny, dx, mu, a, dp = 41, 4, 0.0025, 1e-3, 1e-4, 1e5
    da_p, da_u = problems.create_dmdas(nx, ny)
    mobility = np.full((ny - 1, nx - 1), 1e-25 / mu)
    mobility[1, :] = domains.fracture_permeability(a, law, dx) / mu    # straddling elements
    flow = FlowMatrices(da_p, da_u, dx, 1e-12, local_elements(flow_ranges(da_p), mobility),
                        1.0)
    left, right = side_nodes(da_p, "left"), side_nodes(da_p, "right")
    solver = ThetaStep(flow, 1e6, 1.0, dirichlet_rows=np.concatenate([left, right]),
                       dirichlet_values=np.concatenate([np.full(left.size, dp),
                                                        np.zeros(right.size)]))
    p = da_p.createGlobalVec()
    solver.step(p)
    flux = flow.H.createVecLeft()
    flow.H.mult(p, flux)
    rate = MPI.COMM_WORLD.allreduce(float(-flux.getArray()[right - flux.getOwnershipRange()[0]]
                                          .sum()))
    expected = a ** 3 / (12 * mu) * dp / ((nx - 1) * dx)
    if law == "cubic":
        expected *= dx / a
    print(f"{law}: flow rate {rate:.6e} m^2/s, expected {expected:.6e}")
    assert rate == pytest.approx(expected, rel=1e-8)


def flow_ranges(da):
    (xs, xe), (ys, ye) = da.getRanges()
    nx, ny = da.getSizes()
    return (xs, min(xe, nx - 1)), (ys, min(ye, ny - 1))


def local_elements(ranges, values):
    (i0, i1), (j0, j1) = ranges
    return values[j0:j1, i0:i1]


# -- the fluid volume balance ----------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("coupling", ["paper", "conserved"])
def test_volume_balance_of_the_injection_holds_and_shows_the_papers_gap(pdflow, tmp_path,
                                                                       coupling):
    result = pdflow(["run", *INJECTION, "--set", "time.t_end=1e-4", "--set",
                     f"fracture.volume_coupling={coupling}", "-o", tmp_path])
    assert result.returncode == 0, result.stderr
    h, summary = read_history(tmp_path), read_summary(tmp_path)
    injected = h["volume_injected"]
    # the source is on from t = 0, a step: dt q over every step up to t_n's, whose flow
    # solve (p^{n+1}) precedes the observation at t_n; at the end, over every step of the run
    np.testing.assert_allclose(injected[:-1], 0.5 * (h["time"][:-1] + summary["dt"]),
                               rtol=1e-9)
    assert injected[-1] == pytest.approx(0.5 * h["time"][-1], rel=1e-9)
    balance = h["volume_stored"] + h["volume_skeleton"] + h["volume_out"]
    assert np.abs(injected - balance).max() < 1e-8 * injected.max()
    # history.csv keeps 12 digits of each term
    terms = max(np.abs(h[f"volume_{name}"]).max() for name in ("stored", "skeleton", "out"))
    np.testing.assert_allclose(h["volume_residual"], injected - balance, rtol=0,
                               atol=1e-11 * terms)
    volume = read_summary(tmp_path)["results"]["fluid_volume"]
    assert volume["model"] == coupling
    if coupling == "paper":
        # the crack opens without being filled: its volume is 4.99 times the injected
        # (measured on this grid at 0.1 ms)
        assert volume["crack_to_injected"] == pytest.approx(4.987, rel=0.02)
    else:
        # the crack holds what was injected, less what compression stored and the sides
        # took: 0.935 of it (measured; 0.857 under the former reading, whose fracture
        # elements stored 1/K_w over their whole area)
        assert volume["crack_to_injected"] == pytest.approx(0.9349, rel=0.02)
        assert volume["final"]["volume_stored"] > 0.0 and volume["final"]["volume_out"] > 0.0


@pytest.mark.slow
@pytest.mark.mpi
def test_injection_at_its_nominal_rate_is_the_same_on_1_2_and_3_ranks(pdflow, tmp_path):
    histories = {}
    for ranks in (1, 2, 3):
        out = tmp_path / f"n{ranks}"
        result = pdflow(["run", *INJECTION, "--set", "grid.dx=0.01", "--set", "time.t_end=5e-5",
                         "--set", "output.energy=true", "-o", out], ranks=ranks)
        assert result.returncode == 0, result.stderr
        histories[ranks] = read_history(out)
    reference = histories[1]
    for ranks in (2, 3):
        for name, values in histories[ranks].items():
            if name == "flow_iterations":
                continue
            # the residual is round-off: measured against the volumes it balances
            scale = np.abs(reference["volume_injected"]).max() if name == "volume_residual" \
                else max(np.abs(reference[name]).max(), 1e-300)
            difference = np.abs(values - reference[name]).max() / scale
            assert difference < 1e-9, (ranks, name, difference)
    assert histories[1]["broken_bonds"][-1] > 0


# -- every coupling on a fracturing scene ---------------------------------------------------

#: kgd under the paper's staggered step (the couplings and readings it compares are its own)
KGD_COARSE = ["grid.dx=0.02", "time.t_end=3e-3", "output.times=[]",
              "flow.coupling_step=staggered"]


@pytest.fixture(scope="module")
def kgd_coarse(tmp_path_factory):
    """kgd at 2 cm, 3 ms with extra overrides: (exit, stderr, output folder), each made once."""
    made = {}

    def run(*extra):
        if extra not in made:
            out = tmp_path_factory.mktemp("kgd")
            result = run_pdflow(["run", "kgd", "-o", out,
                                 *sum((["--set", o] for o in KGD_COARSE + list(extra)), [])])
            made[extra] = (result.returncode, result.stderr, out)
        return made[extra]
    return run


@pytest.mark.slow
@pytest.mark.parametrize("coupling", ["fe", "pd", "pd-symmetric"])
@pytest.mark.parametrize("volume_coupling", ["paper", "conserved"])
def test_no_coupling_drops_the_crack_fluid_silently(kgd_coarse, coupling, volume_coupling):
    """kgd at 2 cm, 3 ms under each pair: the FE coupling opens the crack with the fluid
    (paper: 7.85 times what was injected, the opening unpaid; conserved: 1.079 times, the
    fluid paying the opening less the rock's compression inside the fracture elements, whose
    alpha_f = 1 counts it; measured); the PD readings, whose Eq. 2.14 cannot load a crack's
    faces, are refused (exit 2), not run with the crack fluid ignored."""
    code, stderr, out = kgd_coarse(f"flow.coupling={coupling}",
                                   f"fracture.volume_coupling={volume_coupling}")
    if coupling != "fe":
        assert code == 2, stderr
        assert f"flow.coupling = {coupling} cannot carry a crack's fluid" in stderr
        assert not any(out.iterdir())
        return
    assert code == 0, stderr
    ratio = read_summary(out)["results"]["fluid_volume"]["crack_to_injected"]
    print(f"{coupling} x {volume_coupling}: crack / injected {ratio:.4f}")
    expected = {"paper": 7.855, "conserved": 1.0792}[volume_coupling]
    assert ratio == pytest.approx(expected, rel=0.002)


#: kgd's crack held at 2 x 10 cm (no growth: no column-sized jumps to time differently)
FIXED_CRACK = ["grid.dx=0.02", "time.t_end=3e-3", "output.times=[]", "fracture.propagate=false",
               "fracture.initial_crack.from=-0.1", "fracture.initial_crack.to=0.1",
               "output.energy=true", "flow.coupling_step=staggered"]


@pytest.fixture(scope="module")
def fixed_crack(tmp_path_factory):
    """kgd's held crack at fluid stiffness K_w: (history at the end, summary), made once."""
    made = {}

    def run(K_w):
        if K_w not in made:
            out = tmp_path_factory.mktemp("fixed")
            result = run_pdflow(["run", "kgd", "-o", out,
                                 *sum((["--set", o] for o in FIXED_CRACK), []),
                                 "--set", f"flow.fluid_bulk_modulus={K_w}"])
            assert result.returncode == 0, result.stderr
            made[K_w] = ({name: values[-1] for name, values in read_history(out).items()},
                         read_summary(out))
        return made[K_w]
    return run


@pytest.mark.slow
def test_the_crack_volume_does_not_depend_on_the_fluid_stiffness(fixed_crack):
    """Water injected into kgd's crack held at 2 x 10 cm, content form: with water ten times
    stiffer the crack holds the same share of what was injected to 0.1 % (1.0797 and 1.0799,
    measured; under the former reading the 1 cm kgd moved from 1.001 to 1.053: the balance was
    two errors cancelling, one of them the fluid's compression over the whole element), the
    fluid's compression, the rest of the ledger, falls tenfold with K_w (a film of aperture w
    stores w / K_w), and the ledger closes to round-off at either stiffness."""
    soft, stiff = fixed_crack(2.2e9)[0], fixed_crack(2.2e10)[0]
    ratios = [h["volume_crack"] / h["volume_injected"] for h in (soft, stiff)]
    assert ratios[0] == pytest.approx(1.0797, abs=0.0005)
    assert abs(ratios[1] / ratios[0] - 1.0) < 0.001, ratios
    stored = [h["volume_stored"] / h["volume_injected"] for h in (soft, stiff)]
    assert stored[0] == pytest.approx(1.0e-3, rel=0.01)
    assert stored[1] == pytest.approx(0.1 * stored[0], rel=0.25)
    for h in (soft, stiff):
        assert abs(h["volume_residual"]) < 1e-9 * h["volume_injected"]


@pytest.mark.slow
def test_the_energy_of_injection_into_a_held_crack_balances(fixed_crack):
    """The same held crack: the sources' work (5.18 J/m) goes into the solid (2.17 J/m:
    strain and kinetic energy, a little damping), Darcy flow's dissipation (2.99 J/m) and the
    fluid's compression; the fluid's own balance closes to the solver's tolerance, the work
    the fluid does on the faces is the work the pressure does on the solid to 1e-4 (the
    staggering), and the whole run's to 0.6 % (measured 0.55 %: the solid's balance, which
    is exact for the unbroken column, is not here by 1.3 % of the pressure's work; nothing
    breaks, and only the film's storage changes, with the aperture)."""
    c = fixed_crack(2.2e9)[1]["results"]["energy"]["coupled"]
    final = c["final"]
    assert final["injection_work"] == pytest.approx(5.180, rel=1e-3)
    assert final["viscous_dissipation"] == pytest.approx(2.994, rel=1e-3)
    assert final["mechanical_energy_change"] == pytest.approx(2.142, rel=1e-3)
    assert c["crack_advance"] == 0.0
    # no element changes domain, but the film's storage follows the aperture: small jumps
    assert 0.0 < abs(c["domain_change_over_work"]) < 2e-3
    assert abs(c["fluid_residual_over_work"]) < 1e-9
    assert abs(c["coupling_mismatch_over_work"]) < 1e-4
    assert 0.0 < c["residual_over_work"] < 0.006


# -- the stable step of fractured flow -------------------------------------------------------

def test_the_stable_step_of_fractured_flow_is_that_of_its_stiffest_elements():
    """In the kgd scene's impermeable rock (alpha = 0) the crack's fluid (alpha_f = 1) is
    what stiffens the solid. Under the paper's model a fracture element stores s_f = 1/K_w
    over its area: the bound is that of alpha = 1, S = 1/K_w. Under ``conserved`` it keeps the
    rock's storage and adds its film's a / (dx K_w), nothing at a closed crack: the bound is
    that of alpha = 1 on the rock's S, about 1/sqrt(1 + 1/(S E)) of the other. In case 3 the
    rock's pores are the stiffest under both models, and the bound is the reservoir's."""
    from pdflow.build import material_of, stable_bound
    from pdflow.flow.properties import poro_properties
    from pdflow.peridynamics.family import make_family
    from pdflow.stability import undrained_stable_step, stable_step, surface_factor

    def bound_of(name, *overrides):
        scene = load_scene(name, ["grid.dx=0.01", "flow.coupling_step=staggered", *overrides])
        family = make_family(0.01, 2.0, scene["grid"]["quadrature"])
        material = material_of(scene)
        surface = surface_factor(family, material, scene["boundaries"])
        poro = poro_properties(scene["flow"])
        return poro, family, material, surface, stable_bound(scene, family, material, poro)

    poro, family, material, surface, paper = bound_of("kgd", "fracture.volume_coupling=paper")
    fluid = undrained_stable_step(family, material, 1.0, 1.0 / 2.2e9, "fe", surface=surface)
    assert paper.dt_critical == fluid.dt_critical
    assert paper.dt_critical < 0.95 * stable_step(family, material, surface).dt_critical
    poro, family, material, surface, conserved = bound_of("kgd")
    rock = undrained_stable_step(family, material, 1.0, poro.storage, "fe", surface=surface)
    assert conserved.dt_critical == rock.dt_critical
    assert conserved.dt_critical == pytest.approx(0.1163 * paper.dt_critical, rel=1e-3)
    for coupling in ("paper", "conserved"):
        poro, family, material, surface, bound = bound_of(
            "forerunning-injection", f"fracture.volume_coupling={coupling}")
        reservoir = undrained_stable_step(family, material, poro.biot, poro.storage, "fe",
                                          surface=surface)
        assert bound.dt_critical == reservoir.dt_critical


# -- in-situ pore pressure and a cavitation floor ------------------------------------------

@pytest.mark.slow
def test_an_in_situ_pressure_alone_shifts_the_pore_pressure_and_changes_nothing_else(
        pdflow, tmp_path):
    """The solid moves under p - p0 (an in-situ total stress -p0 I balances p0): with the
    drained sides at p0 too and no cavitation floor, the run is the one without p0, bit for
    bit, and the pressure it shows is p0 higher."""
    base = [*INJECTION, "--set", "time.t_end=3e-5"]
    in_situ = ["--set", "flow.initial_pressure=1e7", "--set", "flow.drained_pressure=1e7"]
    for name, extra in (("base", []), ("in-situ", in_situ)):
        result = pdflow(["run", *base, *extra, "-o", tmp_path / name])
        assert result.returncode == 0, result.stderr
    a, b = read_history(tmp_path / "base"), read_history(tmp_path / "in-situ")
    for name in a:
        if name != "p_inlet":
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    np.testing.assert_allclose(b["p_inlet"] - 1e7, a["p_inlet"], rtol=0, atol=1e-9 * 1e7)
    assert np.abs(a["p_inlet"]).max() > 1e5


@pytest.mark.slow
def test_a_cavitation_floor_holds_and_its_vapour_enters_the_balance(pdflow, tmp_path):
    """Case 3 at 5 mm under a floor at -0.1 MPa: the first step's opening outruns the
    injection and forms vapour (5e-4 of the volume injected by 0.1 ms), which the liquid
    fills within 30 microseconds (to round-off, whose sign is the machine's); the pressure
    never goes below the floor, and the balance counts the vapour at every step."""
    result = pdflow(["run", *INJECTION, "--set", "time.t_end=1e-4", "--set",
                     "flow.min_pressure=-1e5", "-o", tmp_path, "--set",
                     "output.times=[1e-4]", "--set", "output.fields=[pressure]"])
    assert result.returncode == 0, result.stderr
    from pdflow.io.fields import read_field
    assert read_field(tmp_path / "fields.h5", "pressure", 0).min() >= -1e5 * (1 + 1e-12)
    h = read_history(tmp_path)
    injected = h["volume_injected"].max()
    assert h["volume_cavitated"].max() > 1e-4 * injected
    assert abs(h["volume_cavitated"][-1]) < 1e-12 * injected
    balance = h["volume_stored"] + h["volume_skeleton"] + h["volume_out"]
    assert np.abs(h["volume_injected"] + h["volume_cavitated"] - balance).max() < \
        1e-8 * h["volume_injected"].max()


@pytest.mark.parametrize("scene, settings, rtol", [
    ("kgd", ["--set", "grid.dx=0.02", "--set", "time.t_end=3e-3"], 1e-6),
    ("consolidation", ["--set", "time.t_end=2e-3"], 1e-5)])
def test_the_balance_does_not_depend_on_the_solver_tolerance(pdflow, tmp_path, scene,
                                                             settings, rtol):
    """A loose flow tolerance leaves each row's residual, but not their sum: the one shift of
    the free rows after each solve closes the ledger to round-off (before it, kgd at rtol 1e-6
    left 5e-7 of the injected unbalanced, consolidation's drained column at 1e-5 7e-17 m^2)."""
    out = tmp_path / scene
    result = pdflow(["run", scene] + settings + ["--set", "output.times=[]", "-o", out,
                                                 "-flow_ksp_rtol", f"{rtol:g}"])
    assert result.returncode == 0, result.stderr
    final = read_summary(out)["results"]["fluid_volume"]["final"]
    scale = max(abs(final[name]) for name in ("volume_injected", "volume_stored",
                                              "volume_skeleton", "volume_out"))
    assert abs(final["volume_residual"]) < 1e-12 * scale
