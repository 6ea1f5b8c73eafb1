"""The coupling implicit in the pressure step (``flow.coupling_step: implicit``) beside the
paper's staggered step: the consolidation column against its exact solution at steps the
staggered scheme refuses, kgd against the M-vertex with its fluid balance closed by
construction at two fluid stiffnesses, the same answers on 1, 2 and 3 ranks, and a refusal
of what it does not carry (docs/design.md, "The coupling implicit in the pressure step")."""

import numpy as np
import pytest

from conftest import read_history, read_summary
from pdflow.scene import load_scene
from pdflow.flow.implicit import newmark_weights
from pdflow.verification import fracture

IMPLICIT = ["--set", "flow.coupling_step=implicit"]


def sets(*overrides):
    return sum((["--set", o] for o in overrides), [])


@pytest.mark.parametrize("gamma", [0.5, 0.6, 1.0, 1.5])
def test_newmarks_average_keeps_the_drained_bound_and_damps_the_undrained_modes(gamma):
    """One mode, m (z^2 - 2 z + 1) + dt^2 k z + dt^2 K (beta z^2 + b z + c) = 0: for any
    undrained stiffness K its roots stay in the unit circle up to the drained bound
    k dt^2 = 4 m, and as K dt^2 / m grows their modulus tends to sqrt(c / beta): 1 at gamma
    1/2 (no damping), 0.818 at 0.6, 1/3 at 1, 0 at 3/2 (p^{n+1} alone)."""
    beta, b, c = newmark_weights(gamma)
    assert beta + b + c == pytest.approx(1.0, abs=1e-15)
    assert beta - c == pytest.approx(gamma - 0.5, abs=1e-15)       # the force's lag / dt
    largest = 0.0
    for k in np.linspace(0.0, 3.999, 41):
        for K in np.logspace(-3, 8, 45):
            roots = np.roots([1.0 + K * beta, -2.0 + k + K * b, 1.0 + K * c])
            largest = max(largest, np.abs(roots).max())
    assert largest <= 1.0 + 1e-9
    stiff = np.abs(np.roots([1.0 + 1e9 * beta, -2.0 + 1.0 + 1e9 * b, 1.0 + 1e9 * c])).max()
    assert stiff == pytest.approx(np.sqrt(c / beta), abs=1e-4)
    expected = {0.5: 1.0, 0.6: 0.8182, 1.0: 0.3333, 1.5: 0.0}[gamma]
    assert np.sqrt(c / beta) == pytest.approx(expected, abs=1e-4)
    # past the drained bound a mode the pressure barely stiffens grows, damped or not
    beyond = np.abs(np.roots([1.0 + 0.01 * beta, -2.0 + 4.2 + 0.01 * b, 1.0 + 0.01 * c])).max()
    assert beyond > 1.5


@pytest.mark.slow
@pytest.mark.parametrize("dt, gamma, u_error, p_error", [(1e-5, 0.5, 2.579e-3, 6.801e-3),
                                                         (2e-5, 0.5, 2.594e-3, 1.377e-2),
                                                         (1e-5, 0.6, 3.059e-3, 9.274e-3)])
def test_the_column_at_steps_beyond_the_staggered_bound_follows_the_exact_solution(
        pdflow, tmp_path, dt, gamma, u_error, p_error):
    """The column's staggered step is bounded by its undrained stiffness (6.78e-6 s); the
    implicit coupling's by the drained solid (2.54e-5 s), so it runs the paper's 1e-5 s and
    2e-5 s. The settlement keeps the staggered run's error (2.572e-3 at 5e-6 s); the bottom
    pressure's error grows with dt (8.7e-4 staggered at 5e-6 s): the undrained wave the step
    starts, about 3 and 6 steps a period here, is resolved less well (measured values); the
    damped average (gamma 0.6) costs the first-order lag of its force: 3.06e-3 and 9.27e-3."""
    refused = pdflow(["run", "consolidation", "-o", tmp_path / "staggered",
                      "--set", f"time.dt={dt}"])
    assert refused.returncode == 2
    assert "above the stable limit 6.779e-06 s" in refused.stderr
    out = tmp_path / "implicit"
    result = pdflow(["run", "consolidation", "-o", out, "--set", f"time.dt={dt}", *IMPLICIT,
                     "--set", f"flow.coupling_gamma={gamma}"])
    assert result.returncode == 0, result.stderr
    summary = read_summary(out)
    assert summary["stable_step"]["stiffness"] == "drained"
    assert summary["stable_step"]["dt_critical"] == pytest.approx(2.538e-5, rel=1e-3)
    error = summary["results"]["error"]
    assert error["u_top"]["rel_l2"] == pytest.approx(u_error, rel=0.01)
    assert error["p_bottom"]["rel_l2"] == pytest.approx(p_error, rel=0.01)
    final = summary["results"]["fluid_volume"]["final"]
    assert abs(final["volume_residual"]) < 1e-12 * abs(final["volume_skeleton"])


KGD_3MS = ["grid.dx=0.01", "time.t_end=3e-3", "output.times=[]", "output.energy=true"]


@pytest.fixture(scope="module")
def kgd_implicit(tmp_path_factory):
    """kgd at 1 cm to 3 ms under the implicit coupling at fluid stiffness K_w: (history,
    summary), each made once."""
    from conftest import run_pdflow
    made = {}

    def run(K_w):
        if K_w not in made:
            out = tmp_path_factory.mktemp("kgd-implicit")
            result = run_pdflow(["run", "kgd", "-o", out, *sets(*KGD_3MS),
                                 "--set", f"flow.fluid_bulk_modulus={K_w}", *IMPLICIT])
            assert result.returncode == 0, result.stderr
            made[K_w] = (read_history(out), read_summary(out))
        return made[K_w]
    return run


@pytest.mark.slow
def test_kgd_under_the_implicit_coupling_follows_the_m_vertex_in_a_ninth_of_the_steps(
        kgd_implicit, pdflow, tmp_path):
    """kgd at 1 cm, 3 ms: the step is the drained solid's, 9.3 times the staggered step (the
    fracture elements' undrained stiffness K_w / n bounds that one), and the inlet is where
    the M-vertex puts it to the early run's accuracy (w(0) -3.0 %, p(0) +6.1 %, measured; at
    12 ms, staggered / implicit: -1.6 / -1.5 % and -6.1 / -5.6 %, docs/performance.md); the
    lengths at 3 ms are a column (20 % of l) coarse and are left to 12 ms."""
    history, summary = kgd_implicit(2.2e9)
    probe = pdflow(["run", "kgd", "-o", tmp_path / "staggered",
                    *sets(*KGD_3MS, "time.t_end=1e-6", "flow.coupling_step=staggered")])
    assert probe.returncode == 0, probe.stderr
    staggered = read_summary(tmp_path / "staggered")["dt"]
    assert summary["dt"] / staggered == pytest.approx(9.30, rel=0.01)
    scene = load_scene("kgd", KGD_3MS)
    t = history["time"][-1]
    exact = fracture.kgd_exact(scene, t, 0.01)
    errors = {key: history[column][-1] / exact[key] - 1.0
              for _, column, key in fracture.KGD_QUANTITIES}
    assert errors["w0"] == pytest.approx(-0.0300, abs=0.003)
    assert errors["p0"] == pytest.approx(+0.0606, abs=0.003)


@pytest.mark.slow
def test_the_implicit_coupling_holds_the_fluid_whatever_the_fluid_stiffness(kgd_implicit):
    """The content form with the implicit increment: the ledger closes to round-off and the
    crack holds the same share of what was injected with water ten times stiffer, to 0.3 %
    at 3 ms (the early crack is where the fluid's compression shows most)."""
    soft, stiff = (kgd_implicit(K_w)[0] for K_w in (2.2e9, 2.2e10))
    ratios = [h["volume_crack"][-1] / h["volume_injected"][-1] for h in (soft, stiff)]
    print("crack / injected at K_w and 10 K_w:", ratios)
    assert ratios[0] == pytest.approx(1.0423, abs=0.001)
    assert abs(ratios[1] / ratios[0] - 1.0) < 0.005, ratios   # measured 1.0423, 1.0455
    for h in (soft, stiff):
        assert abs(h["volume_residual"][-1]) < 1e-12 * h["volume_injected"][-1]


@pytest.mark.slow
def test_the_energy_of_the_implicit_coupling_closes_at_its_own_step(kgd_implicit, pdflow,
                                                                      tmp_path):
    """kgd at 1 cm, 3 ms: the fluid's rows close to the solver's tolerance with the system's
    K p^{n+1} counted as the fluid's work on the skeleton (not as stored energy), and with
    the rows of two steps weighted by Newmark's average, as the momentum row takes the
    pressure, the fluid's work on the skeleton is the pressure's work on the solid but for
    the steps where a column's break changes Q: +0.22 % of the work at the scene's step,
    -0.05 % at half of it (measured; the crack-held test below has no such step). The whole
    run closes to 1 % at either step (+0.97 / +0.27 %; Crank-Nicolson's weight of each row
    alone left -2.89 / -1.54 % in the coupling)."""
    energy = kgd_implicit(2.2e9)[1]["results"]["energy"]
    assert energy["measure"] == "coupled"
    c = energy["coupled"]
    assert abs(c["fluid_residual_over_work"]) < 1e-9
    assert c["final"]["injection_work"] == pytest.approx(6.932, rel=2e-3)
    assert c["coupling_mismatch_over_work"] == pytest.approx(0.00217, abs=0.0003)
    assert c["residual_over_work"] == pytest.approx(0.00974, abs=0.0005)
    half = tmp_path / "half"
    dt = kgd_implicit(2.2e9)[1]["dt"]
    result = pdflow(["run", "kgd", "-o", half, *sets(*KGD_3MS, f"time.dt={dt / 2}"),
                     *IMPLICIT])
    assert result.returncode == 0, result.stderr
    finer = read_summary(half)["results"]["energy"]["coupled"]
    assert abs(finer["fluid_residual_over_work"]) < 1e-9
    assert finer["coupling_mismatch_over_work"] == pytest.approx(-0.00054, abs=0.0003)
    assert finer["residual_over_work"] == pytest.approx(0.00270, abs=0.0005)


#: kgd's crack held at 2 x 10 cm under the implicit coupling: Q never changes
HELD_CRACK = ["grid.dx=0.02", "time.t_end=3e-3", "output.times=[]", "fracture.propagate=false",
              "fracture.initial_crack.from=-0.1", "fracture.initial_crack.to=0.1",
              "output.energy=true"]


@pytest.mark.slow
@pytest.mark.parametrize("K_w, gamma", [(2.2e9, 0.5), (2.2e10, 0.5), (2.2e9, 0.6)])
def test_the_implicit_couplings_two_sides_are_one_where_q_holds(pdflow, tmp_path, K_w,
                                                                 gamma):
    """kgd's held crack (no change of domain, so Q is the same at every step), at the
    scene's water and ten times stiffer, and with the damped average: the fluid's work on
    the skeleton and the pressure's work on the solid are the same sum, to round-off (2e-15
    to 7e-15 of the work, measured), by construction of the account, not by a small step."""
    out = tmp_path / "held"
    result = pdflow(["run", "kgd", "-o", out, *sets(*HELD_CRACK,
                                                    f"flow.fluid_bulk_modulus={K_w}",
                                                    f"flow.coupling_gamma={gamma}"),
                     *IMPLICIT])
    assert result.returncode == 0, result.stderr
    c = read_summary(out)["results"]["energy"]["coupled"]
    assert c["final"]["pressure_work"] > 0.4 * c["final"]["injection_work"]
    assert abs(c["coupling_mismatch_over_work"]) < 1e-12
    assert abs(c["fluid_residual_over_work"]) < 1e-9


@pytest.mark.slow
@pytest.mark.mpi
def test_the_implicit_coupling_gives_the_same_crack_on_1_2_and_3_ranks(pdflow, tmp_path):
    """kgd at 1 cm to 1 ms: the same broken bonds step by step, inlet pressure, volumes and
    the energy's coupling terms to the solver's tolerance (block Jacobi's blocks follow the ranks)."""
    args = ["run", "kgd", *sets("grid.dx=0.01", "time.t_end=1e-3", "output.times=[]",
                                "output.history_every=5", "output.energy=true"), *IMPLICIT]
    histories = {}
    for ranks in (1, 2, 3):
        out = tmp_path / f"n{ranks}"
        result = pdflow([*args, "-o", out], ranks=ranks)
        assert result.returncode == 0, result.stderr
        histories[ranks] = read_history(out)
    reference = histories[1]
    assert reference["crack_length"][-1] > reference["crack_length"][0]
    for ranks in (2, 3):
        h = histories[ranks]
        assert np.array_equal(h["crack_length"], reference["crack_length"]), ranks
        for column in ("p_inlet", "volume_crack", "crack_mouth_opening", "pressure_work",
                       "coupling_work"):
            scale = np.abs(reference[column]).max()
            assert np.abs(h[column] - reference[column]).max() <= 1e-7 * scale, (ranks, column)


@pytest.mark.slow
def test_the_implicit_coupling_books_the_floors_vapour_with_the_opening_it_makes(
        pdflow, tmp_path):
    """kgd-transition (a tough rock, its crack opening by jumps faster than the fluid follows,
    under a floor at -0.1 MPa) at 1 cm to 3 ms: the floor's raise also opens the solid by
    K of it in the step, and the vapour takes S 1 + K^T 1 of it, so the ledger closes at every
    sample, with the scene's fluid and a ten times stiffer one. The raise is a source in the
    fluid's rows, whose work closes them: 16.8 % of the work, 8.3 % through Darcy's rows (a
    node raised after the solve, its neighbours' fluxes not), the rest the vapour's volume
    at Newmark's average pressure, which across a column's break averages the pressure
    before it with the floor (measured); the whole run closes to 0.5 % with either fluid
    (-0.47 %, and -0.50 % with the stiffer one, where the floor's work is 88 % of the work).
    The crack grows as under the staggered step (0.03 / 0.04 / 0.05 m at 1 / 2 / 3 ms
    there) in a third of its 2749 steps."""
    out = tmp_path / "out"
    result = pdflow(["run", "kgd-transition", "-o", out, *IMPLICIT,
                     *sets("grid.dx=0.01", "time.t_end=3e-3", "output.times=[]",
                           "output.energy=true")])
    assert result.returncode == 0, result.stderr
    history = read_history(out)
    assert history["volume_cavitated"].max() > 1e-8                  # the floor acted
    # the floor's raise is a source in the fluid's rows: with its work they close
    energy = read_summary(out)["results"]["energy"]["coupled"]
    assert abs(energy["fluid_residual_over_work"]) < 1e-9
    assert energy["floor_over_work"] == pytest.approx(0.1680, abs=0.002)
    assert energy["floor_mobility_over_work"] == pytest.approx(0.0834, abs=0.002)
    assert energy["residual_over_work"] == pytest.approx(-0.0047, abs=0.0005)
    injected = np.maximum(history["volume_injected"], 1e-12)
    assert np.abs(history["volume_residual"] / injected).max() < 1e-10
    t, length = history["time"], history["crack_length"]
    for at, expected in ((1e-3, 0.03), (2e-3, 0.04), (3e-3, 0.05)):
        assert length[np.searchsorted(t, at * (1 - 1e-9)) - 1] == pytest.approx(expected)
    assert read_summary(out)["steps"] == 889
    # a ten times stiffer fluid: more of the opening is vapour, the ledger closes as well
    stiff = tmp_path / "stiff"
    result = pdflow(["run", "kgd-transition", "-o", stiff, *IMPLICIT,
                     *sets("grid.dx=0.01", "time.t_end=3e-3", "output.times=[]",
                           "flow.fluid_bulk_modulus=2.2e10", "output.energy=true")])
    assert result.returncode == 0, result.stderr
    history = read_history(stiff)
    assert history["volume_cavitated"].max() > 1e-6
    injected = np.maximum(history["volume_injected"], 1e-12)
    assert np.abs(history["volume_residual"] / injected).max() < 1e-10
    energy = read_summary(stiff)["results"]["energy"]["coupled"]
    assert energy["floor_over_work"] == pytest.approx(0.884, abs=0.01)
    assert energy["residual_over_work"] == pytest.approx(-0.0050, abs=0.001)


@pytest.mark.slow
def test_the_damped_average_carries_kgd_transition_at_m_r_4_through(pdflow, tmp_path):
    """kgd-transition at 1 cm and m_r = 4 under the implicit coupling and the floor, at 0.9
    of the drained bound: with the trapezoidal average (gamma 1/2) the floor's work feeds
    the undamped undrained modes until the run stops at step 400 with a diagnosis (exit 3);
    with gamma = 0.6 they decay by 0.82 a step and the run reaches 3 ms with its energy
    closed to 1.2 % (-1.17 %, measured) and the crack of m_r = 2 and 3 (0.05 m)."""
    args = ["run", "kgd-transition", *IMPLICIT,
            *sets("grid.dx=0.01", "grid.m_r=4", "time.t_end=3e-3", "output.times=[]",
                  "output.energy=true")]
    undamped = pdflow([*args, "-o", tmp_path / "undamped"])
    assert undamped.returncode == 3
    assert "numerical instability at step 400" in undamped.stderr
    out = tmp_path / "damped"
    damped = pdflow([*args, "-o", out, "--set", "flow.coupling_gamma=0.6"])
    assert damped.returncode == 0, damped.stderr
    summary = read_summary(out)
    energy = summary["results"]["energy"]["coupled"]
    assert energy["residual_over_work"] == pytest.approx(-0.0117, abs=0.001)
    assert read_history(out)["crack_length"][-1] == pytest.approx(0.05)


@pytest.mark.parametrize("overrides, message", [
    (["fracture.volume_coupling=paper"], "flow.coupling_step = implicit needs "
                                         "fracture.volume_coupling = conserved"),
    (["flow.coupling_step=staggered", "flow.coupling_gamma=0.6"],
     "flow.coupling_gamma = 0.6 needs flow.coupling_step = implicit"),
])
def test_what_the_implicit_coupling_does_not_carry_is_refused(pdflow, tmp_path, overrides,
                                                              message):
    out = tmp_path / "out"
    result = pdflow(["run", "kgd", "-o", out, *IMPLICIT, *sets(*overrides)])
    assert result.returncode == 2
    assert message in result.stderr
    assert not out.exists()


def test_the_implicit_coupling_needs_the_fe_coupling(pdflow, tmp_path):
    out = tmp_path / "out"
    result = pdflow(["run", "consolidation", "-o", out, *IMPLICIT,
                     "--set", "flow.coupling=pd"])
    assert result.returncode == 2
    assert "flow.coupling_step = implicit needs flow.coupling = fe (got pd)" in result.stderr
    assert not out.exists()
