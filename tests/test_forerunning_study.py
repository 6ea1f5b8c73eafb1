"""The forerunning study's measures (scripts/forerunning_study.py) on made-up runs whose
answers are known: the jump at a join, the grid verdicts and the comparison with a stored
table."""

import csv
import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "forerunning_study.py"


@pytest.fixture(scope="module")
def study():
    spec = importlib.util.spec_from_file_location("forerunning_study", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_join_is_measured_as_the_cracks_step_across_it(study):
    history = {"time": [0.0, 1e-4, 2e-4, 3e-4, 4e-4],
               "crack_length": [0.05, 0.10, 0.12, 0.31, 0.33]}
    events = [{"time": 1.5e-4, "distance_ahead": 0.07, "joined_at": 2.5e-4},
              {"time": 3.5e-4, "distance_ahead": 0.002, "joined_at": None}]
    m = study.event_measures(history, events)
    assert m["largest_jump"] == pytest.approx(0.19)
    assert (m["joins"], m["first_event_time"], m["first_event_ahead"]) == (1, 1.5e-4, 0.07)
    assert (m["far_events"], m["farthest_ahead"]) == (1, 0.07)      # 2 mm is not far


def test_no_events_give_no_jump(study):
    m = study.event_measures({"time": [0.0, 1e-4], "crack_length": [0.05, 0.1]}, [])
    assert (m["joins"], m["largest_jump"], m["first_event_time"]) == (0, None, None)


def _claims(ratio):
    """The same saturated / dry ratio for every measure the study judges."""
    return {m: ratio for m in ("crack_1ms", "crack_0.5ms", "front_1ms", "front_0.5ms")}


def _law(h):
    return 1.4 - 0.1 * (h / 0.005) ** 2


def test_grid_verdicts_extrapolate_the_three_finest_grids(study):
    grids = (0.005, 1 / 300, 1 / 400, 1 / 600)
    ratios = {("v", dx, 1.0): _claims(_law(dx)) for dx in grids}
    ratios[("v", grids[0], 1.0)] = _claims(0.2)            # the coarsest grid is not used
    ratios[("v", grids[-1], 0.5)] = _claims(_law(grids[-1]) + 0.01)
    first, *others = study.grid_verdicts(ratios)
    assert len(others) == 3                                  # the other three measures
    assert first["estimate"].order == pytest.approx(2.0, rel=1e-9)
    assert first["estimate"].limit == pytest.approx(1.4, abs=1e-12)
    assert first["verdict"] == "holds"


def test_a_grid_verdict_is_not_settled_when_dt_moves_the_finest_ratio_across_one(study):
    grids = (1 / 300, 1 / 400, 1 / 600)
    ratios = {("v", dx, 1.0): _claims(1.1 - 10 * dx ** 2) for dx in grids}
    ratios[("v", grids[-1], 0.5)] = _claims(0.95)
    assert {v["verdict"] for v in study.grid_verdicts(ratios)} == {"not settled"}


def test_compare_reports_the_largest_relative_difference(study, tmp_path):
    path = tmp_path / "stored.csv"
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=study.CONVERGENCE_COLUMNS)
        writer.writeheader()
        writer.writerow({"variant": "default", "case": "dry", "dx": 0.005, "dt": 1e-6,
                         "m_r": 2, "crack_0.5ms": 0.8, "crack_1ms": 1.25, "front_0.5ms": 0.8,
                         "front_1ms": 1.3, "events": 2})
    rows = [{"variant": "default", "case": "dry", "dx": 0.005, "dt": 1e-6 * (1 + 1e-12),
             "status": "done", "crack_0.5ms": 0.8, "crack_1ms": 1.3},
            {"variant": "default", "case": "dry", "dx": 0.005, "dt": 5e-7,
             "status": "done", "crack_0.5ms": 9.0, "crack_1ms": 9.0}]     # another dt: unmatched
    _, worst = study.compare_with(path, rows)
    assert worst == pytest.approx(0.04)


def test_event_verdicts_need_every_grid_and_step_to_agree(study):
    def row(dx, events, joins):
        return {"variant": "v", "case": "saturated", "dx": dx, "status": "done",
                "events": events, "far_events": events - 1, "joins": joins,
                "largest_jump": 0.01 * joins or None}
    table = study.event_verdicts([row(0.005, 3, 1), row(0.0025, 5, 0)]).splitlines()[-1]
    assert table == "| v | saturated | 2 | 3-5 | 2-4 | holds | 0-1 | 10-10 | not settled |"


def test_a_verdict_says_when_the_finest_grid_has_no_dt_spread(study):
    grids = (1 / 300, 1 / 400, 1 / 600)
    ratios = {("v", dx, 1.0): _claims(1.1 - 10 * dx ** 2) for dx in grids}
    ratios[("v", grids[0], 0.5)] = _claims(1.2)
    first, *_ = study.grid_verdicts(ratios)
    assert first["verdict"] == "holds (no dt spread at 1.67 mm)"


def test_an_array_task_makes_the_run_the_assembly_reads(study):
    """A task's line must name the grid exactly: 1/600 m printed short is another scene."""
    import argparse
    import shlex
    args = argparse.Namespace(dx=[1 / 600], dt_factors=[1.0], only=["default"], cases=["dry"])
    (line,) = study.task_lines(args)
    words = shlex.split(line)
    assert float(words[words.index("--dx") + 1]) == 1 / 600


def test_a_study_of_case_3_alone_draws_no_ratio_figure(study, tmp_path, monkeypatch):
    """Case 3 has no dry partner: its grids leave the ratio figure of another study alone."""
    figure = tmp_path / "ratio_vs_dx.png"
    figure.write_bytes(b"the figure of the study of cases 1 and 2")
    monkeypatch.setattr("sys.argv", ["forerunning_study.py", "-o", str(tmp_path), "--cases",
                                     "injection", "--only", "default", "--dx", "0.005",
                                     "0.0025", "--read-only"])
    assert study.main() == 0
    assert figure.read_bytes() == b"the figure of the study of cases 1 and 2"
    assert "| default | injection | 0.005 |" in (tmp_path / "study.md").read_text()


def test_recorded_rows_stand_for_the_runs_a_machine_has_lost(study, tmp_path, monkeypatch):
    """A stored table's rows enter the ratios, the figure and --data as the runs would: the
    half step is told from the first by its dt, and the table written again is the stored one."""
    columns = study.CONVERGENCE_COLUMNS
    stored = [("default", "dry", 0.005, 2e-6, 1.30, 0.80), ("default", "saturated", 0.005, 2e-7, 0.65, 0.40),
              ("default", "dry", 0.005, 1e-6, 1.25, 0.81), ("default", "saturated", 0.005, 1e-7, 0.75, 0.42),
              ("default", "dry", 0.0025, 1e-6, 1.28, 0.82), ("default", "saturated", 0.0025, 1e-7, 0.96, 0.50)]
    table = tmp_path / "stored.csv"
    with open(table, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for variant, case, dx, dt, crack, half in stored:
            writer.writerow([variant, case, dx, dt, 2.0, half, crack, half, crack, 3])
    out = tmp_path / "study"
    monkeypatch.setattr("sys.argv", ["forerunning_study.py", "-o", str(out), "--cases", "dry",
                                     "saturated", "--only", "default", "--dx", "0.005", "0.0025",
                                     "--dt-factors", "1", "0.5", "--read-only", "--recorded",
                                     str(table), "--data", str(tmp_path / "again.csv")])
    assert study.main() == 0
    with open(table, newline="") as a, open(tmp_path / "again.csv", newline="") as b:
        assert sorted(csv.reader(a)) == sorted(csv.reader(b))
    text = (out / "study.md").read_text()
    assert "5: 0.500 [0.500, 0.600]" in text        # 0.65 / 1.30 at dt, 0.75 / 1.25 at dt / 2
    assert "2.5: 0.750" in text                     # 0.96 / 1.28; no half step stored there
    assert (out / "ratio_vs_dx.png").stat().st_size > 0


def test_a_table_of_every_measure_gives_the_event_tables_again(study, tmp_path, monkeypatch):
    """--study-data's table read by --recorded stands for the run in the event tables too."""
    row = {c: "" for c in study.COLUMNS}
    row.update(variant="default", case="saturated", dx=0.005, dt=2e-7, dt_factor=1.0, m_r=2.0,
               status="done", events=7, edge_damage=0, far_events=4, farthest_ahead=0.123,
               joins=5, largest_jump=0.0425, first_event_time=3.25e-5, first_event_ahead=0.0175,
               mean_tip_speed=812.0, max_pressure_ahead=2.5e5, wall_time=60.0,
               **{f"{m}_{t * 1e3:g}ms": 0.4 for m in ("crack", "front") for t in study.TIMES})
    table = tmp_path / "stored.csv"
    study.write_csv(table, [row], study.COLUMNS)
    out = tmp_path / "study"
    monkeypatch.setattr("sys.argv", ["forerunning_study.py", "-o", str(out), "--cases",
                                     "saturated", "--only", "default", "--read-only",
                                     "--recorded", str(table), "--study-data",
                                     str(tmp_path / "again.csv")])
    assert study.main() == 0
    text = (out / "study.md").read_text()
    assert "| default | saturated | 5 | 1 | 7 | 4 | 123 | 5 | 42.5 | 32.5 | 17.5 |" in text
    assert "| default | saturated | 1 | 7-7 | 4-4 | holds | 5-5 | 42.5-42.5 | holds |" in text
    again = study.read_recorded(tmp_path / "again.csv")
    assert [(r["first_event_time"], r["joins"], r["status"]) for r in again] == \
        [(3.25e-5, 5, "recorded in full")]
