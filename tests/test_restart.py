"""Checkpoint and restart: a run killed (SIGKILL) after a checkpoint and continued with
--restart ends as the uninterrupted run (bit for bit at the same MPI size, dry or saturated
with fracture; to round-off at another), a stop signal leaves a checkpoint and readable
outputs (exit 4), and a checkpoint of another scene is refused (exit 2)."""

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import h5py
import meshio
import numpy as np
import pytest

from conftest import ROOT, mpi_env
from pdflow.io.fields import read_field
from pdflow.scene import load_scene

# dt = 0.81 of the stable bound, given rather than auto so that the steps below stay put
DRY = ["forerunning-dry", "--set", "grid.dx=0.005", "--set", "time.dt=1.6e-6",
       "--set", "time.t_end=2e-4", "--set", "output.history_every=5",
       # 125 steps; outputs at steps 30, 70, 100 and 125
       "--set", "output.times=[4.8e-5,1.12e-4,1.6e-4,2e-4]"]
CONSOLIDATION = ["consolidation", "--set", "time.t_end=0.004",
                 "--set", "output.times=[0.001,0.002,0.003,0.004]",
                 # a solve far below the tolerance compared: the block-Jacobi iterates of
                 # one and two ranks differ by the KSP tolerance, not by round-off
                 "-flow_ksp_rtol", "1e-13"]


def start(args, ranks, log):
    """``mpirun -n ranks python -m pdflow ARGS`` in a session of its own, not waited for."""
    command = ["mpirun", "--oversubscribe", "-n", str(ranks), sys.executable, "-m", "pdflow",
               *map(str, args)]
    with open(log, "w") as stream:
        return subprocess.Popen(command, stdout=stream, stderr=subprocess.STDOUT,
                                env=mpi_env(), cwd=ROOT, start_new_session=True)


def session_members(session):
    """Processes of a session: mpirun (its leader) and the ranks, which mpirun puts in
    process groups of their own."""
    members = []
    for entry in os.listdir("/proc"):
        try:
            with open(f"/proc/{entry}/stat") as f:
                stat = f.read()
        except (OSError, ValueError):
            continue
        # after "pid (comm) ": state, ppid, pgrp, session, ...
        if int(stat[stat.rindex(")") + 2:].split()[3]) == session:
            members.append(int(entry))
    return members


def ranks_of(run):
    return [pid for pid in session_members(run.pid) if pid != run.pid]


def kill_hard(run):
    """SIGKILL to mpirun and every rank (killing mpirun alone would orphan the ranks)."""
    for pid in session_members(run.pid):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    run.wait(timeout=60)


def wait_until(condition, run, what, timeout=120.0):
    deadline = time.monotonic() + timeout
    while not condition():
        assert run.poll() is None, f"the run ended before {what}"
        assert time.monotonic() < deadline, f"no {what} after {timeout} s"
        time.sleep(0.01)


def outputs_listed(outdir):
    """Field outputs the XDMF sidecar (replaced atomically after each) points at."""
    try:
        return (outdir / "fields.xdmf").read_text().count("<Time ")
    except FileNotFoundError:
        return 0


def checkpoint_attrs(outdir):
    with h5py.File(outdir / "checkpoint.h5", "r") as f:
        return dict(f.attrs)


def history_rows(outdir):
    with open(outdir / "history.csv") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def output_times(outdir):
    with h5py.File(outdir / "fields.h5", "r") as f:
        return f["times"][()]


def kill_after_checkpoint(args, ranks, outdir, log, after_outputs=0):
    """Run, wait for the first checkpoint (and ``after_outputs`` field outputs), SIGKILL."""
    run = start(["run", *args, "-o", outdir], ranks, log)
    wait_until(lambda: (outdir / "checkpoint.h5").exists()
               and outputs_listed(outdir) >= after_outputs, run, "a checkpoint")
    kill_hard(run)
    assert run.returncode == -signal.SIGKILL
    return checkpoint_attrs(outdir)


@pytest.mark.slow
@pytest.mark.mpi
def test_dry_fracture_killed_after_a_checkpoint_continues_bit_for_bit(pdflow, tmp_path):
    args = DRY + ["--set", "output.checkpoint_every=65"]
    reference, killed = tmp_path / "reference", tmp_path / "killed"
    result = pdflow(["run", *args, "-o", reference], ranks=2)
    assert result.returncode == 0, result.stderr
    # killed once the output of step 70 is written, after the (only) checkpoint, of step 65
    attrs = kill_after_checkpoint(args, 2, killed, tmp_path / "killed.log", after_outputs=2)
    assert (attrs["step"], attrs["outputs"], attrs["mpi_size"]) == (65, 1, 2)
    assert outputs_listed(killed) >= 2          # outputs past the checkpoint, to drop

    result = pdflow(["run", *args, "-o", killed, "--restart"], ranks=2)
    assert result.returncode == 0, result.stderr
    assert "continuing from" in result.stdout and "step 65," in result.stdout
    times = output_times(reference)
    assert times.size == 4 and np.array_equal(output_times(killed), times)
    for k in range(times.size):
        for name in ("displacement", "damage"):
            expected = read_field(reference / "fields.h5", name, k)
            assert np.array_equal(read_field(killed / "fields.h5", name, k), expected), (name, k)
    assert read_field(reference / "fields.h5", "damage", 3).max() > 0.3    # it did crack
    history = (reference / "history.csv").read_text()
    assert (killed / "history.csv").read_text() == history
    assert len(history.splitlines()) == 1 + 26       # steps 0, 5, ..., 125
    assert (killed / "fields.xdmf").read_text() == (reference / "fields.xdmf").read_text()
    ends = [json.loads((d / "summary.json").read_text()) for d in (reference, killed)]
    assert ends[1]["restarted_from"]["step"] == 65 and ends[1]["steps"] == 125
    for key in ("crack_length_final", "forerunning_events", "mean_tip_speed"):
        assert ends[1]["results"][key] == ends[0]["results"][key], key


@pytest.mark.slow
@pytest.mark.mpi
def test_coupled_column_killed_on_two_ranks_continues_on_one(pdflow, tmp_path):
    args = CONSOLIDATION + ["--set", "output.checkpoint_every=300"]
    reference, killed = tmp_path / "reference", tmp_path / "killed"
    result = pdflow(["run", *args, "-o", reference], ranks=2)
    assert result.returncode == 0, result.stderr
    attrs = kill_after_checkpoint(args, 2, killed, tmp_path / "killed.log")
    assert (attrs["step"], attrs["outputs"], attrs["mpi_size"]) == (300, 1, 2)

    result = pdflow(["run", *args, "-o", killed, "--restart"], ranks=1)
    assert result.returncode == 0, result.stderr
    assert json.loads((killed / "summary.json").read_text())["mpi_size"] == 1
    assert np.array_equal(output_times(killed), output_times(reference))
    for name in ("displacement", "pressure"):
        expected = read_field(reference / "fields.h5", name, 3)
        difference = np.abs(read_field(killed / "fields.h5", name, 3) - expected).max()
        assert difference <= 1e-9 * np.abs(expected).max(), (name, difference)
        assert np.abs(expected).max() > 0.0
    columns, rows = history_rows(killed)
    _, expected = history_rows(reference)
    assert rows.shape == expected.shape == (201, 9)       # every 4th of 800 steps
    assert columns[3:] == ["volume_injected", "volume_stored", "volume_skeleton",
                           "volume_out", "volume_residual", "flow_iterations"]
    assert np.array_equal(rows[:, 0], expected[:, 0])
    before = expected[:, 0] < attrs["time"]
    assert np.array_equal(rows[before], expected[before])  # kept from the checkpoint
    # the probes to round-off; the KSP iterations may differ (block Jacobi has a block a rank)
    scale = np.abs(expected[:, 1:3]).max(axis=0)
    assert (np.abs(rows[:, 1:3] - expected[:, 1:3]).max(axis=0) <= 1e-9 * scale).all()
    # the fluid volumes carried across the restart (the ledger's sums) to the same measure
    volumes = np.abs(expected[:, 3:7]).max()
    assert volumes > 0.0
    assert np.abs(rows[:, 3:8] - expected[:, 3:8]).max() <= 1e-9 * volumes


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("preconditioner", ["bjacobi", "mg"])
def test_saturated_fracture_restarts_bit_for_bit_with_its_flow_matrices(pdflow, tmp_path,
                                                                       preconditioner):
    """Damage has changed the flow coefficients and matrices (updated every 10 steps) before
    the checkpoint of step 240, and the update of step 240, the first after the restart,
    reads the crack opening from the solid's halo: all of it must come back exactly, and
    so must what the solver reads out of the rebuilt matrix (stencil weights, and the
    multigrid's coarse operators)."""
    args = ["forerunning-saturated", "--set", f"flow.solver.pc_type={preconditioner}",
            "--set", "grid.dx=0.005", "--set", "time.dt=auto",
            "--set", "time.t_end=1e-4", "--set", "output.times=[5e-5,1e-4]",
            "--set", "output.damage_map_times=[]", "--set", "output.pressure_map_times=[]",
            "--set", "output.checkpoint_every=240"]
    reference, killed = tmp_path / "reference", tmp_path / "killed"
    result = pdflow(["run", *args, "-o", reference], ranks=2)
    assert result.returncode == 0, result.stderr
    attrs = kill_after_checkpoint(args, 2, killed, tmp_path / "killed.log")
    assert attrs["step"] == 240
    with h5py.File(killed / "checkpoint.h5", "r") as f:
        assert (f["elements/mobility"][()] != f["elements/mobility"][0]).any()   # changed

    result = pdflow(["run", *args, "-o", killed, "--restart"], ranks=2)
    assert result.returncode == 0, result.stderr
    for name in ("displacement", "damage", "pressure"):
        expected = read_field(reference / "fields.h5", name, 1)
        assert np.array_equal(read_field(killed / "fields.h5", name, 1), expected), name
    assert (killed / "history.csv").read_text() == (reference / "history.csv").read_text()


@pytest.mark.slow
@pytest.mark.mpi
def test_sigterm_to_one_rank_stops_the_run_with_a_checkpoint(tmp_path):
    outdir = tmp_path / "out"
    # 625 steps, so that the signal comes well before the end
    run = start(["run", *DRY, "--set", "time.t_end=1e-3", "-o", outdir], 2, tmp_path / "run.log")
    wait_until(lambda: outputs_listed(outdir) >= 1, run, "a field output")
    os.kill(max(ranks_of(run)), signal.SIGTERM)      # the other rank learns of it by MPI
    assert run.wait(timeout=60) == 4
    log = (tmp_path / "run.log").read_text()
    assert "pdflow: interrupted by SIGTERM at step" in log and "--restart" in log

    attrs = checkpoint_attrs(outdir)
    summary = json.loads((outdir / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["steps"] == attrs["step"]
    assert 30 < attrs["step"] < 625 and attrs["time"] > 0.0
    assert attrs["time"] == attrs["step"] * summary["dt"]
    columns, rows = history_rows(outdir)
    assert columns == ["time", "volume_crack", "crack_mouth_opening", "crack_open_length",
                       "crack_length", "damage_front", "tip_speed", "broken_bonds"]
    assert len(rows) == (attrs["step"] - 1) // 5 + 1      # steps 0, 5, ... before the stop
    assert rows[-1, 0] < attrs["time"]
    reader = meshio.xdmf.TimeSeriesReader(str(outdir / "fields.xdmf"))
    reader.read_points_cells()
    assert reader.num_steps == attrs["outputs"] >= 1
    t, point_data, _ = reader.read_data(0)
    assert t > 0.0 and point_data["damage"].max() > 0.0


@pytest.mark.slow
@pytest.mark.mpi
def test_restart_of_another_scene_is_refused_in_one_line(pdflow, tmp_path):
    short = DRY + ["--set", "time.t_end=2e-3", "--set", "output.times=[]",
                   "--set", "output.checkpoint_every=5"]
    kill_after_checkpoint(short, 1, tmp_path, tmp_path / "killed.log")
    history = (tmp_path / "history.csv").read_text()

    result = pdflow(["run", *short, "--set", "fracture.G_c=2.0", "-o", tmp_path, "--restart"])
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "was written for another scene" in lines[0], result.stderr
    assert (tmp_path / "history.csv").read_text() == history     # nothing was touched

    result = pdflow(["run", *short, "-o", tmp_path / "empty", "--restart"])
    assert result.returncode == 2 and "there is no checkpoint" in result.stderr
    assert not (tmp_path / "empty").exists()


@pytest.mark.slow
@pytest.mark.mpi
def test_a_finished_run_is_recognised_and_its_checkpoint_removed(pdflow, tmp_path):
    """A run killed after a checkpoint, continued to its end: the checkpoint goes with the
    end; --restart again says the run has finished, exits 0 and touches nothing."""
    short = DRY + ["--set", "time.t_end=1e-3", "--set", "output.times=[]",
                   "--set", "output.checkpoint_every=20"]
    kill_after_checkpoint(short, 1, tmp_path, tmp_path / "killed.log")
    result = pdflow(["run", *short, "-o", tmp_path, "--restart"])
    assert result.returncode == 0, result.stderr
    assert not (tmp_path / "checkpoint.h5").exists()
    files = {path.name: (path.stat().st_mtime_ns, path.read_bytes())
             for path in tmp_path.iterdir() if path.is_file()}

    result = pdflow(["run", *short, "-o", tmp_path, "--restart"])
    assert result.returncode == 0, result.stderr
    assert "this run has finished" in result.stdout
    assert {path.name: (path.stat().st_mtime_ns, path.read_bytes())
            for path in tmp_path.iterdir() if path.is_file()} == files


@pytest.mark.slow
@pytest.mark.mpi
def test_a_study_run_killed_with_its_session_continues_from_its_checkpoint(tmp_path,
                                                                          monkeypatch):
    """study_run (the studies' scripts) continues a run killed after a checkpoint instead of
    making it again, ends with the history of an uninterrupted run, reads a finished run
    again, and makes afresh a run whose folder holds a checkpoint of another scene."""
    from pdflow.verification import runs
    monkeypatch.setattr(runs, "STUDY_CHECKPOINT_EVERY", 65)
    scene, overrides = DRY[0], [text for text in DRY[1:] if text != "--set"]
    killed, reference = tmp_path / "killed", tmp_path / "reference"
    kill_after_checkpoint(DRY + ["--set", "output.checkpoint_every=65"], 2, killed,
                          tmp_path / "killed.log", after_outputs=2)
    other = tmp_path / "other"
    shutil.copytree(killed, other)

    continued = runs.study_run(killed, scene, overrides, ranks=2)
    assert continued.returncode == 0, continued.stderr
    assert "continuing from" in continued.stdout and "step 65," in continued.stdout
    made = runs.study_run(reference, scene, overrides, ranks=2)
    assert made.returncode == 0 and "continuing from" not in made.stdout
    assert (killed / "history.csv").read_text() == (reference / "history.csv").read_text()
    assert not (killed / "checkpoint.h5").exists()

    again = runs.study_run(killed, scene, overrides, ranks=2)
    assert again.args == [] and again.returncode == 0          # read, not run

    tougher = overrides + ["fracture.G_c=2.0"]
    fresh = runs.study_run(other, scene, tougher, ranks=2)
    assert fresh.returncode == 0 and "continuing from" not in fresh.stdout, fresh.stderr
    assert runs.finished_run(other, load_scene(scene, tougher)) is not None


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("coupling_step", ["implicit", "staggered"])
def test_the_energy_account_restarts_bit_for_bit(pdflow, tmp_path, coupling_step):
    """kgd with its energy account and the tip bonds' log, killed after the checkpoint of
    step 150 on two ranks: the observers' states are every rank's (parallel HDF5 hangs at
    the file's close if the ranks write different attributes), the implicit coupling's
    account weights each step's flow rows with the previous step's too (Newmark's average),
    so those rows and p^{n-1} are in the checkpoint, and the history, its energy terms
    included, continues bit for bit, as do the tip bonds' breaking times."""
    args = ["kgd", "--set", "grid.dx=0.01", "--set", "time.t_end=1e-3",
            "--set", "output.times=[]", "--set", "output.energy=true",
            "--set", "output.tip_bonds=2", "--set", "output.history_every=10",
            "--set", "output.checkpoint_every=150",
            "--set", f"flow.coupling_step={coupling_step}"]
    reference, killed = tmp_path / "reference", tmp_path / "killed"
    result = pdflow(["run", *args, "-o", reference], ranks=2)
    assert result.returncode == 0, result.stderr
    attrs = kill_after_checkpoint(args, 2, killed, tmp_path / "killed.log")
    assert attrs["step"] == 150
    result = pdflow(["run", *args, "-o", killed, "--restart"], ranks=2)
    assert result.returncode == 0, result.stderr
    columns, rows = history_rows(killed)
    _, expected = history_rows(reference)
    assert np.abs(expected[:, columns.index("coupling_work")]).max() > 0.0
    assert np.array_equal(rows, expected)
    ends = [json.loads((d / "summary.json").read_text())["results"] for d in (reference, killed)]
    assert ends[1]["energy"] == ends[0]["energy"]
    broken = [b for b in ends[0]["tip_bonds"] if b["time"] is not None]
    assert broken and ends[1]["tip_bonds"] == ends[0]["tip_bonds"]
