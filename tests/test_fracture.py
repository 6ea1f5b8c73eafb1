"""Bond breaking, damage, the critical stretch and the fractured flow properties."""

import json
import csv

import numpy as np
import pytest
from mpi4py import MPI

from pdflow.flow import domains
from pdflow.peridynamics import fracture, osb
from pdflow.peridynamics.family import make_family
from pdflow.scene import load_scene
from pdflow.build import build_solid

TABLE_2 = osb.PlaneStrainMaterial(E=10e9, nu=0.25, rho=1000.0)
COARSE = ["grid.dx=0.005", "time.dt=auto", "domain.width=0.5", "domain.height=0.2",
          "fracture.crack_path.y=0.1", "fracture.initial_crack.y=0.1", "loads.0.y=0.1",
          "output.times=[2e-4]", "time.t_end=2e-4", "output.history_every=5"]


def test_energy_factors_match_their_closed_forms():
    beta, beta_prime = fracture.released_energy_factors(0.005)
    assert beta_prime == pytest.approx(4.0 * 0.005 / (5.0 * np.pi), rel=1e-10)
    assert beta == pytest.approx(0.0881 * 0.005, rel=1e-3)


def test_critical_stretch_of_table_2_both_formulas():
    assert fracture.critical_stretch(1.0, TABLE_2, 0.005) == pytest.approx(1.567e-4, rel=1e-3)
    assert fracture.critical_stretch(1.0, TABLE_2, 0.005, "printed") == \
        pytest.approx(1.668e-4, rel=1e-3)


@pytest.mark.parametrize("formula", ["consistent", "printed"])
def test_G_c_to_s_c_round_trip(formula):
    """Eq. 2.21 evaluated with the s_c of Eq. 2.24 gives back G_c."""
    horizon, G_c = 0.004, 3.7
    s_c = fracture.critical_stretch(G_c, TABLE_2, horizon, formula)
    kappa, mu = TABLE_2.bulk, TABLE_2.shear
    if formula == "printed":
        volumetric, beta, beta_p = kappa - 7 * mu / 9, 0.2192 * horizon, 2 * horizon / (5 * np.pi)
    else:
        volumetric = kappa - 5 * mu / 3
        beta, beta_p = fracture.released_energy_factors(horizon)
    assert (4 * volumetric * beta + 8 * mu * beta_p) * s_c ** 2 == pytest.approx(G_c, rel=1e-12)


def bond_block(n=6, m_r=2.0):
    family = make_family(0.01, m_r)
    g = family.ghost_width
    size = n + 2 * g
    vol = np.zeros((size, size))
    owned = (slice(g, g + n), slice(g, g + n))
    vol[owned] = 1e-4
    y, x = np.mgrid[0:size, 0:size] * 0.01
    return family, vol, owned, x, y


def test_a_bond_breaks_exactly_past_s_c_and_never_heals():
    family, vol, owned, x, y = bond_block()
    s_c = 1e-4
    bonds = np.ones((family.size, 6, 6), dtype=np.uint8)
    for strain, expected in ((0.999999 * s_c, 0), (1.000001 * s_c, 1)):
        u = np.zeros(vol.shape + (2,))
        u[..., 0] = strain * x            # axis bonds along x stretch by exactly strain
        broken = osb.break_bonds(u, vol, family, owned, bonds, s_c)
        along_x = [k for k, (di, dj) in enumerate(family.offsets) if dj == 0]
        assert broken == expected * int(sum(vol[osb.shifted(owned, family.offsets[k])].astype(bool).sum()
                                            for k in along_x))
    assert bonds.sum() < bonds.size
    before = bonds.copy()
    osb.break_bonds(np.zeros(vol.shape + (2,)), vol, family, owned, bonds, s_c)
    assert np.array_equal(bonds, before)     # unloading heals nothing


@pytest.mark.parametrize("quadrature, expected", [("full-volume", 1.0 / 3.0),
                                                   ("moment-fitted", 7.0 / 18.0)])
def test_damage_beside_a_fully_broken_line_is_the_hand_count(quadrature, expected):
    """m_r = 2, 12 neighbours; a node next to a broken line between node rows loses the bonds
    (0, 1), (+-1, 1), (0, 2): 4 of 12 (1/3) with full volumes; with the moment-fitted
    factors (4/7 on axis bonds, 10/7 on diagonals) 28/7 of 72/7 = 7/18."""
    scene = load_scene("forerunning-dry", COARSE + [f"grid.quadrature={quadrature}",
                                                    "fracture.initial_crack.from=-1.0",
                                                    "fracture.initial_crack.to=0.5"])
    grid, family, solid = build_solid(scene, MPI.COMM_WORLD)
    phi = solid.damage()
    _, yy = grid.owned_coordinates()
    x, _ = grid.owned_coordinates()
    beside = (np.abs(yy - 0.1) < 0.6 * grid.dx) & (x > 0.02) & (x < 0.48)
    assert beside.sum() > 0
    assert np.allclose(phi[beside], expected, rtol=1e-12)
    far = np.abs(yy - 0.1) > 2.0 * family.horizon
    assert np.all(phi[far] == 0.0)


def run_summary(pdflow, tmp_path, overrides, ranks=2):
    args = ["run", "forerunning-dry", "-o", tmp_path]
    for text in overrides:
        args += ["--set", text]
    result = pdflow(args, ranks=ranks)
    assert result.returncode == 0, result.stderr
    with open(tmp_path / "history.csv") as f:
        rows = list(csv.DictReader(f))
    return json.loads((tmp_path / "summary.json").read_text()), rows


@pytest.mark.slow
@pytest.mark.mpi
def test_crack_cannot_grow_off_the_allowed_path(pdflow, tmp_path):
    """The loaded initial crack lies on y = 0.1 but bonds may break only across y = 0.05:
    the crack on y = 0.1 cannot grow (its damage ahead of the tip stays 0), while the same
    run with the path on the crack grows it."""
    from pdflow.io.fields import read_field
    blocked, _ = run_summary(pdflow, tmp_path / "blocked",
                             COARSE + ["fracture.crack_path.y=0.05"])
    free, _ = run_summary(pdflow, tmp_path / "free", COARSE)
    dx = 0.005
    beside_line = [int(0.1 / dx) - 1, int(0.1 / dx)]       # the rows on either side
    ahead = slice(int((0.05 + 0.02) / dx), None)            # beyond a0 + 2 delta
    phi_blocked = read_field(tmp_path / "blocked" / "fields.h5", "damage", 0)
    phi_free = read_field(tmp_path / "free" / "fields.h5", "damage", 0)
    assert np.all(phi_blocked[beside_line, ahead] == 0.0)
    assert phi_free[beside_line, ahead].max() > 0.3


@pytest.mark.slow
@pytest.mark.mpi
def test_crack_grows_on_the_path_and_the_same_on_1_and_2_ranks(pdflow, tmp_path):
    histories = {}
    for ranks in (1, 2):
        summary, rows = run_summary(pdflow, tmp_path / f"n{ranks}", COARSE, ranks)
        histories[ranks] = [(float(r["crack_length"]), float(r["broken_bonds"])) for r in rows]
    assert histories[1][-1][0] > 0.1            # it ran from a0 = 0.05 m
    assert histories[1] == histories[2]
    assert summary["results"]["critical_stretch"]["used"] == \
        summary["results"]["critical_stretch"]["consistent"]


@pytest.mark.slow
@pytest.mark.mpi
def test_nothing_breaks_below_s_c(pdflow, tmp_path):
    """An intact specimen under a load far below failure: no bond breaks, not at the load,
    not at the clamped or free sides."""
    summary, rows = run_summary(pdflow, tmp_path, COARSE + ["fracture.initial_crack=null",
                                                            "loads.0.value=2.0e5"])
    assert all(float(r["broken_bonds"]) == 0 for r in rows)
    assert summary["results"]["crack_length_final"] == 0.0


def test_aperture_of_a_prescribed_opening():
    shape, g = (3, 4), 1
    u_y = np.zeros((3 + 1 + 2 * g, 4 + 1 + 2 * g))
    u_y[g + 2:, :] = 0.5e-4                   # node rows 2.. above the line move up
    u_y[: g + 2, :] = -0.5e-4                 # rows 0, 1 below move down
    straddles = np.zeros(shape, dtype=bool)
    straddles[1, :] = True                    # elements between node rows 1 and 2
    a = domains.straddling_aperture(u_y, 0, 0, shape, g, straddles)
    assert np.allclose(a[1], 1e-4) and np.all(a[[0, 2]] == 0.0)


def test_fracture_permeability_follows_the_cubic_law():
    props = domains.FractureFlow(c1=0.25, c2=0.35, permeability_law="cubic",
                                 reservoir_permeability=1e-12, reservoir_biot=1.0,
                                 reservoir_storage=1e-12, fluid_storage=1 / 2.2e9,
                                 viscosity=1e-3, dx=0.0025)
    phi = np.array([0.0, 0.30, 0.40])
    aperture = np.array([1e-4, 1e-4, 1e-4])
    storage, mobility, biot, momentum_biot = domains.element_properties(phi, aperture, props)
    k_f = 1e-8 / 12.0
    assert mobility[0] == pytest.approx(1e-12 / 1e-3)                 # reservoir
    assert mobility[1] == pytest.approx((0.5 * 1e-12 + 0.5 * k_f) / 1e-3)   # transition
    assert mobility[2] == pytest.approx(k_f / 1e-3)                   # fracture: a^2 / 12
    assert biot[2] == 0.0 and biot[1] == pytest.approx(1.0)           # no Q^T in fracture
    assert momentum_biot[2] == 1.0             # but the crack's fluid still loads its faces
    assert storage[2] == pytest.approx(1 / 2.2e9)
    transmissive = domains.FractureFlow(**{**props.__dict__, "permeability_law": "transmissivity"})
    _, mobility_t, _, _ = domains.element_properties(phi, aperture, transmissive)
    assert mobility_t[2] == pytest.approx(1e-12 / (12 * 0.0025) / 1e-3)


def test_initial_crack_cuts_the_bonds_ending_on_its_tip_whatever_dx_rounds_to():
    """a = 50 mm is 7.5 dx at dx = 2 cm / 3: the vertical bonds of column 7 have their
    midpoint on the tip. Typed as 0.0066666666667 the midpoint lands 2.5e-13 m past it; the
    cut must not depend on that."""
    counts = []
    for dx in (0.02 / 3.0, 0.0066666666667):
        scene = load_scene("griffith", [f"grid.dx={dx}", "grid.m_r=3.0"])
        _, _, solid = build_solid(scene, MPI.COMM_SELF)
        counts.append(int((solid.bonds.intact == 0).sum()))
    assert counts[0] == counts[1] > 0
