"""Leak-off from a crack into a permeable rock: Carter's one-dimensional law
(``fracture_exact.carter_leaked``) against the diffusion it stands for, and the run's
leak-off record (``output.leak_off``, the kgd-leakoff scene) on 1 and 3 ranks."""

import numpy as np
import pytest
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


@pytest.mark.slow
@pytest.mark.mpi
def test_leak_off_record_is_the_same_on_1_and_3_ranks(pdflow, tmp_path):
    """kgd-leakoff at 1 cm for 3 ms: the rock's fluid s_r int p and Carter's sum agree across
    rank counts, the rock holds what the ledger's storage holds less the crack's film (within
    the film's largest compression), and Carter's sum is positive from the first samples."""
    histories = {}
    for ranks in (1, 3):
        out = tmp_path / f"n{ranks}"
        result = pdflow(["run", "kgd-leakoff", "--set", "grid.dx=0.01", "--set",
                         "time.t_end=3e-3", "--set", "output.times=[]", "-o", out], ranks=ranks)
        assert result.returncode == 0, result.stderr
        histories[ranks] = read_history(out)
    one, three = histories[1], histories[3]
    for name in ("volume_leaked", "volume_leaked_carter"):
        scale = np.abs(one[name]).max()
        assert np.abs(three[name] - one[name]).max() / scale < 1e-9, name
    # what the ledger stores beyond the rock's pores is the crack's film, compressed by at
    # most the inlet's pressure: 0 < film <= V_crack max(p) / K_w
    film = one["volume_stored"][-1] - one["volume_leaked"][-1]
    assert 0.0 < film <= one["volume_crack"][-1] * one["p_inlet"].max() / 2.2e9
    assert (one["volume_leaked_carter"][1:] > 0.0).all()
    leak = read_summary(tmp_path / "n1")["results"]["leak_off"]
    assert leak["leaked"] == pytest.approx(one["volume_leaked"][-1], rel=1e-12)
    assert leak["diffusion_length"] == pytest.approx(np.sqrt(MOBILITY / STORAGE * 3e-3),
                                                     rel=1e-3)
