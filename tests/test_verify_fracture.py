"""The fracture verification scenes, coarse (dx = 1 cm), as tests: each quantity's error
against its exact solution is the one the convergence study measured at that grid
(docs/verification.md, `python scripts/verify_fracture.py`), to a point of percentage. At
this grid the errors are large (delta is 40 % of the crack's half-length); what the test
holds is that they do not move, and the convergence study shows them shrink with dx."""

import numpy as np
import pytest

from pdflow.scene import load_scene
from pdflow.verification import fracture
from pdflow.verification.runs import run_pdflow

COARSE = ["grid.dx=0.01"]

#: relative errors at dx = 1 cm, from the convergence study
EXPECTED = {
    "sneddon": {"opening at x = dx/2": 0.0376, "crack volume": 0.1488},
    "griffith": {"load at the first broken bond": 0.4617, "load at growth by delta": 0.5306},
    "griffith-tension": {"load at the first broken bond": -0.0417,
                         "load at growth by delta": 0.4380},
    # under the scene's implicit coupling step (the staggered step's: docs/performance.md)
    "kgd": {"half-length (broken bonds)": 0.3999, "open length (w > w(0)/10)": 0.0175,
            "inlet opening": -0.0149, "inlet net pressure": -0.0564,
            "crack volume / injected": 0.0210},
}
TOLERANCE = 0.01
#: the tension run also logs its tip bonds (one run for both tests)
EXTRA = {"griffith-tension": ["output.tip_bonds=4"]}


@pytest.fixture(scope="module")
def coarse_run(tmp_path_factory):
    """Each scene's coarse run on 2 ranks, made once: (run, resolved scene)."""
    made = {}

    def run_of(name):
        if name not in made:
            overrides = COARSE + EXTRA.get(name, [])
            run = run_pdflow(tmp_path_factory.mktemp(name), name, overrides, timeout=1800,
                             ranks=2)
            assert run.returncode == 0, run.stderr
            made[name] = (run, load_scene(name, overrides))
        return made[name]
    return run_of


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("name", list(EXPECTED))
def test_coarse_verification_errors_are_those_of_the_convergence_study(name, coarse_run):
    run, scene = coarse_run(name)
    rows = fracture.MEASURES[name](run, scene)
    errors = {r["quantity"]: r["error"] for r in rows}
    assert set(errors) == set(EXPECTED[name])
    for quantity, expected in EXPECTED[name].items():
        assert errors[quantity] == pytest.approx(expected, abs=TOLERANCE), quantity


def test_kgd_scene_is_viscosity_dominated_and_quasi_static():
    """The dimensionless toughness well below 1 (the M-vertex applies) and the similarity
    solution's tip speed far below the Rayleigh speed at every output time."""
    from pdflow.analysis.fracture_exact import rayleigh_speed
    scene = load_scene("kgd")
    assert fracture.kgd_toughness(scene) == pytest.approx(0.169, abs=0.001)
    m = scene["material"]
    c_R = rayleigh_speed(m["E"], m["nu"], m["rho"])
    for t in scene["output"]["times"]:
        assert fracture.kgd_exact(scene, t, scene["grid"]["dx"])["tip_speed"] < 0.01 * c_R
    # the half-length at the end is 40 dx and a tenth of the body's width
    l_end = fracture.kgd_exact(scene, scene["time"]["t_end"], 0.0025)["l"]
    assert l_end / scene["grid"]["dx"] == pytest.approx(40.0, rel=0.01)
    assert l_end < 0.25 * scene["domain"]["width"]


def test_kgd_toughness_scene_is_toughness_dominated_and_sized_for_the_k_vertex():
    """K >= 4 (Detournay's toughness-dominated side); the K-vertex's crack at the end below a
    fifth of the body's half-width, the initial crack at most 0.1 l(t_end), the tip far below
    the Rayleigh speed, and the vertex's pressure what K_Ic / sqrt(pi l) gives by hand
    (4.258 MPa m^0.5 / sqrt(pi 0.1930 m) = 5.469 MPa)."""
    from pdflow.analysis.fracture_exact import rayleigh_speed
    scene = load_scene("kgd-toughness")
    assert fracture.kgd_toughness(scene) == pytest.approx(4.137, abs=0.001)
    t_end, dx = scene["time"]["t_end"], scene["grid"]["dx"]
    vertex = fracture.kgd_toughness_exact(scene, t_end, dx)
    assert vertex["l"] == pytest.approx(0.1930, rel=1e-3)
    assert vertex["p0"] == pytest.approx(5.4686e6, rel=1e-3)
    assert vertex["l"] < 0.2 * scene["domain"]["width"]
    assert fracture.initial_half_length(scene) <= 0.1 * vertex["l"]
    m = scene["material"]
    # l ~ t^(2/3): the tip speed at the initial crack's length is the largest of the run
    start = t_end * (fracture.initial_half_length(scene) / vertex["l"]) ** 1.5
    speed = 2.0 / 3.0 * fracture.initial_half_length(scene) / start
    assert speed < 0.1 * rayleigh_speed(m["E"], m["nu"], m["rho"])
    # the scene's reference is the solution at its K, from which the vertex is this far
    exact = fracture.kgd_mk_exact(scene, t_end, dx)
    assert vertex["l"] / exact["l"] - 1.0 == pytest.approx(0.0096, abs=5e-4)
    assert vertex["p"] / exact["p0"] - 1.0 == pytest.approx(-0.0307, abs=5e-4)


def test_kgd_transition_scene_lies_between_the_vertices():
    """K = 2 (between Detournay's bounds 1 and 4), l(t_end) = gamma L with gamma(2) = 0.52397
    and L = (E' Q0^3 t^4 / mu')^(1/6) = (1.0667e10 6.4e-8 5.0625e-8 / 0.012)^(1/6) = 0.37719 m,
    below a fifth of the body's half-width, the initial crack at most 0.1 l; each vertex misses
    l, w(0) and p(0) by 10 % or more, so the scene tells the solution from either."""
    scene = load_scene("kgd-transition")
    assert fracture.kgd_toughness(scene) == pytest.approx(2.0, abs=1e-3)
    t_end, dx = scene["time"]["t_end"], scene["grid"]["dx"]
    solution = fracture.kgd_mk_exact(scene, t_end, dx)
    assert solution["l"] == pytest.approx(0.52397 * 0.37719, rel=1e-4)
    assert solution["l"] < 0.2 * scene["domain"]["width"]
    assert fracture.initial_half_length(scene) <= 0.1 * solution["l"]
    for vertex in (fracture.kgd_exact, fracture.kgd_toughness_exact):
        other = vertex(scene, t_end, dx)
        for key in ("l", "w0", "p0"):
            assert abs(other[key] / solution[key] - 1.0) > 0.1, (vertex.__name__, key)


def test_effective_toughness_inverts_the_similarity_length():
    """kgd-transition (K = 2): its own length gives 1; the length of the K = 3 solution,
    gamma(3) / gamma(2) = 0.43427 / 0.52397, gives 1.5; kgd's K = 0.17 has no MK solution."""
    from pdflow.analysis.kgd_mk import kgd_mk_similarity
    scene = load_scene("kgd-transition")
    K = fracture.kgd_toughness(scene)
    assert fracture.kgd_effective_toughness(scene, 1.0) == pytest.approx(1.0, abs=1e-4)
    ratio = kgd_mk_similarity(1.5 * K)["gamma"] / kgd_mk_similarity(K)["gamma"]
    assert ratio == pytest.approx(0.43427 / 0.52397, rel=1e-4)
    assert fracture.kgd_effective_toughness(scene, ratio) == pytest.approx(1.5, abs=1e-4)
    assert np.isnan(fracture.kgd_effective_toughness(load_scene("kgd"), 0.8))


def test_each_kgd_scene_opens_as_its_reference():
    """The opening profile of the reference: the M-vertex's for kgd, the MK solution's for the
    tough scenes, w(0) theirs and zero beyond the tip."""
    for name in ("kgd", "kgd-transition", "kgd-toughness"):
        scene = load_scene(name)
        t = scene["time"]["t_end"]
        solution = fracture.kgd_vertex(scene)[1](scene, t, 0.0)
        w = fracture.kgd_exact_opening(scene, np.array([0.0, 1.01 * solution["l"]]), t)
        assert w[0] == pytest.approx(solution["w0"], rel=1e-12), name
        assert w[1] == 0.0, name


@pytest.mark.slow
@pytest.mark.mpi
def test_the_tension_crack_is_trapped_by_its_next_column_not_by_the_measure(coarse_run,
                                                                             tmp_path):
    """griffith-tension at 1 cm, m_r = 2: the tip column's shortest bond breaks near LEFM's
    load (0.958 p_c), the next column's bonds all at once at 1.433 p_c, its shortest with
    its longest: the growth load is the lattice's, not the share threshold's. The bond log
    is the same on 3 ranks (a rank boundary through the tip columns) as on 2, and the load
    at which the first column past the initial crack counts as cracked is the one at which
    the crack observer saw the crack grow."""
    run, scene = coarse_run("griffith-tension")
    rows = fracture.tip_column_loads(run, scene)
    assert [r["bonds"] for r in rows] == [5, 5, 5, 5]
    tip, following = rows[0], rows[1]
    assert tip["cracked"] == 0.0          # the initial cut's diagonals are 62.5 % of its share
    assert tip["shortest"] == pytest.approx(0.958, abs=0.002)
    assert tip["last"] == pytest.approx(1.025, abs=0.002)
    assert following["shortest"] == following["last"] == following["cracked"]
    assert following["shortest"] == pytest.approx(1.433, abs=0.002)
    h = run.history()
    grown = np.flatnonzero(h["crack_length"] > h["crack_length"][0] + 1e-12)[0]
    p_c = fracture.griffith_exact(scene)
    # history.csv holds the time to 12 digits, the summary's log to 17
    assert fracture.griffith_load(scene, h["time"][grown]) / p_c == \
        pytest.approx(following["cracked"], rel=1e-9)
    three = run_pdflow(tmp_path / "three", "griffith-tension",
                       COARSE + EXTRA["griffith-tension"], timeout=1800, ranks=3)
    assert three.returncode == 0, three.stderr
    assert three.summary()["results"]["tip_bonds"] == run.summary()["results"]["tip_bonds"]
