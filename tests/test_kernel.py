"""The compiled OSB kernel against the numpy reference (osb), function by function, on random
fields over a rank-like block: free sides (no material, 1/m = 0 in the frame) and sides with
material in the frame (a neighbour rank's ghosts), broken bonds, a pore pressure, m_r in
{2, 2.5, 3}, both quadratures; and the fall-back when the library is not built."""

import ctypes.util
import inspect
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pdflow import native
from pdflow.peridynamics import kernels, osb
from pdflow.peridynamics.family import make_family
from pdflow.peridynamics.kernels import osb_fast

MATERIAL = osb.PlaneStrainMaterial(E=10e9, nu=0.25, rho=1000.0)
#: agreement asked of the fast kernel, relative to the largest value of the field (measured:
#: at most 5e-16; the differences are sqrt for hypot and theta (|xi|/3) for (theta |xi|)/3)
TOLERANCE = 1e-14
M_R = [2.0, 2.5, 3.0]
QUADRATURES = ["moment-fitted", "full-volume"]


class Block:
    """Ghosted arrays of one rank: ny x nx owned points (odd sizes, so that the vectorised
    loops have remainders), free left and bottom sides, material in the right and top frame.
    ``extra_ghost`` widens the frame beyond the family's reach."""

    def __init__(self, m_r, quadrature, seed=0, ny=13, nx=19, extra_ghost=0):
        rng = np.random.default_rng(seed)
        self.dx = 0.01
        self.family = make_family(self.dx, m_r, quadrature)
        g = self.family.ghost_width + extra_ghost
        shape = (ny + 2 * g, nx + 2 * g)
        self.owned = (slice(g, g + ny), slice(g, g + nx))
        self.vol = np.full(shape, self.dx ** 2)
        self.vol[:g, :] = self.vol[:, :g] = 0.0
        # displacements of 1e-3 dx: stretches of order 1e-3, with a spread; random in the
        # free frame too, where V = 0 must drop them
        self.u = rng.normal(scale=1e-3 * self.dx, size=shape + (2,))
        self.m = osb.weighted_volume(self.vol, self.family, self.owned)
        self.inv_m = rng.uniform(0.5, 1.5, shape) / self.family.weighted_volume_full()
        self.inv_m[self.owned] = 1.0 / self.m
        self.inv_m[self.vol == 0.0] = 0.0
        self.theta = rng.normal(scale=1e-3, size=shape)
        self.pressure = rng.normal(scale=1e6, size=shape)
        self.bonds = (rng.random((self.family.size, ny, nx)) > 0.2).astype(np.uint8)
        self.breakable = (rng.random((self.family.size, ny, nx)) > 0.3).astype(np.uint8)

    def args(self):
        return self.u, self.vol, self.family, self.owned

    def median_stretch(self):
        """A critical stretch that breaks about half of the bonds, halfway between two bonds'
        stretches: the fast kernel tests e >= s_c |xi|, the reference e / |xi| >= s_c, which
        may disagree on a bond within an ulp of s_c (a median, say)."""
        stretches = np.unique([osb.bond_stretch(self.u, self.family, self.owned, k)
                               for k in range(self.family.size)])
        middle = len(stretches) // 2
        return float(0.5 * (stretches[middle - 1] + stretches[middle]))


def test_the_compiled_kernel_is_built():
    """Loud, not skipped: the build is optional and pip --quiet hides its failure."""
    assert kernels.available(), kernels.unavailable_reason()


def assert_matches(fast, reference):
    assert fast.shape == reference.shape
    scale = np.abs(reference).max()
    assert scale > 0.0
    assert np.abs(fast - reference).max() <= TOLERANCE * scale


@pytest.mark.parametrize("m_r", M_R)
@pytest.mark.parametrize("quadrature", QUADRATURES)
@pytest.mark.parametrize("with_bonds", [False, True])
def test_dilatation_matches_reference(m_r, quadrature, with_bonds):
    b = Block(m_r, quadrature)
    bonds = b.bonds if with_bonds else None
    reference = osb.dilatation(b.u, b.vol, b.m, b.family, b.owned, bonds)
    assert_matches(osb_fast.dilatation(b.u, b.vol, b.m, b.family, b.owned, bonds), reference)


@pytest.mark.parametrize("m_r", M_R)
@pytest.mark.parametrize("quadrature", QUADRATURES)
@pytest.mark.parametrize("with_pressure", [False, True])
@pytest.mark.parametrize("with_bonds", [False, True])
def test_internal_force_matches_reference(m_r, quadrature, with_pressure, with_bonds):
    b = Block(m_r, quadrature, seed=1)
    pressure = b.pressure if with_pressure else None
    bonds = b.bonds if with_bonds else None
    common = (b.u, b.vol, b.theta, b.inv_m, MATERIAL, b.family, b.owned, pressure, 0.8, bonds)
    assert_matches(osb_fast.internal_force(*common), osb.internal_force(*common))


def test_pressure_term_alone_matches_reference():
    """u = 0, theta = 0: the force is the pore-pressure term only, not swamped by the rest."""
    b = Block(2.0, "moment-fitted", seed=2)
    zero_u, zero_theta = np.zeros_like(b.u), np.zeros_like(b.theta)
    common = (zero_u, b.vol, zero_theta, b.inv_m, MATERIAL, b.family, b.owned, b.pressure, 0.8)
    assert_matches(osb_fast.internal_force(*common), osb.internal_force(*common))


@pytest.mark.parametrize("m_r", M_R)
@pytest.mark.parametrize("quadrature", QUADRATURES)
@pytest.mark.parametrize("with_bonds", [False, True])
def test_strain_energy_density_matches_reference(m_r, quadrature, with_bonds):
    b = Block(m_r, quadrature, seed=3)
    bonds = b.bonds if with_bonds else None
    theta = osb.dilatation(b.u, b.vol, b.m, b.family, b.owned, bonds)
    common = (b.u, b.vol, theta, b.m, MATERIAL, b.family, b.owned, bonds)
    assert_matches(osb_fast.strain_energy_density(*common), osb.strain_energy_density(*common))


@pytest.mark.parametrize("m_r", M_R)
@pytest.mark.parametrize("quadrature", QUADRATURES)
def test_damage_matches_reference(m_r, quadrature):
    b = Block(m_r, quadrature, seed=4)
    reference = osb.damage(b.vol, b.family, b.owned, b.bonds)
    assert_matches(osb_fast.damage(b.vol, b.family, b.owned, b.bonds), reference)


@pytest.mark.parametrize("m_r", M_R)
@pytest.mark.parametrize("with_breakable", [False, True])
def test_break_bonds_matches_reference(m_r, with_breakable):
    b = Block(m_r, "moment-fitted", seed=5)
    s_c, breakable = b.median_stretch(), b.breakable if with_breakable else None
    expected, got = b.bonds.copy(), b.bonds.copy()
    count = osb.break_bonds(*b.args(), expected, s_c, breakable)
    assert count > 0.1 * b.bonds.sum()
    assert osb_fast.break_bonds(*b.args(), got, s_c, breakable) == count
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("m_r", M_R)
@pytest.mark.parametrize("quadrature", QUADRATURES)
@pytest.mark.parametrize("with_breakable", [False, True])
def test_fused_break_and_dilatation_is_break_then_dilatation(m_r, quadrature, with_breakable):
    b = Block(m_r, quadrature, seed=6)
    s_c, breakable = b.median_stretch(), b.breakable if with_breakable else None
    expected, got = b.bonds.copy(), b.bonds.copy()
    count = osb.break_bonds(*b.args(), expected, s_c, breakable)
    theta = osb.dilatation(b.u, b.vol, b.m, b.family, b.owned, expected)
    fused_theta, fused_count = osb_fast.break_bonds_and_dilatation(
        b.u, b.vol, b.m, b.family, b.owned, got, s_c, breakable)
    assert fused_count == count > 0
    np.testing.assert_array_equal(got, expected)
    assert_matches(fused_theta, theta)
    # the bonds broken now are out of theta: it differs from theta over the old bonds
    before = osb.dilatation(b.u, b.vol, b.m, b.family, b.owned, b.bonds)
    assert np.abs(fused_theta - before).max() > 1e-3 * np.abs(before).max()


def test_a_bond_and_its_reverse_break_alike():
    """Owners of a bond's two ends decide alone; they must agree (same stretch, bit for bit)."""
    b = Block(3.0, "moment-fitted", seed=7, ny=21, nx=37)
    bonds = np.ones_like(b.bonds)
    osb_fast.break_bonds(*b.args(), bonds, b.median_stretch())
    offsets = [tuple(o) for o in b.family.offsets]
    ny, nx = bonds.shape[1:]
    pairs = 0
    for k, (di, dj) in enumerate(offsets):
        reverse = offsets.index((-di, -dj))
        # owned points whose neighbour at (di, dj) is owned too
        j, i = np.mgrid[max(0, -dj):min(ny, ny - dj), max(0, -di):min(nx, nx - di)]
        np.testing.assert_array_equal(bonds[k, j, i], bonds[reverse, j + dj, i + di])
        pairs += j.size
    assert 0.3 < 1.0 - bonds.mean() < 0.7 and pairs > 10000


def test_frame_wider_than_the_family_reach():
    """Owned block away from the array's edge by more than the reach: offsets and row strides
    are not mixed up with the ghost width."""
    b = Block(2.5, "moment-fitted", seed=8, extra_ghost=2)
    reference = osb.dilatation(b.u, b.vol, b.m, b.family, b.owned, b.bonds)
    assert_matches(osb_fast.dilatation(b.u, b.vol, b.m, b.family, b.owned, b.bonds), reference)
    common = (b.u, b.vol, b.theta, b.inv_m, MATERIAL, b.family, b.owned, b.pressure, 0.8, b.bonds)
    assert_matches(osb_fast.internal_force(*common), osb.internal_force(*common))


def test_outputs_are_written_in_place():
    """Caller-owned out arrays are filled and returned, whatever they held before."""
    b = Block(2.0, "moment-fitted", seed=9)
    ny, nx = b.m.shape
    theta_out, force_out = np.full((ny, nx), np.nan), np.full((ny, nx, 2), np.nan)
    theta = osb_fast.dilatation(b.u, b.vol, b.m, b.family, b.owned, out=theta_out)
    assert theta is theta_out
    assert_matches(theta, osb.dilatation(b.u, b.vol, b.m, b.family, b.owned))
    common = (b.u, b.vol, b.theta, b.inv_m, MATERIAL, b.family, b.owned, b.pressure, 0.8)
    force = osb_fast.internal_force(*common, out=force_out)
    assert force is force_out
    assert_matches(force, osb.internal_force(*common))


def test_nan_propagates_as_in_the_reference():
    """Built without -ffast-math: a NaN displacement reaches the same points as in numpy."""
    b = Block(2.0, "moment-fitted", seed=10)
    b.u[b.owned][6, 9, 0] = np.nan
    theta = osb_fast.dilatation(b.u, b.vol, b.m, b.family, b.owned)
    reference = osb.dilatation(b.u, b.vol, b.m, b.family, b.owned)
    np.testing.assert_array_equal(np.isnan(theta), np.isnan(reference))
    assert np.isnan(theta).sum() == b.family.size + 1


def test_unsafe_arguments_are_refused():
    """The C code reads raw memory: a block too close to the edge or in-place bonds of the
    wrong type must not reach it."""
    b = Block(2.0, "moment-fitted")
    too_close = (slice(1, 1 + b.m.shape[0]), b.owned[1])
    with pytest.raises(ValueError, match="reach"):
        osb_fast.dilatation(b.u, b.vol, b.m, b.family, too_close)
    with pytest.raises(ValueError, match="uint8"):
        osb_fast.break_bonds(*b.args(), b.bonds.astype(bool), 0.01)
    with pytest.raises(ValueError, match="shape"):
        osb_fast.dilatation(b.u, b.vol, b.m[:-1], b.family, b.owned)


# ---- the instruction-set clones (osb_kernel.c, runtime dispatch) ------------------------------

#: the clones, weakest first, and the flags that compile a library of that clone alone
CLONE_FLAGS = {"baseline": [], "avx2": ["-mavx2"], "avx512f": ["-mavx512f"]}


def every_output(b):
    """The outputs of every entry point and specialisation (bonds, pressure, breakable or
    none) of the loaded library, from bonds broken at the median stretch."""
    s_c = b.median_stretch()
    broken, fused = b.bonds.copy(), b.bonds.copy()
    outputs = [osb_fast.dilatation(b.u, b.vol, b.m, b.family, b.owned, bonds)
               for bonds in (None, b.bonds)]
    outputs += [np.array([osb_fast.break_bonds(*b.args(), broken, s_c)]), broken]
    for breakable in (None, b.breakable):
        theta, count = osb_fast.break_bonds_and_dilatation(b.u, b.vol, b.m, b.family, b.owned,
                                                           fused, s_c, breakable)
        outputs += [theta, np.array([count]), fused.copy()]
    for pressure in (None, b.pressure):
        for bonds in (None, b.bonds):
            outputs.append(osb_fast.internal_force(b.u, b.vol, b.theta, b.inv_m, MATERIAL,
                                                   b.family, b.owned, pressure, 0.8, bonds))
    theta = b.theta[b.owned]
    outputs += [osb_fast.strain_energy_density(b.u, b.vol, theta, b.m, MATERIAL, b.family,
                                               b.owned, bonds) for bonds in (None, b.bonds)]
    outputs.append(osb_fast.damage(b.vol, b.family, b.owned, b.bonds))
    return outputs


def test_every_clone_this_cpu_runs_gives_the_same_bits(tmp_path, monkeypatch):
    """The dispatched library against the kernel compiled for each instruction set alone
    (dispatch off) that this CPU can run, up to the clone the library picks: the same bits
    in every output. The clones differ in vector width only (no FMA, the same operations in
    the same order), so a vector body and its scalar remainder (rows of 37 points) agree."""
    picked = osb_fast.instruction_set()
    assert picked in CLONE_FLAGS
    b = Block(3.0, "moment-fitted", seed=13, ny=21, nx=37)
    expected = every_output(b)
    levels = list(CLONE_FLAGS)[:list(CLONE_FLAGS).index(picked) + 1]
    for level in levels:
        flags = osb_fast.build_flags().split() + ["-DPD_DISPATCH=0"] + CLONE_FLAGS[level]
        path = tmp_path / f"_osb_kernel_{level}.so"
        native.compile_library(osb_fast.SOURCE_PATH, path, flags, "pd")
        alone = osb_fast.load(path)
        assert alone.available, alone.reason
        monkeypatch.setattr(osb_fast, "LIBRARY", alone.library)
        assert osb_fast.instruction_set() == "baseline"
        for got, want in zip(every_output(b), expected, strict=True):
            assert got.dtype == want.dtype
            np.testing.assert_array_equal(got.view(np.uint8), want.view(np.uint8),
                                          err_msg=f"{level} alone against {picked}")
        monkeypatch.undo()


# ---- without the compiled library -------------------------------------------------------------

def test_missing_or_stale_library_is_reported_not_raised(tmp_path):
    absent = osb_fast.load(tmp_path / "absent.so")
    assert absent.library is None and not absent.available
    assert "not loadable" in absent.reason and "pip install" in absent.reason
    # a library that is not ours, and ours after its source changed
    foreign = osb_fast.load(ctypes.util.find_library("m"))
    assert foreign.library is None and "stale" in foreign.reason
    edited = tmp_path / "osb_kernel.c"
    edited.write_text(osb_fast.SOURCE_PATH.read_text() + "/* edited */\n")
    stale = osb_fast.load(osb_fast.LIBRARY_PATH, source=edited)
    assert stale.library is None and "stale" in stale.reason and "pip install" in stale.reason
    current = osb_fast.load(osb_fast.LIBRARY_PATH)
    assert current.available and current.reason is None
    assert kernels.available() and kernels.unavailable_reason() is None


# ---- the reference behind the compiled kernel's signatures ------------------------------------

KERNEL_FUNCTIONS = ["dilatation", "break_bonds", "break_bonds_and_dilatation",
                    "internal_force", "strain_energy_density", "damage"]


@pytest.mark.parametrize("name", KERNEL_FUNCTIONS)
def test_the_reference_has_the_compiled_kernels_signatures(name):
    """A caller (Solid) holds either module and calls it alike."""
    assert inspect.signature(getattr(osb, name)) == inspect.signature(getattr(osb_fast, name))


def test_reference_outputs_are_written_in_place_bit_for_bit():
    """The reference's ``out`` holds exactly what it returns without one."""
    b = Block(2.5, "moment-fitted", seed=11)
    ny, nx = b.m.shape
    cases = [(osb.dilatation, (b.u, b.vol, b.m, b.family, b.owned, b.bonds), (ny, nx)),
             (osb.internal_force, (b.u, b.vol, b.theta, b.inv_m, MATERIAL, b.family, b.owned,
                                   b.pressure, 0.8, b.bonds), (ny, nx, 2)),
             (osb.strain_energy_density, (b.u, b.vol, b.theta[b.owned], b.m, MATERIAL,
                                          b.family, b.owned, b.bonds), (ny, nx)),
             (osb.damage, (b.vol, b.family, b.owned, b.bonds), (ny, nx))]
    for function, args, shape in cases:
        out = np.full(shape, np.nan)
        assert function(*args, out=out) is out
        np.testing.assert_array_equal(out, function(*args))
        with pytest.raises(ValueError, match="shape"):
            function(*args, out=np.empty(shape[:-1] + (shape[-1] + 1,)))


def test_reference_break_and_dilatation_is_break_then_dilatation_bit_for_bit():
    b = Block(3.0, "full-volume", seed=12)
    s_c = b.median_stretch()
    expected, got = b.bonds.copy(), b.bonds.copy()
    count = osb.break_bonds(*b.args(), expected, s_c, b.breakable)
    theta = osb.dilatation(b.u, b.vol, b.m, b.family, b.owned, expected)
    out = np.full(b.m.shape, np.nan)
    fused_theta, fused_count = osb.break_bonds_and_dilatation(
        b.u, b.vol, b.m, b.family, b.owned, got, s_c, b.breakable, out=out)
    assert fused_theta is out and fused_count == count > 0
    np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(fused_theta, theta)


def test_source_tree_without_the_library_falls_back_to_the_reference(tmp_path):
    """A copy of the package that was never built: importing works, available() is False,
    the fast functions raise KernelUnavailable, the reference still computes."""
    source = Path(osb.__file__).resolve().parents[1]
    shutil.copytree(source, tmp_path / "pdflow", ignore=shutil.ignore_patterns("*.so"))
    script = """
import numpy as np
from pdflow.peridynamics import kernels, osb
from pdflow.peridynamics.family import make_family
from pdflow.peridynamics.kernels import osb_fast
assert not kernels.available()
assert "not loadable" in kernels.unavailable_reason()
family = make_family(1.0, 2.0)
vol, u = np.ones((9, 9)), np.zeros((9, 9, 2))
u[..., 0] = 1e-3 * np.arange(9.0)
owned = (slice(2, 7), slice(2, 7))
m = osb.weighted_volume(vol, family, owned)
try:
    osb_fast.dilatation(u, vol, m, family, owned)
except osb_fast.KernelUnavailable:
    pass
else:
    raise AssertionError("the fast kernel ran without its library")
print(repr(osb.dilatation(u, vol, m, family, owned).mean()))
"""
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            env=env, cwd=tmp_path, timeout=120)
    assert result.returncode == 0, result.stderr
    family = make_family(1.0, 2.0)
    vol, u = np.ones((9, 9)), np.zeros((9, 9, 2))
    u[..., 0] = 1e-3 * np.arange(9.0)
    owned = (slice(2, 7), slice(2, 7))
    m = osb.weighted_volume(vol, family, owned)
    assert float(result.stdout) == osb.dilatation(u, vol, m, family, owned).mean() != 0.0
