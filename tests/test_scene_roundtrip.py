"""show writes what the loader reads: every built-in scene shown, loaded and shown again is
the same text with the same hash; a run's scene.yaml runs again as it is; a scene written in
the complete form of earlier runs (unset fields as .nan, -.inf, null) loads too."""

import pytest

from conftest import read_history, read_summary
from pdflow import cli
from pdflow.errors import SceneError
from pdflow.io.checkpoint import scene_hash
from pdflow.scene import builtin_names, dump_scene, load_scene
from pdflow.scene.yaml_io import complete_text


def shown_and_loaded(text, tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    return load_scene(str(path))


def shown(capsys, scene):
    """What ``python -m pdflow show SCENE`` prints (run in this process)."""
    assert cli.main(["show", str(scene)]) == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("name", builtin_names())
def test_show_load_show_gives_the_same_text_and_hash(name, tmp_path, capsys):
    scene = load_scene(name)
    text = shown(capsys, name)
    assert text == dump_scene(scene)
    (tmp_path / "my.yaml").write_text(text)
    assert shown(capsys, tmp_path / "my.yaml") == text
    assert scene_hash(load_scene(str(tmp_path / "my.yaml"))) == scene_hash(scene)


@pytest.mark.parametrize("name", builtin_names())
def test_the_complete_form_of_earlier_runs_loads_to_the_same_hash(name, tmp_path):
    scene = load_scene(name)
    assert scene_hash(shown_and_loaded(complete_text(scene), tmp_path)) == scene_hash(scene)


def test_show_leaves_out_the_unset_fields_and_only_those():
    text = dump_scene(load_scene("forerunning-saturated"))
    for unset in ("storage_value", "preconditioner", "min_pressure", ".nan", ".inf", "null\n  "):
        assert unset not in text, unset
    assert "initial_pressure: 0.0" in text and "sources: []" in text
    elastic = dump_scene(load_scene("elastic-wave"))
    assert "from:" not in elastic and "to:" not in elastic and "ramp: 0.0" in elastic


@pytest.mark.parametrize("override, message", [
    ("loads.0.from=.inf", "loads[0].from = inf: must be a finite number"),
    ("loads.0.to=-.inf", "loads[0].to = -inf: must be a finite number"),
    ("material.E=.nan", "material.E = nan: must be a finite number"),
    ("boundaries.left=null", "boundaries.left = None: must be one of"),
])
def test_only_a_fields_own_unset_default_is_accepted(override, message):
    with pytest.raises(SceneError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_scene("elastic-wave", [override])


def test_a_written_unset_default_reads_as_unset():
    scene = load_scene("forerunning-saturated", ["flow.storage_value=.nan",
                                                 "flow.preconditioner=null",
                                                 "flow.min_pressure=-.inf"])
    assert scene_hash(scene) == scene_hash(load_scene("forerunning-saturated"))


TINY_SATURATED = ["--set", "grid.dx=0.01", "--set", "time.dt=auto", "--set", "time.t_end=2e-5",
                  "--set", "output.times=[2e-5]", "--set", "output.damage_map_times=[]",
                  "--set", "output.pressure_map_times=[]", "--set", "output.history_every=2"]


def test_a_run_runs_again_from_its_scene_yaml(pdflow, tmp_path):
    first, second = tmp_path / "first", tmp_path / "second"
    result = pdflow(["run", "forerunning-saturated", "-o", first, *TINY_SATURATED])
    assert result.returncode == 0, result.stderr
    again = pdflow(["run", first / "scene.yaml", "-o", second])
    assert again.returncode == 0, again.stderr
    assert read_summary(second)["scene_sha256"] == read_summary(first)["scene_sha256"]
    assert (second / "scene.yaml").read_text() == (first / "scene.yaml").read_text()
    a, b = read_history(first), read_history(second)
    assert list(a) == list(b) and len(a["time"]) > 3 and a["time"][-1] > 1.9e-5
    for column in a:
        assert (a[column] == b[column]).all(), column


def test_a_field_added_with_the_earlier_behaviour_as_default_keeps_earlier_hashes():
    """flow.cavitation and flow.coupling_gamma came after runs and checkpoints of the
    saturated scenes were made: at their defaults (split and 1/2, what those runs did) the
    hash is that of the scene without the fields, so they are read again and continued;
    either set otherwise makes a new scene."""
    import copy
    import hashlib
    scene = load_scene("kgd-transition")
    assert (scene["flow"]["cavitation"], scene["flow"]["coupling_gamma"]) == ("split", 0.5)
    before = copy.deepcopy(scene)
    del before["flow"]["cavitation"], before["flow"]["coupling_gamma"]
    earlier = hashlib.sha256(complete_text(before).encode("utf-8")).hexdigest()
    assert scene_hash(scene) == earlier
    assert scene["flow"]["cavitation"] == "split"          # the scene itself untouched
    for change in ("flow.cavitation=complementarity",
                   "flow.coupling_gamma=0.6", "flow.coupling_step=implicit"):
        other = load_scene("kgd-transition", [change] + (
            ["flow.coupling_step=implicit"] if "gamma" in change else []))
        assert scene_hash(other) != earlier, change
