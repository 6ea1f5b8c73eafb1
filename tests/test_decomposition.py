"""The ranks' layout (``grid.ranks_along``) and the flow solver's preconditioner lag
(``pc_lag``), with the implicit step's system in the pattern its couplings need: choices of
cost that leave the answer as it is, to the solver's tolerance (docs/performance.md)."""

import numpy as np
import pytest
from mpi4py import MPI

from conftest import read_history, read_summary
from pdflow.build import build
from pdflow.errors import SceneError
from pdflow.grid import process_grid
from pdflow.scene import load_scene

KGD_1MS = ["grid.dx=0.01", "time.t_end=1e-3", "output.times=[]", "output.history_every=5"]


def sets(*overrides):
    return sum((["--set", o] for o in overrides), [])


def close_to(history, reference, tolerance):
    """Inlet pressure, crack volume and mouth opening to ``tolerance`` of their largest."""
    for column in ("p_inlet", "volume_crack", "crack_mouth_opening"):
        scale = np.abs(reference[column]).max()
        assert np.abs(history[column] - reference[column]).max() <= tolerance * scale, column


def test_a_strip_layout_too_fine_for_the_horizon_is_refused_with_its_limit():
    assert process_grid("auto", 3, 5, 100, 2) is None
    assert process_grid("x", 3, 50, 100, 2) == (3, 1)
    assert process_grid("y", 3, 50, 100, 2) == (1, 3)
    with pytest.raises(SceneError, match=r"grid.ranks_along = x gives each of 3 ranks 1 "
                                         r"columns of points along x, fewer than the ghost "
                                         r"width 2: allowed are at most 2 ranks"):
        process_grid("x", 3, 5, 100, 2)


@pytest.mark.slow
@pytest.mark.mpi
def test_kgd_in_strips_along_x_keeps_the_crack_in_a_block_and_its_answer(pdflow, tmp_path):
    """kgd on 2 ranks: PETSc's own layout cuts the tall body at y = 0.5, the crack's line,
    and block Jacobi's blocks split the crack's channel; the scene's strips along x do not.
    The same crack step by step and inlet to the solver's tolerance, in the iterations of one
    rank (measured: 10.7 against 4.33 a step, 4.33 on one rank)."""
    runs = {}
    for layout in ("auto", "x"):
        out = tmp_path / layout
        result = pdflow(["run", "kgd", "-o", out, *sets(*KGD_1MS, f"grid.ranks_along={layout}")],
                        ranks=2)
        assert result.returncode == 0, result.stderr
        summary = read_summary(out)
        runs[layout] = (read_history(out), summary["flow_solver"])
        assert summary["grid"]["process_grid"] == {"auto": [1, 2], "x": [2, 1]}[layout]
    (along_y, cut), (along_x, strips) = runs["auto"], runs["x"]
    assert np.array_equal(along_x["crack_length"], along_y["crack_length"])
    close_to(along_x, along_y, 1e-7)
    assert cut["iterations_mean"] == pytest.approx(10.71, abs=0.05)
    assert strips["iterations_mean"] == pytest.approx(4.33, abs=0.05)


@pytest.mark.slow
def test_a_lagged_preconditioner_changes_the_iterations_not_the_answer(pdflow, tmp_path):
    """kgd at 1 cm to 1 ms with the ICC(1) factor kept for up to 5 solves: the same crack and
    inlet to the solver's tolerance, the factor made at a fifth of the solves or a few more
    (renewed early when the iterations double)."""
    runs = {}
    for lag in (1, 5):
        out = tmp_path / f"lag{lag}"
        result = pdflow(["run", "kgd", "-o", out, *sets(*KGD_1MS), "--",
                         "-flow_pc_lag", str(lag)])
        assert result.returncode == 0, result.stderr
        runs[lag] = (read_history(out), read_summary(out)["flow_solver"])
    (every, fresh), (lagged, kept) = runs[1], runs[5]
    assert fresh["pc_renewals"] is None and kept["pc_lag"] == 5
    assert np.array_equal(lagged["crack_length"], every["crack_length"])
    close_to(lagged, every, 1e-7)
    assert kept["solves"] == fresh["solves"] == 296
    assert kept["pc_renewals"] == 61


@pytest.mark.parametrize("option, message", [
    ("0", "flow solver option pc_lag = 0: allowed are integers >= 1"),
    ("5 -flow_pc_type mg", "flow solver option pc_lag = 5 needs a factorisation "
                           "preconditioner (bjacobi, asm)"),
])
def test_a_preconditioner_lag_it_cannot_take_is_refused(pdflow, tmp_path, option, message):
    out = tmp_path / "out"
    result = pdflow(["run", "kgd", "-o", out, *sets(*KGD_1MS), "--", "-flow_pc_lag",
                     *option.split()])
    assert result.returncode == 2, result.stderr
    assert message in result.stderr
    assert not out.exists()


def test_the_implicit_system_couples_only_where_a_biot_coefficient_does():
    """kgd's rock has alpha = 0: the system K = C Qt Qm^T adds to A's 9-point Q1 rows only
    the 5 x 5 couplings of the crack's elements, so A stores what S does but a band along
    the crack, and K's rows lie within two rows of nodes of the crack line."""
    scene = load_scene("kgd", ["grid.dx=0.01", "time.t_end=1e-4", "output.times=[]"])
    simulation = build(scene, MPI.COMM_SELF)
    model = simulation.model
    model.start(None)
    for _ in range(20):
        model.advance()
    step = model.flow.solver
    stored = {name: int(mat.getInfo()["nz_used"])
              for name, mat in (("A", step.A), ("S", step.matrices.S), ("K", step.K))}
    assert stored["K"] > 0
    starts, columns, values = step.K.getValuesCSR()
    rows = np.repeat(np.arange(len(starts) - 1), np.diff(starts))
    natural = step.matrices.da_p.getAO().petsc2app(rows.astype(np.int32))
    nx = step.matrices.da_p.getSizes()[0]
    y = (natural // nx + 0.5) * 0.01
    assert np.abs(y - 0.5).max() <= 2.5 * 0.01
    assert stored["A"] < 1.1 * stored["S"]


def test_the_coupling_products_over_its_nonzero_elements_are_the_assembled_ones():
    """kgd's coupling products (divergence, pressure force, the content form's jumps) run
    over the elements of alpha != 0 only, a copy made again at each change of a Biot
    coefficient, and give the assembled matrix's products to rounding."""
    scene = load_scene("kgd", ["grid.dx=0.01", "time.t_end=1e-4", "output.times=[]"])
    model = build(scene, MPI.COMM_SELF).model
    model.start(None)
    matrices = model.flow.matrices
    revisions = [matrices.coupling_revision]
    for _ in range(20):
        model.advance()
        revisions.append(matrices.coupling_revision)
    assert 1 < len(set(revisions)) < len(revisions)      # some steps changed alpha, not all
    for momentum in (False, True):
        full = matrices.Qm if momentum else matrices.Qt
        part = matrices.coupling_nonzero(momentum)
        assert part is matrices.coupling_nonzero(momentum)       # kept until alpha changes
        assert 0 < part.getInfo()["nz_used"] < 0.01 * full.getInfo()["nz_used"]
        u, p = full.createVecs()
        u.setArray(np.random.default_rng(1).standard_normal(u.getLocalSize()))
        p.setArray(np.random.default_rng(2).standard_normal(p.getLocalSize()))
        for product in ("mult", "multTranspose"):
            x, y_full, y_part = (u, p, p.duplicate()) if product == "mult" else \
                (p, u, u.duplicate())
            getattr(full, product)(x, y_full)
            getattr(part, product)(x, y_part)
            scale = np.abs(y_full.getArray()).max()
            assert scale > 0.0
            assert np.abs(y_part.getArray() - y_full.getArray()).max() <= 1e-14 * scale
