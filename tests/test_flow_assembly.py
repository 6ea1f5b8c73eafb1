"""Global flow matrices, loads and the theta step (pdflow.flow.assembly, pdflow.flow.loads,
pdflow.flow.theta)."""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from petsc4py import PETSc  # conftest has called petsc4py.init

import mpi_flow_diffusion as problems
from conftest import mpi_env
from pdflow.flow.assembly import FlowMatrices, owned_nodes, side_nodes
from pdflow.flow.loads import add_point_source, add_side_flux
from pdflow.flow.theta import FlowSolveError, ThetaStep

NX, NY, DX = 9, 7, 0.01
SCRIPT = pathlib.Path(__file__).with_name("mpi_flow_diffusion.py")
COUPLING_SCRIPT = pathlib.Path(__file__).with_name("mpi_q1_coupling.py")


def element_fields(nx=NX, ny=NY, seed=0):
    """Heterogeneous storage, mobility and Biot coefficient over all elements [j, i]."""
    rng = np.random.default_rng(seed)
    shape = (ny - 1, nx - 1)
    return (1e-9 * rng.uniform(0.5, 2.0, shape), 1e-10 * rng.uniform(0.1, 10.0, shape),
            rng.uniform(0.5, 1.0, shape))


def build(nx=NX, ny=NY, seed=0):
    """Matrices with the coupling assembled too (Qt), the reference of the stencil."""
    da_p, da_u = problems.create_dmdas(nx, ny)
    return FlowMatrices(da_p, da_u, DX, *element_fields(nx, ny, seed), assembled_coupling=True)


def dense(mat):
    """A dense copy (serial PETSc ordering is the natural one: node (i, j) is row i + j nx);
    convert() without a target would convert the matrix itself."""
    return mat.convert("dense", PETSc.Mat()).getDenseArray().copy()


def nodal(values):
    """An (ny, nx) nodal array flattened in the serial PETSc order (x fastest)."""
    return np.asarray(values).ravel()


def test_permeability_matrix_annihilates_constant_pressure():
    flow = build()
    one, h_one = flow.H.createVecs()
    one.set(1.0)
    flow.H.mult(one, h_one)
    ratio = h_one.norm() / flow.H.norm(PETSc.NormType.FROBENIUS)
    print(f"|H 1| / |H|_F = {ratio:.2e}")
    assert ratio < 1e-12


def test_storage_matrix_integrates_to_domain_storage():
    flow = build()
    one, s_one = flow.S.createVecs()
    one.set(1.0)
    flow.S.mult(one, s_one)
    total = one.dot(s_one)
    expected = flow.storage.sum() * DX ** 2
    print(f"1^T S 1 = {total:.6e}, sum s_e dx^2 = {expected:.6e}")
    assert total == pytest.approx(expected, rel=1e-13)
    da_p, da_u = problems.create_dmdas(NX, NY)
    uniform = FlowMatrices(da_p, da_u, DX, 2e-9, 1e-10, 1.0)
    uniform.S.mult(one, s_one)
    assert one.dot(s_one) == pytest.approx(2e-9 * (NX - 1) * (NY - 1) * DX ** 2, rel=1e-13)


def test_lumped_storage_is_diagonal_with_the_consistent_row_sums():
    """Lumping keeps every node's storage (S 1)_a, so the volumes (1^T S p), the cavitation
    floor's nodal storage and the stable step are those of the consistent matrix."""
    da_p, da_u = problems.create_dmdas(NX, NY)
    fields = element_fields()
    consistent = FlowMatrices(da_p, da_u, DX, *fields)
    lumped = FlowMatrices(da_p, da_u, DX, *fields, lumped_storage=True)
    S_c, S_l = dense(consistent.S), dense(lumped.S)
    assert np.count_nonzero(S_l - np.diag(np.diag(S_l))) == 0
    assert np.diag(S_l) == pytest.approx(S_c.sum(axis=1), rel=1e-14)
    assert dense(lumped.H) == pytest.approx(dense(consistent.H), rel=0, abs=0)


def test_a_pressurised_node_in_impermeable_rock_leaves_its_neighbours_at_rest_when_lumped():
    """A content Z put on the middle node of an impermeable body (mobility 1e-30): the
    lumped storage holds it at that node, p = Z / s_a, and nowhere else; the consistent
    matrix, solving S p = Z e_a, gives its neighbours pressures of the other sign (the
    ringing beside a crack in a tight rock)."""
    da_p, da_u = problems.create_dmdas(NX, NY)
    middle = (NY // 2) * NX + NX // 2
    content = np.zeros(NX * NY)
    content[middle] = 1e-12
    for lumped in (False, True):
        S = dense(FlowMatrices(da_p, da_u, DX, 1e-9, 1e-30, 0.0, lumped_storage=lumped).S)
        p = np.linalg.solve(S, content)
        neighbours = p[[middle - 1, middle + 1, middle - NX, middle + NX]]
        if lumped:
            assert p[middle] == pytest.approx(1e-12 / (1e-9 * DX * DX), rel=1e-12)
            assert np.abs(np.delete(p, middle)).max() == 0.0
        else:
            assert (neighbours < -0.2 * p[middle]).all()


@pytest.mark.parametrize("a, b", [(1e-3, 0.0), (2e-4, -5e-4), (1e-3, -1e-3)])
def test_coupling_of_a_linear_displacement(a, b):
    # div u = a + b everywhere, so Qt u = (a + b) sum over the node's elements of
    # alpha_e integral N_p = alpha_e dx^2 / 4.
    flow = build()
    i, j = owned_nodes(flow.da_u)
    u = flow.da_u.createGlobalVec()
    problems.set_nodal(flow.da_u, u, np.stack([a * (i + 0.5) * DX, b * (j + 0.5) * DX], -1))
    result = flow.Qt.createVecLeft()
    flow.Qt.mult(u, result)
    expected = np.zeros((NY, NX))
    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
        expected[dj:NY - 1 + dj, di:NX - 1 + di] += flow.biot * (a + b) * DX ** 2 / 4
    scale = np.abs(expected).max() or flow.biot.max() * abs(a) * DX ** 2
    error = np.abs(result.getArray() - nodal(expected)).max() / scale
    print(f"a={a}, b={b}: max |Qt u - alpha (a+b) int N_p| / max = {error:.2e}")
    assert error < 1e-12


def test_update_adds_only_the_changed_elements():
    flow = build(seed=0)
    s_before = dense(flow.S)
    s_new, k_new, a_new = element_fields(seed=1)
    changed = np.random.default_rng(2).random(flow.element_shape) < 0.3
    nonzeros = [m.getInfo()["nz_used"] for m in (flow.S, flow.H, flow.Qt)]
    revision = flow.revision
    assert flow.update(np.zeros(flow.element_shape, bool), storage=s_new) == 0
    assert flow.revision == revision
    assert flow.update(changed, storage=s_new, mobility=k_new, biot=a_new) == changed.sum()
    assert flow.revision == revision + 1
    da_p, da_u = problems.create_dmdas(NX, NY)
    fresh = FlowMatrices(da_p, da_u, DX, np.where(changed, s_new, flow.storage),
                         np.where(changed, k_new, flow.mobility),
                         np.where(changed, a_new, flow.biot), assembled_coupling=True)
    for name, mat, ref in (("S", flow.S, fresh.S), ("H", flow.H, fresh.H),
                           ("Qt", flow.Qt, fresh.Qt)):
        error = np.abs(dense(mat) - dense(ref)).max() / np.abs(dense(ref)).max()
        print(f"{name}: updated vs fresh {error:.2e}, nz {mat.getInfo()['nz_used']:.0f}, "
              f"mallocs {mat.getInfo()['mallocs']:.0f}")
        assert error < 1e-13
        assert mat.getInfo()["mallocs"] == 0
    assert [m.getInfo()["nz_used"] for m in (flow.S, flow.H, flow.Qt)] == nonzeros
    # S changed exactly in the rows of the changed elements' nodes
    touched = np.zeros((NY, NX), bool)
    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
        touched[dj:NY - 1 + dj, di:NX - 1 + di] |= changed
    rows_changed = np.any(dense(flow.S) != s_before, axis=1)
    print(f"{changed.sum()} elements changed, {rows_changed.sum()} rows of S changed, "
          f"{touched.sum()} nodes touched")
    np.testing.assert_array_equal(rows_changed, nodal(touched))


def test_side_flux_gives_consistent_nodal_loads():
    da_p, _ = problems.create_dmdas(NX, NY)
    q = da_p.createGlobalVec()
    add_side_flux(q, da_p, DX, "bottom", 3e-6)
    loads = q.getArray().reshape(NY, NX)
    expected = np.zeros((NY, NX))
    expected[0, :] = 3e-6 * DX
    expected[0, [0, -1]] = 3e-6 * DX / 2
    print("bottom loads / (q dx):", loads[0, :] / (3e-6 * DX))
    np.testing.assert_allclose(loads, expected, rtol=1e-14, atol=1e-25)
    q.zeroEntries()
    per_edge = 1e-6 * np.arange(1, NY)
    add_side_flux(q, da_p, DX, "right", per_edge)
    loads = q.getArray().reshape(NY, NX)
    assert loads.sum() == pytest.approx(per_edge.sum() * DX, rel=1e-14)
    np.testing.assert_allclose(loads[1:-1, -1], 0.5 * DX * (per_edge[:-1] + per_edge[1:]),
                               rtol=1e-14)


def test_point_source_nearest_and_bilinear():
    da_p, _ = problems.create_dmdas(NX, NY)
    origin, point, rate = (0.1, -0.2), (0.1 + 3.4 * DX, -0.2 + 4.1 * DX), 2e-7
    q = da_p.createGlobalVec()
    add_point_source(q, da_p, DX, origin, point, rate, "nearest")
    loads = q.getArray().reshape(NY, NX)
    # node (i, j) sits at origin + (i + 0.5, j + 0.5) dx: the nearest to (3.4, 4.1) dx is (3, 4)
    assert loads[4, 3] == pytest.approx(rate, rel=1e-15)
    assert np.count_nonzero(loads) == 1
    q.zeroEntries()
    add_point_source(q, da_p, DX, origin, point, rate, "bilinear")
    loads = q.getArray().reshape(NY, NX)
    i, j = np.meshgrid(np.arange(NX), np.arange(NY))
    x, y = origin[0] + (i + 0.5) * DX, origin[1] + (j + 0.5) * DX
    # a bilinear distribution keeps the total and the first moments of the point load
    print("bilinear weights / rate:", loads[loads != 0] / rate)
    assert loads.sum() == pytest.approx(rate, rel=1e-14)
    assert (loads * x).sum() / rate == pytest.approx(point[0], rel=1e-13)
    assert (loads * y).sum() / rate == pytest.approx(point[1], rel=1e-13)
    assert np.count_nonzero(loads) == 4


def coupled_inputs(flow):
    """A nonzero pressure, source and displacement increment on the flow grid."""
    i, j = owned_nodes(flow.da_p)
    x, y = (i + 0.5) * DX, (j + 0.5) * DX
    p = flow.da_p.createGlobalVec()
    problems.set_nodal(flow.da_p, p, 1e5 * (1 + np.sin(40 * x) * np.cos(30 * y)))
    q = flow.da_p.createGlobalVec()
    add_side_flux(q, flow.da_p, DX, "top", 2e-6)
    add_point_source(q, flow.da_p, DX, (0.0, 0.0), (0.043, 0.031), 1e-7, "bilinear")
    u_prev, u_now = flow.da_u.createGlobalVec(), flow.da_u.createGlobalVec()
    problems.set_nodal(flow.da_u, u_now, np.stack([1e-4 * x * y, -3e-5 * np.sin(50 * x)], -1))
    return p, q, u_now, u_prev


def test_theta_step_solves_the_lifted_dirichlet_system():
    flow = build()
    dt, theta, g = 0.05, 0.5, 2e5
    rows = side_nodes(flow.da_p, "left")
    solver = ThetaStep(flow, dt, theta, dirichlet_rows=rows, dirichlet_values=g)
    p, q, u_now, u_prev = coupled_inputs(flow)
    # The step holds p^n = g on the prescribed nodes (the boundary value of the state); the
    # free values are arbitrary.
    p.setValues(rows, np.full(rows.size, g))
    p.assemble()
    p_n, q_n, du = p.getArray().copy(), q.getArray().copy(), u_now.getArray().copy()
    iterations = solver.step(p, q, u_now, u_prev)

    S, H, Qt = dense(flow.S), dense(flow.H), dense(flow.Qt)
    a, b = S + theta * dt * H, S - (1 - theta) * dt * H
    rhs = b @ p_n + dt * q_n - Qt @ du
    free = np.setdiff1d(np.arange(NX * NY), rows)
    expected = np.full(NX * NY, g)
    expected[free] = np.linalg.solve(a[np.ix_(free, free)],
                                     rhs[free] - a[np.ix_(free, rows)] @ np.full(rows.size, g))
    error = np.abs(p.getArray() - expected).max() / np.abs(expected).max()
    print(f"theta step vs dense solve: {error:.2e} ({iterations} iterations, {solver.reason})")
    assert error < 1e-9
    assert solver.A.isSymmetric(1e-14)
    assert solver.reason == "CONVERGED_RTOL"


def test_steady_flux_through_strip_gives_linear_pressure():
    # inflow q_in at x = 0, p = 0 at x = L: the steady pressure q_in/mobility (L - x), which
    # Q1 reproduces exactly; one backward-Euler step with a huge dt reaches it.
    nx, ny, mobility, q_in = 21, 3, 1e-9, 1e-6
    da_p, da_u = problems.create_dmdas(nx, ny)
    flow = FlowMatrices(da_p, da_u, DX, 1e-9, mobility, 1.0)
    solver = ThetaStep(flow, 1e8, 1.0, dirichlet_rows=side_nodes(da_p, "right"))
    q, p = da_p.createGlobalVec(), da_p.createGlobalVec()
    add_side_flux(q, da_p, DX, "left", q_in)
    solver.step(p, q)
    x = owned_nodes(da_p)[0] * DX
    expected = q_in / mobility * ((nx - 1) * DX - x)
    error = np.abs(p.getArray() - nodal(expected)).max() / expected.max()
    print(f"steady linear profile: max error {error:.2e} of {expected.max():.1f} Pa")
    assert error < 1e-8


def test_compression_and_injection_raise_pressure():
    # paper-notes section 2 item 6.  Undrained (no flow), a uniform contraction
    # u^n - u^{n-1} = -e (x, y) gives p = alpha 2e / s exactly.
    alpha, s, e = 0.7, 1e-9, 1e-6
    da_p, da_u = problems.create_dmdas(NX, NY)
    flow = FlowMatrices(da_p, da_u, DX, s, 0.0, alpha)
    solver = ThetaStep(flow, 1e-3, 0.5)
    p = da_p.createGlobalVec()
    u_prev, u_now = da_u.createGlobalVec(), da_u.createGlobalVec()
    i, j = owned_nodes(da_u)
    problems.set_nodal(da_u, u_now, np.stack([-e * (i + 0.5) * DX, -e * (j + 0.5) * DX], -1))
    solver.step(p, None, u_now, u_prev)
    print(f"undrained compression: p = {p.getArray().min():.6f} .. {p.getArray().max():.6f} Pa,"
          f" alpha 2e/s = {2 * alpha * e / s:.6f}")
    np.testing.assert_allclose(p.getArray(), 2 * alpha * e / s, rtol=1e-9)

    # Injection into an impermeable box: 1^T H = 0, so s * integral of dp = dt * rate.
    dt, rate = 1e-2, 1e-7
    flow.update(np.ones(flow.element_shape, bool), mobility=1e-10)
    solver = ThetaStep(flow, dt, 1.0)
    p.zeroEntries()
    q = da_p.createGlobalVec()
    add_point_source(q, da_p, DX, (0.0, 0.0), (0.045, 0.035), rate, "nearest")
    solver.step(p, q)
    one, s_p = flow.S.createVecs()
    one.set(1.0)
    flow.S.mult(p, s_p)
    stored = one.dot(s_p)
    at_source = p.getArray().reshape(NY, NX)[3, 4]
    print(f"injection: stored {stored:.6e} m^2 vs dt*rate {dt * rate:.6e}; "
          f"p at the source {at_source:.1f} Pa, max {p.max()[1]:.1f}")
    assert stored == pytest.approx(dt * rate, rel=1e-9)
    assert at_source == pytest.approx(p.max()[1], rel=1e-12) and at_source > 0


def test_rebuild_after_update_matches_a_fresh_solver():
    flow = build(seed=0)
    rows = side_nodes(flow.da_p, "bottom")
    solver = ThetaStep(flow, 0.05, 0.5, dirichlet_rows=rows, dirichlet_values=1e5)
    p, q, u_now, u_prev = coupled_inputs(flow)
    p0 = p.copy()
    solver.step(p, q, u_now, u_prev)
    nonzeros = solver.A.getInfo()["nz_used"]
    band = flow.element_grid()[1] == 3
    s_new, k_new, a_new = element_fields(seed=3)
    flow.update(band, storage=s_new, mobility=1e3 * k_new, biot=a_new)
    p_updated = p0.copy()
    solver.step(p_updated, q, u_now, u_prev)

    da_p, da_u = problems.create_dmdas(NX, NY)
    fresh = FlowMatrices(da_p, da_u, DX, flow.storage, flow.mobility, flow.biot)
    fresh_solver = ThetaStep(fresh, 0.05, 0.5, dirichlet_rows=rows, dirichlet_values=1e5)
    p_fresh = p0.copy()
    fresh_solver.step(p_fresh, q, u_now, u_prev)
    change = np.abs(p_updated.getArray() - p.getArray()).max()
    error = np.abs(p_updated.getArray() - p_fresh.getArray()).max()
    print(f"after update: p changed by {change:.3e} Pa; updated vs fresh solver {error:.2e} Pa")
    assert change > 1e-3 * np.abs(p.getArray()).max()
    assert error < 1e-8 * np.abs(p_fresh.getArray()).max()
    assert solver.A.getInfo()["nz_used"] == nonzeros

    # a new dt rebuilds the system too
    p_fresh = p_updated.copy()
    solver.set_timestep(0.02)
    solver.step(p_updated, q, u_now, u_prev)
    ThetaStep(fresh, 0.02, 0.5, dirichlet_rows=rows, dirichlet_values=1e5).step(
        p_fresh, q, u_now, u_prev)
    error = np.abs(p_updated.getArray() - p_fresh.getArray()).max()
    print(f"after set_timestep: updated vs fresh solver {error:.2e} Pa")
    assert error < 1e-8 * np.abs(p_fresh.getArray()).max()


@pytest.fixture
def flow_option():
    options = PETSc.Options()
    names = []

    def set_option(name, value):
        options[name] = value
        names.append(name)

    yield set_option
    for name in names:
        options.delValue(name)


def test_diverging_ksp_raises(flow_option):
    flow_option("flow_ksp_max_it", 2)
    with pytest.raises(FlowSolveError, match="DIVERGED_MAX_IT after 2 iterations") as info:
        problems.run_strip(0.5, 4, nx=41)
    print(info.value)


@pytest.mark.parametrize("theta, order", [(1.0, 1), (0.5, 2)])
def test_strip_converges_in_dt_with_the_order_of_theta(theta, order):
    # Against the Fourier series; nx = 401 keeps the spatial error (~1e-6 p0) well below
    # the time error.  The initial profile p0 (1 - x^2/L^2) satisfies the boundary
    # conditions: Crank-Nicolson does not damp the highest modes, so a uniform p0 (a jump
    # at the drained end) would not show its second order.
    errors = [problems.run_strip(theta, n, nx=401)[0] for n in (8, 16, 32)]
    ratios = [errors[k] / errors[k + 1] for k in range(2)]
    print(f"theta={theta}: max error/p0 at dt = T/8, T/16, T/32: "
          + ", ".join(f"{e:.3e}" for e in errors)
          + "; ratios " + ", ".join(f"{r:.3f}" for r in ratios))
    assert ratios[-1] == pytest.approx(2 ** order, rel=0.05)
    assert ratios[0] == pytest.approx(2 ** order, rel=0.05)
    assert errors[-1] < {1: 6e-3, 2: 5e-5}[order]


def run_mpi(n, out, *options):
    command = ["mpirun", "--oversubscribe", "-n", str(n), sys.executable, str(SCRIPT),
               str(out), *options]
    done = subprocess.run(command, env=mpi_env(), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]
    print(done.stdout.strip())
    return done.stdout, np.load(out)


@pytest.mark.slow
@pytest.mark.mpi
def test_mpi_runs_give_the_same_pressures(tmp_path):
    _, serial = run_mpi(1, tmp_path / "n1.npz")
    runs = {f"-n {n}": run_mpi(n, tmp_path / f"n{n}.npz")[1] for n in (2, 3)}
    # the command line wins over the defaults set in code
    stdout, runs["-n 2 gmres"] = run_mpi(2, tmp_path / "gmres.npz", "-flow_ksp_type", "gmres",
                                         "-flow_ksp_rtol", "1e-12")
    assert "KSP gmres/bjacobi rtol 1e-12" in stdout
    for name, run in runs.items():
        for field in serial.files:
            difference = np.abs(run[field] - serial[field]).max() / np.abs(serial[field]).max()
            print(f"{name} {field}: max relative difference to -n 1 {difference:.2e}")
            assert difference < 1e-9


@pytest.mark.mpi
@pytest.mark.parametrize("n", [1, 2, 3])
def test_matrix_free_coupling_equals_the_assembled_one(tmp_path, n):
    # Qt du and Q p of the stencil (compiled loops and their numpy version) against the
    # assembled Qt, heterogeneous alpha, every kind of mirror side, on 1, 2 and 3 ranks; and
    # the flow system's stencil product against the assembled system matrix.
    out = tmp_path / "q1.json"
    command = ["mpirun", "--oversubscribe", "-n", str(n), sys.executable, str(COUPLING_SCRIPT),
               str(out)]
    done = subprocess.run(command, env=mpi_env(), capture_output=True, text=True,
                          cwd=COUPLING_SCRIPT.parent, timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads(out.read_text())
    assert report["size"] == n
    variants = {variant for case in report["results"].values() for variant in case}
    assert "numpy" in variants and ("compiled" in variants) == report["compiled"]
    for mirror, case in report["results"].items():
        for variant, errors in case.items():
            print(f"-n {n} {mirror:28s} {variant:8s} Qt du {errors['divergence']:.1e}  "
                  f"Q p {errors['pressure_force']:.1e}  A x {errors['system_operator']:.1e}")
            assert errors["divergence"] < 1e-14
            assert errors["pressure_force"] < 1e-14
            assert errors["system_operator"] < 1e-14


def test_missing_or_stale_q1_library_is_reported_not_raised(tmp_path):
    # the contract of pdflow.native, as for the OSB kernel (tests/test_kernel.py)
    from pdflow.flow import stencil
    absent = stencil.load(tmp_path / "absent.so")
    assert absent.library is None and not absent.available
    assert "not loadable" in absent.reason and "pip install" in absent.reason
    edited = tmp_path / "q1_kernel.c"
    edited.write_text(stencil.SOURCE_PATH.read_text() + "/* edited */\n")
    stale = stencil.load(stencil.LIBRARY_PATH, source=edited)
    assert stale.library is None and "stale" in stale.reason and "pip install" in stale.reason
    assert stencil.NATIVE.available and stencil.NATIVE.reason is None
    assert stencil.LIBRARY is stencil.NATIVE.library
    # the coupling's loops are typed, and so are the stencil's (operator.py, mg_kernel.c)
    for name in ("q1_divergence", "q1_pressure_force"):
        assert getattr(stencil.LIBRARY, name).argtypes is not None
    from pdflow.flow import operator
    for name in ("mg_apply", "mg_down", "mg_post", "mg_restrict", "mg_interpolate"):
        assert getattr(operator.LIBRARY, name).argtypes is not None
