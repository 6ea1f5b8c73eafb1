"""The fracture verification scenes, coarse (dx = 1 cm), as tests: each quantity's error
against its exact solution is the one the convergence study measured at that grid
(docs/verification.md, `python scripts/verify_fracture.py`), to a point of percentage. At
this grid the errors are large (delta is 40 % of the crack's half-length); what the test
holds is that they do not move, and the convergence study shows them shrink with dx."""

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
    "kgd": {"half-length (broken bonds)": 0.2997, "open length (w > w(0)/10)": 0.0174,
            "inlet opening": -0.0155, "inlet net pressure": -0.0608,
            "crack volume / injected": 0.0218},
}
TOLERANCE = 0.01


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("name", list(EXPECTED))
def test_coarse_verification_errors_are_those_of_the_convergence_study(name, tmp_path):
    run = run_pdflow(tmp_path / name, name, COARSE, timeout=1800, ranks=2)
    assert run.returncode == 0, run.stderr
    rows = fracture.MEASURES[name](run, load_scene(name, COARSE))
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
