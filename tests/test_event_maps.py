"""Damage maps taken at the forerunning events (pdflow/observers/event_maps.py)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests import mpi_event_maps as job

REPO = Path(__file__).resolve().parents[1]
RANKS = {"n1": ["-n", "1"], "n2": ["-n", "2"], "n3": ["--oversubscribe", "-n", "3"]}


def run_job(out, options):
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    result = subprocess.run(["mpirun", *options, sys.executable,
                             str(REPO / "tests" / "mpi_event_maps.py"), str(out)],
                            env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    return np.load(out / "damage_event_maps.npz")


@pytest.mark.mpi
def test_event_maps_hold_the_whole_field_at_each_event_on_1_2_and_3_ranks(tmp_path):
    found = {}
    for label, options in RANKS.items():
        (tmp_path / label).mkdir()
        found[label] = run_job(tmp_path / label, options)
    maps = found["n1"]
    assert (tmp_path / "n1" / "damage_event_maps.png").exists()
    np.testing.assert_array_equal(maps["time"], [2e-4, 3e-4])
    np.testing.assert_array_equal(maps["zone_start"], [0.25, 0.3])
    ny, nx = maps["y"].size, maps["x"].size
    assert (ny, nx) == (40, 50)
    j, i = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    for k, t in enumerate(maps["time"]):
        np.testing.assert_array_equal(maps["damage"][k], job.known_damage(i, j, t))
    for label in ("n2", "n3"):
        for key in maps.files:
            np.testing.assert_array_equal(found[label][key], maps[key])


def test_events_found_at_one_step_share_a_panel_with_all_their_zones():
    from pdflow.observers.event_maps import EventMaps, panels
    maps = EventMaps.__new__(EventMaps)
    maps.x, maps.y = np.arange(3.0), np.arange(2.0)
    first, second = np.zeros((2, 3)), np.ones((2, 3))
    event = {"tip": 0.2, "zone_end": 0.0}
    maps.kept = [(0.1, 2e-4, dict(event, zone_start=0.3, zone_end=0.32), second),
                 (0.05, 1e-4, dict(event, zone_start=0.25, zone_end=0.26), first),
                 (0.2, 2e-4, dict(event, zone_start=0.4, zone_end=0.43), second)]
    shown = panels(maps.record())
    assert [t for t, _, _, _ in shown] == [1e-4, 2e-4]
    np.testing.assert_array_equal(shown[0][1], first)
    np.testing.assert_array_equal(shown[1][1], second)
    assert shown[1][3] == [(0.3, 0.32), (0.4, 0.43)]


def test_an_event_window_reaches_a_far_zone_while_keeping_the_tip():
    from pdflow.observers.field_maps import tip_window
    assert tip_window(0.5, 2.0) == pytest.approx((0.34, 1.14))          # a fifth behind
    assert tip_window(0.2, 2.0, reach=0.9) == pytest.approx((0.14, 0.94))   # zone end + 0.04
    assert tip_window(0.2, 2.0, reach=1.5) == pytest.approx((0.16, 0.96))   # tip 0.04 inside
    assert tip_window(1.9, 2.0, reach=2.0) == pytest.approx((1.2, 2.0))     # clipped to the body
