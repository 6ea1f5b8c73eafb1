"""Bad input: each malformed scene or override exits 2 with one line naming the problem,
no traceback, and no output folder. Good input: --set reaches the resolved scene."""

from pathlib import Path

import pytest

from pdflow.errors import SceneError
from pdflow.scene import builtin_names, load_scene, parse_yaml

BAD = Path(__file__).resolve().parent / "bad_scenes"

CASES = [
    ("negative-modulus.yaml", [], "material.E"),
    ("unknown-key.yaml", [], "did you mean 'material'"),
    ("horizon-below-dx.yaml", [], "grid.m_r = 0.8"),
    ("malformed.yaml", [], "malformed YAML at line"),
    ("dt-above-bound.yaml", [], "above the stable limit"),
    ("elastic-wave", ["grid.dx=-0.001"], "grid.dx = -0.001"),
    ("elastic-wave", ["grid.dxx=0.001"], "did you mean 'dx'"),
    ("elastic-wave", ["material.nu=0.5"], "material.nu = 0.5"),
    ("elastic-wave", ["boundaries.left=glued"], "one of free, symmetry, clamped"),
    ("elastic-wave", ["probes.0.at=[5.0, 0.01]"], "must lie in the domain"),
    ("elastic-wave", ["time.t_end=1e-4"], "output.times[3]"),
    ("elastic-wave", ["grid.dx=0.003"], "not a whole number"),
    ("no-such-scene", [], "neither a file nor a built-in"),
]


def scene_argument(name):
    return str(BAD / name) if name.endswith(".yaml") else name


@pytest.mark.slow
@pytest.mark.parametrize("name, overrides, expected", CASES)
def test_bad_input_exits_2_with_one_line_and_no_output(pdflow, tmp_path, name, overrides,
                                                       expected):
    outdir = tmp_path / "out"
    args = ["run", scene_argument(name), "-o", outdir]
    for text in overrides:
        args += ["--set", text]
    result = pdflow(args)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pdflow: error:"), result.stderr
    assert expected in lines[0]
    assert "Traceback" not in result.stderr
    assert not outdir.exists()


@pytest.mark.mpi
def test_bad_input_under_mpi_exits_2_on_every_rank(pdflow, tmp_path):
    result = pdflow(["run", scene_argument("negative-modulus.yaml"), "-o", tmp_path / "o"],
                    ranks=2)
    assert result.returncode == 2
    assert result.stderr.count("pdflow: error:") == 1


def test_set_overrides_reach_the_resolved_scene():
    scene = load_scene("elastic-wave", ["grid.dx=0.002", "loads.0.value=[2.0e6, 0]",
                                        "output.energy=true"])
    assert scene["grid"]["dx"] == 0.002
    assert scene["loads"][0]["value"] == [2.0e6, 0.0]
    assert scene["output"]["energy"] is True
    assert scene["boundaries"]["top"] == "symmetry"


def test_override_is_validated_like_the_file():
    with pytest.raises(SceneError, match="material.rho = 0"):
        load_scene("elastic-wave", ["material.rho=0"])


def test_yaml_numbers_without_a_signed_exponent_are_floats():
    assert parse_yaml("[1e9, 10.0e9, 2.5e-7, .inf]") == [1e9, 1e10, 2.5e-7, float("inf")]


@pytest.mark.slow
def test_every_builtin_scene_validates_and_shows(pdflow, tmp_path):
    for name in builtin_names():
        load_scene(name)
    shown = pdflow(["show", "elastic-wave", "--set", "grid.m_r=3"])
    assert shown.returncode == 0
    assert parse_yaml(shown.stdout)["grid"]["m_r"] == 3
    (tmp_path / "shown.yaml").write_text(shown.stdout)
    assert load_scene("elastic-wave", ["grid.m_r=3"]) == load_scene(str(tmp_path / "shown.yaml"))
    listed = pdflow(["scenes"])
    assert [line.split()[0] for line in listed.stdout.splitlines()] == builtin_names()
