"""A study reads a finished run again instead of repeating it (pdflow.verification.runs):
the same scene, or with ``observers_may_differ`` one whose outputs differ only in what
observers write, never one whose solution or history could differ."""

import json

import pytest

from pdflow.io.checkpoint import scene_hash
from pdflow.scene import load_scene
from pdflow.scene.yaml_io import complete_text
from pdflow.verification.runs import finished_run

STUDY = ["grid.dx=0.01", "output.times=[1e-3]", "output.damage_map_times=[]",
         "output.pressure_map_times=[]"]


def finished(tmp_path, overrides):
    """A run folder holding a finished run of forerunning-saturated under ``overrides``."""
    scene = load_scene("forerunning-saturated", overrides)
    (tmp_path / "scene.yaml").write_text(complete_text(scene))
    (tmp_path / "summary.json").write_text(json.dumps(
        {"status": "done", "scene_sha256": scene_hash(scene), "wall_time": 1.0}))
    return tmp_path


def test_the_same_scene_is_found_either_way(tmp_path):
    out = finished(tmp_path, STUDY)
    wanted = load_scene("forerunning-saturated", STUDY)
    assert finished_run(out, wanted) is not None
    assert finished_run(out, wanted, observers_may_differ=True) is not None


def test_a_run_that_checkpointed_is_taken_either_way(tmp_path):
    """A checkpoint is written beside the run and changes none of its outputs."""
    out = finished(tmp_path, STUDY + ["output.checkpoint_every=2000"])
    wanted = load_scene("forerunning-saturated", STUDY)
    assert finished_run(out, wanted) is not None
    assert finished_run(out, wanted, observers_may_differ=True) is not None
    assert finished_run(out, load_scene("forerunning-saturated", STUDY + [
        "output.checkpoint_every=10"])) is not None


def test_a_run_with_richer_observers_is_taken_only_when_allowed(tmp_path):
    out = finished(tmp_path, STUDY + [
        "output.damage_map_times=[4e-5,1e-3]", "output.pressure_map_times=[2.5e-4]",
        "output.times=[4e-5,2.5e-4,1e-3]", "output.progress_every=60", "output.check_every=50"])
    wanted = load_scene("forerunning-saturated", STUDY)
    assert finished_run(out, wanted) is None
    assert finished_run(out, wanted, observers_may_differ=True) is not None


@pytest.mark.parametrize("written", [
    ["output.history_every=10"],          # other history rows: other measures
    ["output.times=[5e-4]"],              # another last field output
    ["time.dt=5e-8"],                     # another solution
    ["flow.min_pressure=-1e5"],
])
def test_a_run_that_could_differ_is_never_taken(tmp_path, written):
    out = finished(tmp_path, STUDY + written)
    wanted = load_scene("forerunning-saturated", STUDY)
    assert finished_run(out, wanted, observers_may_differ=True) is None


def test_an_unfinished_run_is_not_taken(tmp_path):
    out = finished(tmp_path, STUDY)
    summary = json.loads((out / "summary.json").read_text())
    (out / "summary.json").write_text(json.dumps(dict(summary, status="unstable")))
    wanted = load_scene("forerunning-saturated", STUDY)
    assert finished_run(out, wanted, observers_may_differ=True) is None
