"""Leak-off from a crack into a permeable rock: Carter's one-dimensional law
(``fracture_exact.carter_leaked``) against the diffusion it stands for, and the run's
leak-off record (``output.leak_off``, the kgd-leakoff scene) on 1 and 3 ranks."""

import numpy as np
import pytest
import scipy.sparse as sparse
import scipy.sparse.linalg as sparse_linalg
from scipy import integrate, special

from conftest import read_history, read_summary
from pdflow.analysis import fracture_exact as fe

#: kgd-leakoff's rock: S = n / K_w, k / mu
STORAGE, MOBILITY = 0.2 / 2.2e9, 3.0e-15 / 1.0e-3


def test_carter_step_is_the_fluid_of_the_erfc_profile():
    """A face stepped by dp at t = 0: the half-space's pressure dp erfc(z / (2 sqrt(c t)))
    holds S times its integral over z."""
    c, dp, t = MOBILITY / STORAGE, 1.3e6, 7.0e-3
    held, _ = integrate.quad(lambda z: STORAGE * dp * special.erfc(z / (2.0 * np.sqrt(c * t))),
                             0.0, np.inf)
    assert fe.carter_leaked(t, [0.0], [dp], STORAGE, MOBILITY) == pytest.approx(held, rel=1e-10)


def test_a_step_after_t_counts_nothing():
    assert fe.carter_leaked(1.0e-3, [0.0, 2.0e-3], [1.0e6, 5.0e5], STORAGE, MOBILITY) == \
        fe.carter_leaked(1.0e-3, [0.0], [1.0e6], STORAGE, MOBILITY)


def test_poroelastic_carter_is_the_uniaxial_column():
    """kgd-leakoff-poroelastic's rock (S, alpha = 0.8, M = 12 GPa) under a face stepped by
    p_f at t = 0, solved as the coupled 1D problem: equilibrium holds sigma_zz = -p_f, so
    eps = (alpha p - p_f) / M; the content S p + alpha eps starts undrained (zero) and
    diffuses by Crank-Nicolson. Its integral is (1 - gamma) times Carter's with storage
    S + alpha^2 / M, and gamma is the undrained pressure over p_f."""
    S, alpha, M, p_f, t = 1.089e-10, 0.8, 1.2e10, 1.0e6, 6.0e-3
    storage_1d, gamma = fe.carter_poroelastic(S, alpha, M)
    assert storage_1d == pytest.approx(S + alpha ** 2 / M, rel=1e-15)
    n, steps = 3000, 4000
    z = np.linspace(0.0, 12.0 * np.sqrt(MOBILITY / storage_1d * t), n)
    h, dt = z[1] - z[0], t / steps
    laplacian = sparse.diags([np.ones(n - 1), -2.0 * np.ones(n), np.ones(n - 1)],
                             [-1, 0, 1]) / h ** 2
    # undrained start: S p + alpha (alpha p - p_f) / M = 0 inside, the face at p_f
    undrained = alpha * p_f / (M * S + alpha ** 2)
    assert undrained == pytest.approx(gamma * p_f, rel=1e-12)
    p = np.full(n, undrained)
    p[0] = p_f
    # (S + alpha^2 / M) dp/dt = (k / mu) p_zz (p_f held), the two ends prescribed
    lhs = (sparse.identity(n) * storage_1d - 0.5 * dt * MOBILITY * laplacian).tolil()
    rhs = (sparse.identity(n) * storage_1d + 0.5 * dt * MOBILITY * laplacian).tocsr()
    for row in (0, n - 1):
        lhs[row, :] = 0.0
        lhs[row, row] = 1.0
    solve = sparse_linalg.splu(lhs.tocsc()).solve
    for _ in range(steps):
        b = rhs @ p
        b[0], b[-1] = p_f, undrained
        p = solve(b)
    content = S * p + alpha * (alpha * p - p_f) / M
    held = integrate.trapezoid(content, z)
    estimate = (1.0 - gamma) * fe.carter_leaked(t, [0.0], [p_f], storage_1d, MOBILITY)
    assert held == pytest.approx(estimate, rel=1e-4)
    # a rigid skeleton's estimate with the same S is another number: 0.72 of it here
    rigid = fe.carter_leaked(t, [0.0], [p_f], S, MOBILITY)
    assert estimate / rigid == pytest.approx(0.719, abs=1e-3)


@pytest.mark.parametrize("n", [50, 400])
def test_duhamel_of_a_ramp_sampled_at_midpoints(n):
    """p = a t as n steps at the midpoints of the samples, as the observer records it: the
    exact leak is C a (2/3) t^(3/2); the midpoint sum's error is 0.09 / n^1.5 of it."""
    a, t = 2.0e8, 6.0e-3
    samples = np.linspace(0.0, t, n + 1)
    steps = np.diff(a * samples)
    midpoints = 0.5 * (samples[:-1] + samples[1:])
    exact = fe.carter_coefficient(STORAGE, MOBILITY) * a * (2.0 / 3.0) * t ** 1.5
    leaked = fe.carter_leaked(t, midpoints, steps, STORAGE, MOBILITY)
    assert 0.0 < leaked / exact - 1.0 < 0.1 / n ** 1.5


def same_record_on_1_and_3_ranks(pdflow, tmp_path, scene, columns):
    """The scene at 1 cm for 3 ms on 1 and 3 ranks: the columns agree to 1e-9 of their
    largest value; returns the 1-rank history (its run in tmp_path / "n1")."""
    histories = {}
    for ranks in (1, 3):
        out = tmp_path / f"n{ranks}"
        result = pdflow(["run", scene, "--set", "grid.dx=0.01", "--set", "time.t_end=3e-3",
                         "--set", "output.times=[]", "-o", out], ranks=ranks)
        assert result.returncode == 0, result.stderr
        histories[ranks] = read_history(out)
    one, three = histories[1], histories[3]
    for name in columns:
        scale = np.abs(one[name]).max()
        assert np.abs(three[name] - one[name]).max() / scale < 1e-9, name
    return one


@pytest.mark.slow
@pytest.mark.mpi
def test_leak_off_record_is_the_same_on_1_and_3_ranks(pdflow, tmp_path):
    """kgd-leakoff at 1 cm for 3 ms: the rock's fluid s_r int p and Carter's sum agree across
    rank counts, the rock holds what the ledger's storage holds less the crack's film (within
    the film's largest compression), and Carter's sum is positive from the first samples."""
    one = same_record_on_1_and_3_ranks(pdflow, tmp_path, "kgd-leakoff",
                                       ("volume_leaked", "volume_leaked_carter"))
    # what the ledger stores beyond the rock's pores is the crack's film, compressed by at
    # most the inlet's pressure: 0 < film <= V_crack max(p) / K_w
    film = one["volume_stored"][-1] - one["volume_leaked"][-1]
    assert 0.0 < film <= one["volume_crack"][-1] * one["p_inlet"].max() / 2.2e9
    assert (one["volume_leaked_carter"][1:] > 0.0).all()
    leak = read_summary(tmp_path / "n1")["results"]["leak_off"]
    assert leak["leaked"] == pytest.approx(one["volume_leaked"][-1], rel=1e-12)
    assert leak["diffusion_length"] == pytest.approx(np.sqrt(MOBILITY / STORAGE * 3e-3),
                                                     rel=1e-3)


def test_poroelastic_rock_content_is_the_ledger_where_nothing_is_fractured(pdflow, tmp_path):
    """kgd-leakoff-poroelastic with no initial crack and a rock that does not break: every
    element is reservoir, so the rock's content s_r int p + alpha_r int div u is the whole
    ledger, stored + skeleton, to the history's 12 digits, and the skeleton's share is not small."""
    out = tmp_path / "intact"
    result = pdflow(["run", "kgd-leakoff-poroelastic", "--set", "grid.dx=0.02", "--set",
                     "fracture.initial_crack=null", "--set", "fracture.G_c=1e9", "--set",
                     "time.t_end=1e-3", "--set", "output.times=[]", "-o", out])
    assert result.returncode == 0, result.stderr
    h = read_history(out)
    content = h["volume_stored"] + h["volume_skeleton"]
    assert np.abs(h["volume_leaked"] - content).max() <= 1e-11 * content.max()   # 12 digits
    assert h["volume_skeleton"][-1] / content[-1] > 0.3
    assert (h["volume_leaked_carter"] == 0.0).all()          # no crack, no faces


@pytest.mark.slow
@pytest.mark.mpi
def test_poroelastic_leak_off_record_is_the_same_on_1_and_3_ranks(pdflow, tmp_path):
    """kgd-leakoff-poroelastic at 1 cm for 3 ms: the record agrees across rank counts, and
    the uniaxial-strain estimate is (1 - gamma) sqrt(S_1 / S) of the rigid skeleton's at every
    sample (the same Duhamel sum, 0.719 for this rock)."""
    one = same_record_on_1_and_3_ranks(
        pdflow, tmp_path, "kgd-leakoff-poroelastic",
        ("volume_leaked", "volume_leaked_carter", "volume_leaked_carter_rigid"))
    faced = one["volume_leaked_carter_rigid"] > 0.0
    assert faced[1:].all()
    ratio = one["volume_leaked_carter"][faced] / one["volume_leaked_carter_rigid"][faced]
    storage = 0.2 / 2.2e9 + 0.6 / 3.3333333333e10
    storage_1d, gamma = fe.carter_poroelastic(storage, 0.8, 1.2e10)
    # (the history's 12 digits)
    assert ratio == pytest.approx((1.0 - gamma) * np.sqrt(storage_1d / storage), rel=1e-10)
    leak = read_summary(tmp_path / "n1")["results"]["leak_off"]
    assert leak["loading_efficiency"] == pytest.approx(0.4109, abs=1e-4)
    assert leak["leaked_over_carter_rigid"] == pytest.approx(
        one["volume_leaked"][-1] / one["volume_leaked_carter_rigid"][-1], rel=1e-10)
