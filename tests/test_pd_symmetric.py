"""The symmetric PD coupling (flow.coupling = pd-symmetric): the PD pressure term of Eq. 2.14
in the momentum row and its transpose, alpha A d(theta), in the flow row. Its undrained
symbol has no negative stiffness (the plain pd reading has), its nodal areas are the Q1
mass's, and it solves the consolidation column as the FE coupling does, on any number of
ranks. A scene that can fracture refuses it (tests/test_fluid_volume.py): Eq. 2.14 acts
through intact bonds only."""

import numpy as np
import pytest
from petsc4py import PETSc

from conftest import read_history as history, read_summary as summary
from pdflow.build import make_family, material_of, poro_properties
from pdflow.flow.assembly import FlowMatrices
from pdflow.flow.problem import nodal_area
from pdflow.grid import Grid
from pdflow.scene import load_scene
from pdflow.stability import brillouin_zone, undrained_coupling_symbol, undrained_stable_step


def consolidation_lattice():
    scene = load_scene("consolidation")
    g = scene["grid"]
    return (make_family(g["dx"], g["m_r"], g["quadrature"]), material_of(scene),
            poro_properties(scene["flow"]))


def test_symmetric_reading_has_a_hermitian_non_negative_undrained_term():
    family, material, poro = consolidation_lattice()
    k = brillouin_zone(family.dx, 24)
    extra = undrained_coupling_symbol(family, k, poro.biot, poro.storage, "pd-symmetric")
    assert np.abs(extra - np.conj(np.swapaxes(extra, 1, 2))).max() < 1e-12 * np.abs(extra).max()
    assert np.linalg.eigvalsh(extra).min() > -1e-12 * np.abs(extra).max()
    symmetric = undrained_stable_step(family, material, poro.biot, poro.storage, "pd-symmetric")
    plain = undrained_stable_step(family, material, poro.biot, poro.storage, "pd")
    fe = undrained_stable_step(family, material, poro.biot, poro.storage, "fe")
    assert plain.unconditionally_unstable and not symmetric.unconditionally_unstable
    assert symmetric.softest > -1e-12
    # the same undrained stiffness to within the two divergences' difference
    assert symmetric.dt_critical == pytest.approx(fe.dt_critical, rel=0.15)


@pytest.mark.parametrize("mirrored", [set(), {"left"}, {"left", "top", "bottom"},
                                      {"left", "right", "top", "bottom"}])
def test_nodal_area_is_the_row_sum_of_the_q1_mass(mirrored):
    """S 1 of a unit storage coefficient, with the mirror elements of the mirrored sides."""
    signs = {side: ((-1.0, 1.0) if side in ("left", "right") else (1.0, -1.0))
             for side in mirrored}
    grid = Grid(PETSc.COMM_WORLD, 7, 5, 0.1, 2)
    da_p = PETSc.DMDA().create(dim=2, sizes=(7, 5), dof=1, stencil_width=1, stencil_type="box",
                               ownership_ranges=grid.ownership_ranges())
    flow = FlowMatrices(da_p, grid.da_vector, 0.1, 1.0, 1e-10, 1.0, mirror=signs)
    ones, sums = da_p.createGlobalVec(), da_p.createGlobalVec()
    ones.set(1.0)
    flow.S.mult(ones, sums)
    assert nodal_area(grid, mirrored) == pytest.approx(grid.scalar_array(sums), rel=1e-12)
    for obj in (ones, sums, flow, da_p, grid):
        obj.destroy()


@pytest.mark.slow
@pytest.mark.mpi
def test_consolidation_under_the_symmetric_pd_coupling(pdflow, tmp_path):
    """Measured on 2 ranks: relative L2 2.53e-3 (u_top) and 1.11e-3 (p_bottom) against the
    exact column (FE coupling: 2.57e-3, 8.7e-4); the volume balance at round-off."""
    result = pdflow(["run", "consolidation", "-o", tmp_path,
                     "--set", "flow.coupling=pd-symmetric"], ranks=2)
    assert result.returncode == 0, result.stderr
    s = summary(tmp_path)
    error = s["results"]["error"]
    assert error["u_top"]["rel_l2"] == pytest.approx(2.532e-3, rel=0.02)
    assert error["p_bottom"]["rel_l2"] == pytest.approx(1.114e-3, rel=0.02)
    volume = s["results"]["fluid_volume"]["final"]
    assert abs(volume["volume_residual"]) < 1e-8 * abs(volume["volume_skeleton"])


@pytest.mark.slow
@pytest.mark.mpi
def test_symmetric_pd_coupling_is_the_same_on_1_2_and_3_ranks(pdflow, tmp_path):
    """The consolidation column, short: probes and volume histories, to the KSP tolerance as
    for the FE coupling (test_consolidation: block Jacobi's iterates differ by rank)."""
    runs = {}
    for ranks in (1, 2, 3):
        out = tmp_path / f"n{ranks}"
        result = pdflow(["run", "consolidation", "-o", out, "--set", "time.t_end=3e-3",
                         "--set", "flow.coupling=pd-symmetric", "--set", "output.times=[]"],
                        ranks=ranks)
        assert result.returncode == 0, result.stderr
        runs[ranks] = history(out)
    for key in ("u_top", "p_bottom", "volume_skeleton"):
        scale = np.abs(runs[1][key]).max()
        assert scale > 0.0, key
        for ranks in (2, 3):
            assert np.abs(runs[ranks][key] - runs[1][key]).max() < 1e-8 * scale, key
