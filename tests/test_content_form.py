"""The content form of the flow row (the ``conserved`` fracture flow): a coefficient change
pays the fluid content it changes, so the fluid taken is the content at the end whatever the
domains an element passed through; the aperture storage of a fracture element."""

import numpy as np
import pytest
from petsc4py import PETSc  # conftest has called petsc4py.init

import mpi_flow_diffusion as problems
from pdflow.flow import domains
from pdflow.flow.assembly import FlowMatrices, owned_nodes
from pdflow.flow.loads import add_point_source
from pdflow.flow.theta import ThetaStep
from test_flow_assembly import DX, NX, NY, dense, element_fields


def random_vector(vec, seed, scale):
    with vec as a:
        a[:] = scale * np.random.default_rng(seed).uniform(-1.0, 1.0, a.size)
    return vec


@pytest.mark.parametrize("assembled", [True, False])
@pytest.mark.parametrize("mirror", [None, {"left": (-1.0, 1.0), "bottom": (1.0, -1.0)}])
def test_an_update_reports_the_change_of_every_nodes_content(assembled, mirror):
    """stored = (S_new - S_old) p and skeleton = (Qt_new - Qt_old) u, against the dense
    matrices before and after, for the assembled and the matrix-free coupling."""
    da_p, da_u = problems.create_dmdas(NX, NY)
    flow = FlowMatrices(da_p, da_u, DX, *element_fields(), mirror=mirror,
                        assembled_coupling=True)
    subject = flow if assembled else FlowMatrices(da_p, da_u, DX, *element_fields(),
                                                  mirror=mirror)
    p = random_vector(flow.S.createVecRight(), 1, 1e5)
    u = random_vector(da_u.createGlobalVec(), 2, 1e-5)
    S_old, Qt_old = dense(flow.S), dense(flow.Qt)
    s_new, _, a_new = element_fields(seed=3)
    changed = np.random.default_rng(4).random(flow.element_shape) < 0.3
    stored, skeleton = flow.S.createVecLeft(), flow.S.createVecLeft()
    if not assembled:
        flow.update(changed, storage=s_new, biot=a_new)     # the reference's matrices
    n = subject.update(changed, storage=s_new, biot=a_new,
                       content=(p, u, stored, skeleton))
    assert n == changed.sum()
    S_new, Qt_new = dense(flow.S), dense(flow.Qt)
    expected_stored = (S_new - S_old) @ p.getArray()
    expected_skeleton = (Qt_new - Qt_old) @ u.getArray()
    scale_s = np.abs(S_old @ p.getArray()).max()
    scale_q = np.abs(Qt_old @ u.getArray()).max()
    print(f"stored jump {np.abs(expected_stored).max():.3e} of content {scale_s:.3e}, "
          f"skeleton jump {np.abs(expected_skeleton).max():.3e} of {scale_q:.3e}")
    assert np.abs(expected_skeleton).max() > 0.1 * scale_q
    np.testing.assert_allclose(stored.getArray(), expected_stored, rtol=0, atol=1e-13 * scale_s)
    np.testing.assert_allclose(skeleton.getArray(), expected_skeleton, rtol=0,
                               atol=1e-13 * scale_q)
    # nodes no changed element touches get exact zeros
    touched = np.zeros((NY, NX), bool)
    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
        touched[dj:NY - 1 + dj, di:NX - 1 + di] |= changed
    if mirror is None:
        assert np.all(stored.getArray()[~touched.ravel()] == 0.0)
        assert np.all(skeleton.getArray()[~touched.ravel()] == 0.0)


def opened_crack(content_form):
    """An impermeable box, alpha = 0, a band of elements opened by w (the nodes above it
    move up), then turned to alpha = 1 with no further motion, a source on throughout: the
    pressure after two steps, the solver and the matrices."""
    w, dt, rate = 1e-6, 1e-3, 1e-9
    da_p, da_u = problems.create_dmdas(NX, NY)
    flow = FlowMatrices(da_p, da_u, DX, 1e-9, 1e-12, 0.0)
    solver = ThetaStep(flow, dt, 1.0, content_form=content_form)
    p, q = da_p.createGlobalVec(), da_p.createGlobalVec()
    add_point_source(q, da_p, DX, (0.0, 0.0), (0.045, 0.035), rate, "nearest")
    u0, u1 = da_u.createGlobalVec(), da_u.createGlobalVec()
    _, j = owned_nodes(da_u)
    problems.set_nodal(da_u, u1, np.stack([0.0 * j, np.where(j >= 4, w, 0.0)], -1))
    solver.step(p, q, u1, u0)
    band = flow.element_grid()[1] == 3
    content = None if not content_form else (p, u1, solver.content_stored,
                                             solver.content_skeleton)
    if flow.update(band, biot=1.0, content=content) and content_form:
        solver.content_changed()
    solver.step(p, q, u1, u1)
    return p, u1, solver, flow, 2 * dt * rate


def content_of(flow, p, u):
    """1^T S p and 1^T Qt u."""
    s_p, qt_u = flow.S.createVecLeft(), flow.S.createVecLeft()
    flow.S.mult(p, s_p)
    flow.divergence(u, qt_u)
    return s_p.sum(), qt_u.sum()


def test_a_crack_opened_before_it_holds_fluid_is_paid_for_when_it_does():
    """Content form: the fluid content S p + Qt u at the end is the injected volume, and
    the ledger's stored and skeleton terms are its two parts. The increment form (the
    flow row S dp + Qt du) loses exactly the opening made while alpha was 0."""
    p, u, solver, flow, injected = opened_crack(content_form=True)
    stored, skeleton = content_of(flow, p, u)
    opening = 1e-6 * (NX - 1) * DX
    print(f"content form: stored {stored:.6e}, skeleton {skeleton:.6e} (opening "
          f"{opening:.6e}), injected {injected:.6e}")
    assert skeleton == pytest.approx(opening, rel=1e-12)
    assert stored + skeleton == pytest.approx(injected, rel=1e-9)
    terms = solver.ledger.local
    assert terms[0] == pytest.approx(injected, rel=1e-12)
    assert terms[1] == pytest.approx(stored, rel=1e-9)
    assert terms[2] == pytest.approx(skeleton, rel=1e-12)

    p, u, solver, flow, injected = opened_crack(content_form=False)
    stored, skeleton = content_of(flow, p, u)
    print(f"increment form: stored {stored:.6e} + skeleton {skeleton:.6e} - injected "
          f"= {stored + skeleton - injected:.6e}")
    assert stored == pytest.approx(injected, rel=1e-9)
    assert stored + skeleton - injected == pytest.approx(opening, rel=1e-6)


def test_a_fracture_element_stores_its_film_over_the_rocks_storage():
    props = domains.FractureFlow(c1=0.25, c2=0.35, permeability_law="transmissivity",
                                 reservoir_permeability=1e-20, reservoir_biot=0.0,
                                 reservoir_storage=1e-12, fluid_storage=1 / 2.2e9,
                                 viscosity=1e-3, dx=0.0025, volume_coupling="conserved")
    phi = np.array([0.0, 0.30, 0.40, 0.40])
    aperture = np.array([1e-4, 1e-4, 1e-4, 0.0])
    storage, _, biot, momentum_biot = domains.element_properties(phi, aperture, props)
    film = 1e-4 / (0.0025 * 2.2e9)
    np.testing.assert_allclose(storage, [1e-12, 1e-12 + 0.5 * film, 1e-12 + film, 1e-12],
                               rtol=1e-14)
    np.testing.assert_array_equal(biot, [0.0, 0.5, 1.0, 1.0])
    np.testing.assert_array_equal(biot, momentum_biot)
    # a closed crack is the stiffest element: alpha_f = 1 on the rock's storage
    assert domains.stiffest_mix(0.0, 1e-12, 1 / 2.2e9, "conserved") == (1.0, 1e-12)
    assert domains.stiffest_mix(0.0, 1e-12, 1 / 2.2e9, "paper") == (1.0, 1 / 2.2e9)


@pytest.mark.parametrize("cavitation_solve", ["split", "complementarity"])
def test_a_lag_holds_vapour_until_the_liquid_has_filled_it(cavitation_solve):
    """Under a floor an opening that no liquid reaches is vapour at the floor; liquid that
    arrives fills the vapour first: a node keeps the floor's pressure while it holds vapour,
    the vapour is the opening less what the liquid brought and its compression (by
    construction, to the round-off of the flux), and once it is filled the pressure rises. (Raising the pressure to the floor
    without a vapour to fill, as before, the pressure rose with the first drop and the
    vapour's volume never went.)"""
    w, dt, floor = 1e-6, 1e-3, -1e5
    da_p, da_u = problems.create_dmdas(NX, NY)
    flow = FlowMatrices(da_p, da_u, DX, 1e-10, 1e-3, 0.0)      # permeable: one pressure
    band = flow.element_grid()[1] == 3
    flow.update(band, biot=1.0)
    solver = ThetaStep(flow, dt, 1.0, floor=floor, content_form=True,
                       cavitation_solve=cavitation_solve)
    p, q = da_p.createGlobalVec(), da_p.createGlobalVec()
    u0, u1 = da_u.createGlobalVec(), da_u.createGlobalVec()
    _, j = owned_nodes(da_u)
    problems.set_nodal(da_u, u1, np.stack([0.0 * j, np.where(j >= 4, w, 0.0)], -1))
    solver.step(p, None, u1, u0)                       # the opening sucks: vapour forms
    opening = w * (NX - 1) * DX
    vapour = solver.vapour.sum()
    content, _ = content_of(flow, p, u1)
    print(f"opening {opening:.4e}, vapour {vapour:.4e}, stored {content:.4e}")
    pressure = p.getArray()
    assert np.all(pressure[solver.vapour > 0.0] == floor)
    if cavitation_solve == "split":
        assert np.all(pressure == floor)            # each node raised on its own
    else:
        # the nodes without vapour drain into those with it, by a gradient of 1e-8 of the
        # floor in this permeable box
        assert (solver.vapour > 0.0).sum() < pressure.size
        assert np.all(pressure >= floor) and pressure.max() - floor < 1e-7 * abs(floor)
    assert vapour == pytest.approx(opening + content, rel=1e-9)      # content < 0: suction
    rate = vapour / (20 * dt)                          # fills the vapour in 20 steps
    add_point_source(q, da_p, DX, (0.0, 0.0), (0.045, 0.035), rate, "nearest")
    for step in range(1, 31):
        solver.step(p, q, u1, u1)
        content, _ = content_of(flow, p, u1)
        left = solver.vapour.sum()
        injected, stored, skeleton, _, cavitated = solver.ledger.local
        assert cavitated == pytest.approx(left, rel=1e-12)
        assert injected == pytest.approx(step * dt * rate, rel=1e-12)
        # round-off: the flux terms, which sum to zero (1^T H = 0), are 1e8 times the
        # volumes at this diffusion number (dt k / (mu S dx^2))
        assert abs(injected + cavitated - stored - skeleton) < 1e-6 * opening
        assert left == pytest.approx(opening + content - injected, abs=1e-6 * opening)
        assert np.all(p.getArray()[solver.vapour > 0.0] == floor)
        if step == 10:
            print(f"after 10 steps: vapour {left:.4e} of {vapour:.4e}")
            assert 0.0 < left < vapour
    print(f"after 30 steps: vapour {left:.3e}, p {p.getArray().min():.6g} Pa")
    assert left == 0.0 and p.getArray().min() > floor
    assert abs(solver.ledger.local[4]) < 1e-12 * vapour      # no vapour left in the ledger


def partly_opened_tight_box(cavitation_solve):
    """A tight box (a step's flux reaches a node's neighbours, not the box) whose band of
    elements turns alpha = 1 and opens by w over half its length under a floor: the
    solver's step with the system it solved, (A, b - s V^n, s), and its answer."""
    w, dt, floor = 1e-6, 1e-3, -1e5
    da_p, da_u = problems.create_dmdas(NX, NY)
    flow = FlowMatrices(da_p, da_u, DX, 1e-10, 1e-11, 0.0)
    flow.update(flow.element_grid()[1] == 3, biot=1.0)
    solver = ThetaStep(flow, dt, 1.0, floor=floor, content_form=True,
                       cavitation_solve=cavitation_solve)
    p = da_p.createGlobalVec()
    u0, u1 = da_u.createGlobalVec(), da_u.createGlobalVec()
    i, j = owned_nodes(da_u)
    problems.set_nodal(da_u, u1, np.stack([0.0 * j, np.where((j >= 4) & (i <= 4), w, 0.0)],
                                          -1))
    seen = {}
    solve = solver._solve_plain

    def spy(rhs, p):
        seen["b"] = rhs.getArray().copy()
        solve(rhs, p)
    solver._solve_plain = spy                         # the first solve sees the step's b
    solver.step(p, None, u1, u0)
    return solver, dense(solver.A), seen["b"], solver.system_scale(), p.getArray().copy()


def test_the_floor_solved_in_the_step_meets_its_complementarity():
    """The step's answer under ``complementarity`` solves p >= p_floor, V >= 0,
    V (p - p_floor) = 0 with A p - b = s V (no vapour before), against a dense projected
    Gauss-Seidel solution of the same system, to the solver's tolerance: the nodes at the
    floor and their vapour, and the free rows' Darcy fluxes with the floor's nodes as they
    end. The split's answer misses it: its raised nodes' neighbours keep the fluxes of the
    pressure the solve left below the floor."""
    solver, A, b, scale, p = partly_opened_tight_box("complementarity")
    floor = solver.floor
    reference = np.zeros_like(b)
    for sweep in range(20000):                        # projected Gauss-Seidel
        before = reference.copy()
        for k in range(b.size):
            rest = b[k] - A[k] @ reference + A[k, k] * reference[k]
            reference[k] = max(floor, rest / A[k, k])
        if np.abs(reference - before).max() < 1e-14 * np.abs(reference).max():
            break
    assert sweep < 19999
    vapour = (A @ reference - b) / scale
    assert np.all(vapour > -1e-12 * np.abs(vapour).max())
    at_floor = reference == floor
    print(f"{at_floor.sum()} of {b.size} nodes at the floor, vapour {vapour.sum():.4e} m^2")
    assert 0 < at_floor.sum() < b.size
    span = np.abs(reference).max()
    np.testing.assert_allclose(p, reference, rtol=0, atol=1e-8 * span)
    np.testing.assert_allclose(solver.vapour, np.where(at_floor, vapour, 0.0), rtol=0,
                               atol=1e-8 * np.abs(vapour).max())
    assert solver.complementarity.statistics()["floor_sets"] >= 1
    split, _, _, _, p_split = partly_opened_tight_box("split")
    assert np.abs(p_split - reference).max() > 1e-3 * span
