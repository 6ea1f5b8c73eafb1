"""Tests of pdflow.io.fields: HDF5 layout, the XDMF sidecar as meshio reads it, and
output from PETSc DMDA decompositions on 1 to 4 MPI ranks."""

import os
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from mpi4py import MPI

from pdflow.io.fields import FieldOutputError, FieldWriter, read_field
import h5py  # after pdflow.io.fields, which makes h5py load its MPI build
import meshio

from tests import mpi_fields_writer as mpi_job

REPO = Path(__file__).resolve().parents[1]
NX, NY, DX, ORIGIN = 7, 5, 0.5, (-1.0, 2.0)
TIMES = (0.0, 0.25)


def expected_coordinates(nx, ny, dx, origin):
    """Node n = j * nx + i sits at the centre of cell (i, j)."""
    return np.array([[origin[0] + (n % nx + 0.5) * dx, origin[1] + (n // nx + 0.5) * dx]
                     for n in range(nx * ny)])


def expected_quads(nx, ny):
    quads = []
    for j in range(ny - 1):
        for i in range(nx - 1):
            n = j * nx + i
            quads.append([n, n + 1, n + nx + 1, n + nx])
    return np.array(quads)


def serial_fields(t):
    j, i = np.mgrid[0:NY, 0:NX]
    return {
        "p": i + 10.0 * j + 100.0 * t,
        "u": np.stack([i - 0.5 * j, j * j + t], axis=-1),
        "s": np.stack([i * 1.0, j * 2.0, i * j + t], axis=-1),
    }


@pytest.fixture(params=[None, False], ids=["mpio", "gather"])
def written(tmp_path, request):
    """fields.h5 + fields.xdmf with two steps, written through each I/O path."""
    path = tmp_path / "fields.h5"
    with FieldWriter(MPI.COMM_WORLD, path, NX, NY, DX, ORIGIN, (0, NX, 0, NY),
                     use_mpio=request.param) as writer:
        for t in TIMES:
            writer.write(t, serial_fields(t))
    return path


def test_hdf5_holds_mesh_times_and_values(written):
    with h5py.File(written, "r") as f:
        np.testing.assert_array_equal(f["mesh/geometry"][()],
                                      expected_coordinates(NX, NY, DX, ORIGIN))
        np.testing.assert_array_equal(f["mesh/topology"][()], expected_quads(NX, NY))
        assert f["mesh/topology"].dtype == np.int64
        np.testing.assert_array_equal(f["times"][()], TIMES)
        assert f["fields/u/1"].shape == (NX * NY, 2)
        assert [f[f"fields/p/{k}"].attrs["time"] for k in range(2)] == list(TIMES)
    for k, t in enumerate(TIMES):
        for name, values in serial_fields(t).items():
            np.testing.assert_array_equal(read_field(written, name, k), values)


def test_quads_are_counter_clockwise_cells_of_size_dx(written):
    with h5py.File(written, "r") as f:
        corners = f["mesh/geometry"][()][f["mesh/topology"][()]]
    x, y = corners[..., 0], corners[..., 1]
    area = 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)
    np.testing.assert_allclose(area, DX * DX)


def test_meshio_reads_points_cells_and_every_step(written):
    with meshio.xdmf.TimeSeriesReader(written.with_suffix(".xdmf")) as reader:
        points, cells = reader.read_points_cells()
        np.testing.assert_array_equal(points, expected_coordinates(NX, NY, DX, ORIGIN))
        assert [c.type for c in cells] == ["quad"]
        np.testing.assert_array_equal(cells[0].data, expected_quads(NX, NY))
        assert reader.num_steps == len(TIMES)
        for k, t_written in enumerate(TIMES):
            t, point_data, _ = reader.read_data(k)
            expected = serial_fields(t_written)
            assert t == t_written
            np.testing.assert_array_equal(point_data["p"], expected["p"].reshape(-1))
            # The 2-component field reaches XDMF readers as 3 components with zero z.
            np.testing.assert_array_equal(point_data["u"][:, :2], expected["u"].reshape(-1, 2))
            np.testing.assert_array_equal(point_data["u"][:, 2], 0.0)
            np.testing.assert_array_equal(point_data["s"], expected["s"].reshape(-1, 3))


def test_xdmf_references_one_mesh_and_declares_attribute_types(written):
    domain = ET.parse(written.with_suffix(".xdmf")).getroot().find("Domain")
    steps = domain.find("Grid[@CollectionType='Temporal']").findall("Grid")
    assert len(steps) == len(TIMES)
    for k, step in enumerate(steps):
        topology = step.find("Topology[@TopologyType='Quadrilateral']")
        assert topology.get("NumberOfElements") == str((NX - 1) * (NY - 1))
        assert topology.find("DataItem").text == "fields.h5:/mesh/topology"
        assert step.find("Geometry[@GeometryType='XY']/DataItem").text == "fields.h5:/mesh/geometry"
        attributes = {a.get("Name"): (a.get("AttributeType"), a.get("Center"),
                                      a.find("DataItem").get("Dimensions"),
                                      a.find("DataItem").text)
                      for a in step.findall("Attribute")}
        n = NX * NY
        assert attributes == {
            "p": ("Scalar", "Node", f"{n}", f"fields.h5:/fields/p/{k}"),
            "u": ("Vector", "Node", f"{n} 3", f"fields.h5:/xdmf/u/{k}"),
            "s": ("Matrix", "Node", f"{n} 3", f"fields.h5:/fields/s/{k}"),
        }
    assert sorted(p.name for p in written.parent.iterdir()) == ["fields.h5", "fields.xdmf"]


def test_uncreatable_file_raises_clear_error(tmp_path):
    path = tmp_path / "missing_dir" / "fields.h5"
    with pytest.raises(FieldOutputError, match="cannot create field file .*missing_dir"):
        FieldWriter(MPI.COMM_WORLD, path, NX, NY, DX, ORIGIN, (0, NX, 0, NY))
    assert not (tmp_path / "missing_dir").exists()


def test_block_of_wrong_shape_is_rejected(tmp_path):
    with FieldWriter(MPI.COMM_WORLD, tmp_path / "fields.h5", NX, NY, DX, ORIGIN,
                     (0, NX, 0, NY)) as writer:
        with pytest.raises(ValueError, match=r"expected \(5, 7\)"):
            writer.write(0.0, {"p": np.zeros((NX, NY))})


def test_sidecar_of_an_earlier_run_is_removed(tmp_path):
    stale = tmp_path / "fields.xdmf"
    stale.write_text("<Xdmf/>")
    with FieldWriter(MPI.COMM_WORLD, tmp_path / "fields.h5", NX, NY, DX, ORIGIN, (0, NX, 0, NY)):
        assert not stale.exists()


def test_run_killed_after_two_writes_leaves_readable_files(tmp_path):
    crashing_run = textwrap.dedent(f"""
        import os
        import numpy as np
        from mpi4py import MPI
        from pdflow.io.fields import FieldWriter
        writer = FieldWriter(MPI.COMM_WORLD, "fields.h5", {NX}, {NY}, {DX}, {ORIGIN},
                             (0, {NX}, 0, {NY}))
        j, i = np.mgrid[0:{NY}, 0:{NX}]
        for t in {TIMES}:
            writer.write(t, {{"p": i + 10.0 * j + 100.0 * t}})
        os._exit(3)  # no close(): as if the job were killed
    """)
    result = subprocess.run([sys.executable, "-c", crashing_run], cwd=tmp_path,
                            env=_env_with_repo(), capture_output=True, text=True, timeout=60)
    assert result.returncode == 3, result.stderr
    with meshio.xdmf.TimeSeriesReader(tmp_path / "fields.xdmf") as reader:
        reader.read_points_cells()
        assert reader.num_steps == len(TIMES)
        for k, t_written in enumerate(TIMES):
            t, point_data, _ = reader.read_data(k)
            assert t == t_written
            np.testing.assert_array_equal(point_data["p"], serial_fields(t)["p"].reshape(-1))


# --- MPI: tests/mpi_fields_writer.py under mpirun -------------------------------

MPI_RUNS = {  # label: mpirun options, writer options
    "n1": (["-n", "1"], []),
    "n2": (["-n", "2"], []),
    "n3": (["--oversubscribe", "-n", "3"], []),
    "n2-top-row-alone": (["-n", "2"], ["--top-row-alone"]),
    "n4": (["--oversubscribe", "-n", "4"], []),
    "n4-gather": (["--oversubscribe", "-n", "4"], ["--gather"]),
}


def _env_with_repo():
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    return env


@pytest.fixture(scope="module")
def mpi_outputs(tmp_path_factory):
    """Run every configuration once; map label -> fields.h5 path."""
    outputs = {}
    for label, (mpirun_options, writer_options) in MPI_RUNS.items():
        out_dir = tmp_path_factory.mktemp(label)
        command = ["mpirun", *mpirun_options, sys.executable,
                   str(REPO / "tests" / "mpi_fields_writer.py"), str(out_dir), *writer_options]
        result = subprocess.run(command, env=_env_with_repo(), capture_output=True, text=True,
                                timeout=120)
        assert result.returncode == 0, f"{label}:\n{result.stdout}\n{result.stderr}"
        print(f"{label}: {result.stdout.strip()}")
        outputs[label] = out_dir / "fields.h5"
    return outputs


@pytest.mark.mpi
@pytest.mark.slow
@pytest.mark.parametrize("label", MPI_RUNS)
def test_mpi_output_equals_the_function_at_every_node(mpi_outputs, label):
    path = mpi_outputs[label]
    nx, ny = mpi_job.NX, mpi_job.NY
    j, i = np.mgrid[0:ny, 0:nx]
    with h5py.File(path, "r") as f:
        np.testing.assert_array_equal(f["mesh/geometry"][()],
                                      expected_coordinates(nx, ny, mpi_job.DX, mpi_job.ORIGIN))
        np.testing.assert_array_equal(f["mesh/topology"][()], expected_quads(nx, ny))
        np.testing.assert_array_equal(f["times"][()], mpi_job.TIMES)
    for k, t in enumerate(mpi_job.TIMES):
        np.testing.assert_array_equal(read_field(path, "p", k), mpi_job.pressure(i, j, t))
        np.testing.assert_array_equal(read_field(path, "u", k), mpi_job.displacement(i, j, t))
    with meshio.xdmf.TimeSeriesReader(path.with_suffix(".xdmf")) as reader:
        reader.read_points_cells()
        t, point_data, _ = reader.read_data(1)
        assert t == mpi_job.TIMES[1]
        np.testing.assert_array_equal(point_data["u"][:, :2],
                                      mpi_job.displacement(i, j, t).reshape(-1, 2))


@pytest.mark.mpi
def test_mpi_outputs_are_identical_for_every_decomposition(mpi_outputs):
    reference = _contents(mpi_outputs["n1"])
    for label, path in mpi_outputs.items():
        contents = _contents(path)
        assert contents.keys() == reference.keys(), label
        for key, value in reference.items():
            np.testing.assert_array_equal(contents[key], value, err_msg=f"{label}: {key}")
        assert path.with_suffix(".xdmf").read_text() == \
            mpi_outputs["n1"].with_suffix(".xdmf").read_text(), label


def _contents(path):
    """Every dataset and attribute of an HDF5 file, keyed by path."""
    contents = {}
    with h5py.File(path, "r") as f:
        def collect(name, item):
            for key, value in item.attrs.items():
                contents[f"{name}@{key}"] = value
            if isinstance(item, h5py.Dataset):
                contents[name] = item[()]
        f.visititems(collect)
    return contents
