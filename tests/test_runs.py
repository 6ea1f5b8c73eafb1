"""Whole runs of the solid: wave speed, energy conservation, the same answer on 1, 2 and 3
ranks, and output a researcher can open (HDF5 + XDMF through meshio, CSV, JSON, PNG)."""

import csv
import json

import h5py
import meshio
import numpy as np
import pytest

from conftest import SCENES
from pdflow.io.fields import read_field


def summary_of(outdir):
    return json.loads((outdir / "summary.json").read_text())


@pytest.fixture(scope="module")
def elastic_wave(tmp_path_factory):
    from conftest import run_pdflow
    outdir = tmp_path_factory.mktemp("wave")
    result = run_pdflow(["run", "elastic-wave", "-o", outdir], ranks=2)
    assert result.returncode == 0, result.stderr
    return outdir, result


@pytest.mark.slow
@pytest.mark.mpi
def test_elastic_wave_travels_at_the_constrained_modulus_speed(elastic_wave):
    outdir, _ = elastic_wave
    wave = summary_of(outdir)["results"]["wave_speed"]
    assert wave["expected"] == pytest.approx(np.sqrt(1.2e10 / 1000.0))
    assert abs(wave["relative_error"]) < 0.02
    near, far = wave["arrival_times"].values()
    assert near == pytest.approx(0.2 / wave["expected"], rel=0.1)
    assert far > near


@pytest.mark.mpi
def test_run_writes_summary_history_and_plots(elastic_wave):
    outdir, result = elastic_wave
    summary = summary_of(outdir)
    assert summary["mpi_size"] == 2 and summary["steps"] == 500
    assert summary["status"] == "done"
    assert {"PD force", "Update", "History", "Output"} <= set(summary["time_per_stage"])
    assert 0.0 < summary["stable_step"]["dt_over_dt_critical"] < 1.0
    with open(outdir / "history.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time", "v_x_near", "v_x_far", "u_x_near", "u_x_far"]
    assert len(rows) == 1 + 501
    assert float(rows[-1][0]) == pytest.approx(2.5e-4)
    assert (outdir / "probes.png").stat().st_size > 10000
    assert "stable step for the drained lattice" in result.stdout
    assert "step      500/500" in result.stdout


@pytest.mark.mpi
def test_xdmf_opens_with_meshio_and_values_equal_what_was_written(elastic_wave):
    outdir, _ = elastic_wave
    reader = meshio.xdmf.TimeSeriesReader(str(outdir / "fields.xdmf"))
    points, cells = reader.read_points_cells()
    assert points.shape[0] == 400 * 8
    assert cells[0].type == "quad" and len(cells[0].data) == 399 * 7
    with h5py.File(outdir / "fields.h5", "r") as f:
        times = f["times"][()]
    assert np.allclose(times, [0.0, 5e-5, 1e-4, 1.5e-4, 2e-4, 2.5e-4])
    for k in range(reader.num_steps):
        t, point_data, _ = reader.read_data(k)
        assert t == pytest.approx(times[k])
        u = read_field(outdir / "fields.h5", "displacement", k).reshape(-1, 2)
        assert np.array_equal(point_data["displacement"][:, :2], u)
        assert np.array_equal(point_data["dilatation"],
                              read_field(outdir / "fields.h5", "dilatation", k).ravel())
    final = read_field(outdir / "fields.h5", "displacement", reader.num_steps - 1)
    assert final[:, :, 0].max() > 1e-5          # the wave has moved the strip
    assert np.abs(final[:, :, 1]).max() < 1e-12 * final[:, :, 0].max()   # uniaxial strain


@pytest.mark.slow
def test_free_vibration_conserves_energy_over_ten_thousand_steps(pdflow, tmp_path):
    result = pdflow(["run", SCENES / "free-vibration.yaml", "-o", tmp_path])
    assert result.returncode == 0, result.stderr
    summary = summary_of(tmp_path)
    assert summary["steps"] == 10000
    energy = summary["results"]["energy"]
    assert energy["initial"] == pytest.approx(0.5 * 1000.0 * np.pi * 0.02 ** 2 / 2.0
                                              * (0.1 ** 2 + 0.05 ** 2), rel=0.02)
    assert energy["max_relative_drift"] < 1e-3
    with open(tmp_path / "history.csv") as f:
        rows = list(csv.DictReader(f))
    strain = np.array([float(r["strain_energy"]) for r in rows])
    assert strain.max() > 0.2 * energy["initial"]      # energy really moved between forms


@pytest.mark.slow
@pytest.mark.mpi
@pytest.mark.parametrize("scene, index", [("strip-small.yaml", 2), ("strip-tall.yaml", 0)])
def test_same_displacement_on_1_2_and_3_ranks(pdflow, tmp_path, scene, index):
    """Mixed sides (clamped, free, symmetry), a non-integer m_r and loads, on a wide strip
    (split in x) and a tall one (split in y, so mirror sides meet rank boundaries): the
    fields of -n 1, -n 2 and an oversubscribed -n 3 agree to 1e-12 relative."""
    fields = {}
    for ranks in (1, 2, 3):
        outdir = tmp_path / f"n{ranks}"
        result = pdflow(["run", SCENES / scene, "-o", outdir], ranks=ranks)
        assert result.returncode == 0, result.stderr
        assert summary_of(outdir)["mpi_size"] == ranks
        fields[ranks] = [read_field(outdir / "fields.h5", name, index)
                         for name in ("displacement", "velocity")]
    for name, reference in zip(("displacement", "velocity"), fields[1]):
        assert np.abs(reference).max() > 1e-6, name
    for ranks in (2, 3):
        for reference, other in zip(fields[1], fields[ranks]):
            assert np.abs(other - reference).max() <= 1e-12 * np.abs(reference).max()
