"""The cavitation floor solved in the step (``flow.cavitation: complementarity``) beside the
projection after it (``split``): kgd-transition's lag under each, the fluid's ledger and the
energy closed by construction, the same answer on 1, 2 and 3 ranks, and a refusal of the
choice without a floor (docs/design.md, "The cavitation floor as vapour")."""

import numpy as np
import pytest

from conftest import read_history, read_summary

TRANSITION = ["grid.dx=0.01", "output.times=[]", "flow.coupling_step=implicit",
              "flow.cavitation=complementarity"]


def sets(*overrides):
    return sum((["--set", o] for o in overrides), [])


@pytest.mark.slow
def test_the_floor_solved_in_the_step_closes_the_ledger_and_the_energy(pdflow, tmp_path):
    """kgd-transition at 1 cm to 3 ms, its crack opening by jumps faster than the fluid
    follows: the crack grows as under the split (0.03 / 0.04 / 0.05 m at 1 / 2 / 3 ms), the
    vapour is the rows' residual at the floor's nodes, so the ledger closes at every sample
    and the fluid's energy exactly, with no Darcy share in the floor's work: 9.3 % of the
    work (16.8 %, 8.3 % of it Darcy's, under the split); the whole run's balance -0.51 %
    against -0.47 % (measured). A step's active set settles in at most 3 solves."""
    out = tmp_path / "out"
    result = pdflow(["run", "kgd-transition", "-o", out,
                     *sets(*TRANSITION, "time.t_end=3e-3", "output.energy=true")])
    assert result.returncode == 0, result.stderr
    history = read_history(out)
    assert history["volume_cavitated"].max() > 1e-8                  # the floor acted
    injected = np.maximum(history["volume_injected"], 1e-12)
    assert np.abs(history["volume_residual"] / injected).max() < 1e-10
    t, length = history["time"], history["crack_length"]
    for at, expected in ((1e-3, 0.03), (2e-3, 0.04), (3e-3, 0.05)):
        assert length[np.searchsorted(t, at * (1 - 1e-9)) - 1] == pytest.approx(expected)
    summary = read_summary(out)
    energy = summary["results"]["energy"]["coupled"]
    assert abs(energy["fluid_residual_over_work"]) < 1e-9
    assert energy["floor_mobility_over_work"] == 0.0
    assert energy["floor_over_work"] == pytest.approx(0.0929, abs=0.003)
    assert energy["residual_over_work"] == pytest.approx(-0.0051, abs=0.0005)
    solver = summary["flow_solver"]
    assert solver["floor_sets"] > 0 and solver["floor_sets_max"] <= 3


@pytest.mark.slow
@pytest.mark.mpi
def test_the_floor_solved_in_the_step_is_the_same_on_1_2_and_3_ranks(pdflow, tmp_path):
    """kgd-transition at 1 cm to 1 ms under the floor's complementarity: the same broken
    bonds step by step, inlet pressure and vapour to the solver's tolerance (the active set
    is decided on every rank's nodes together; block Jacobi's blocks follow the ranks)."""
    histories = {}
    for ranks in (1, 2, 3):
        out = tmp_path / f"n{ranks}"
        result = pdflow(["run", "kgd-transition", "-o", out,
                         *sets(*TRANSITION, "time.t_end=1e-3", "output.history_every=5")],
                        ranks=ranks)
        assert result.returncode == 0, result.stderr
        histories[ranks] = read_history(out)
    reference = histories[1]
    assert reference["volume_cavitated"].max() > 1e-9
    for ranks in (2, 3):
        h = histories[ranks]
        assert np.array_equal(h["crack_length"], reference["crack_length"]), ranks
        for column in ("p_inlet", "volume_crack", "volume_cavitated"):
            scale = np.abs(reference[column]).max()
            assert np.abs(h[column] - reference[column]).max() <= 1e-7 * scale, (ranks, column)


def test_the_floor_solved_in_the_step_needs_a_floor(pdflow, tmp_path):
    out = tmp_path / "out"
    result = pdflow(["run", "kgd", "-o", out, "--set", "flow.cavitation=complementarity"])
    assert result.returncode == 2
    assert "flow.cavitation = complementarity needs a floor" in result.stderr
    assert not out.exists()
