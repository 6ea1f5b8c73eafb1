"""Time series of node fields on the pdflow grid: parallel HDF5 plus an XDMF sidecar.

The grid has nx * ny nodes at cell centres, node (i, j) at
(x0 + (i + 0.5) dx, y0 + (j + 0.5) dx), natural index j * nx + i.  Each rank
owns the node block i in [xs, xe), j in [ys, ye) of a PETSc DMDA and passes its
data as arrays of shape (ye - ys, xe - xs) or (ye - ys, xe - xs, c).

Layout of the HDF5 file (natural node order everywhere):

    /mesh                 attrs nx, ny, dx, origin
    /mesh/geometry        (N, 2)  float64  node coordinates
    /mesh/topology        (Ne, 4) int64    counter-clockwise Q1 quads
    /times                (K,)    float64  output times, grows by one per write
    /fields/<name>/<k>    (N,) or (N, c) float64, attr ``time``
    /xdmf/<name>/<k>      (N, 3) zero-z view of a 2-component field (no storage)

``fields.xdmf`` next to it describes the same data for ParaView and meshio.
"""

from __future__ import annotations

import logging
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# The Debian h5py wrapper loads its MPI build only if this variable is set when
# h5py is first imported, and that build needs MPI initialised by mpi4py first.
os.environ.setdefault("H5PY_ALWAYS_USE_MPI", "1")
from mpi4py import MPI  # noqa: E402
import h5py  # noqa: E402
from h5py import h5d, h5fd, h5p, h5s  # noqa: E402

_log = logging.getLogger(__name__)


def h5py_is_parallel() -> bool:
    """Whether this h5py can write one file from all ranks (driver='mpio')."""
    return bool(h5py.get_config().mpi)


class FieldOutputError(OSError):
    """The field files could not be created or updated."""


@dataclass(frozen=True)
class _Block:
    """Rows [row0, row1) x columns [col0, col1) of a grid stored flat, ``ncols`` wide.

    In the flat dataset this block is one strided hyperslab: ``rows`` runs of
    ``cols`` consecutive entries, ``ncols`` apart.
    """

    row0: int
    row1: int
    col0: int
    col1: int
    ncols: int

    @property
    def shape(self) -> tuple[int, int]:
        return max(self.row1 - self.row0, 0), max(self.col1 - self.col0, 0)

    @property
    def size(self) -> int:
        rows, cols = self.shape
        return rows * cols

    def select(self, space: h5s.SpaceID) -> None:
        """Select this block in the dataspace of a flat (n,) or (n, c) dataset."""
        if self.size == 0:
            space.select_none()
            return
        rows, cols = self.shape
        components = tuple(space.shape[1:])
        zeros, ones = (0,) * len(components), (1,) * len(components)
        space.select_hyperslab(
            start=(self.row0 * self.ncols + self.col0,) + zeros,
            count=(rows,) + ones,
            stride=(self.ncols,) + ones,
            block=(cols,) + components,
        )


def node_block(nx: int, ownership: tuple[int, int, int, int]) -> _Block:
    """The owned nodes i in [xs, xe), j in [ys, ye) of an ``nx``-wide node grid."""
    xs, xe, ys, ye = ownership
    return _Block(ys, ye, xs, xe, nx)


def element_block(nx: int, ny: int, ownership: tuple[int, int, int, int]) -> _Block:
    """The elements of the owner of their lower-left node: element (i, j), i < nx - 1 and
    j < ny - 1, in the (nx - 1)-wide element grid."""
    xs, xe, ys, ye = ownership
    return _Block(ys, min(ye, ny - 1), xs, min(xe, nx - 1), nx - 1)


def read_block(dataset: h5py.Dataset, block: _Block) -> np.ndarray:
    """This rank's block of a flat (n,) or (n, c) dataset as (rows, cols[, c]); independent
    I/O, so it works on a file opened with or without driver='mpio'."""
    file_space = dataset.id.get_space()
    block.select(file_space)
    local = np.empty(block.shape + dataset.shape[1:], dtype=dataset.dtype)
    dataset.id.read(h5s.create_simple(local.shape), file_space, local)
    return local


def _raise_on_all_ranks(comm: MPI.Comm, error: str | None, exc_type: type[Exception]) -> None:
    """Raise on every rank if any rank reports an error.

    A rank raising alone would leave the others blocked in their next collective call.
    """
    errors = sorted({e for e in comm.allgather(error) if e is not None})
    if errors:
        raise exc_type("; ".join(errors))


def _no_fill_dcpl() -> h5p.PropDCID:
    # Every entry is written right after creation, so skip HDF5's fill pass
    # (parallel HDF5 allocates early and would write the whole dataset twice).
    dcpl = h5p.create(h5p.DATASET_CREATE)
    dcpl.set_fill_time(h5d.FILL_TIME_NEVER)
    return dcpl


class _Store:
    """The HDF5 operations the writer needs; metadata calls are collective.

    ``file`` is None on ranks that do not hold the file (gather mode).
    """

    file: h5py.File | None

    def create_dataset(self, path: str, shape: tuple[int, ...], dtype, **options) -> None:
        if self.file is not None:
            self.file.create_dataset(path, shape, dtype, dcpl=_no_fill_dcpl(), **options)

    def create_group(self, path: str, **options) -> None:
        if self.file is not None:
            self.file.create_group(path, **options)

    def write_whole(self, path: str, data: np.ndarray) -> None:
        """Write a small dataset that every rank holds alike, from rank 0 alone."""
        if self.file is not None and self._comm.rank == 0 and data.size:
            self.file[path][...] = data

    def create_zero_z_view(self, path: str, source_path: str) -> None:
        """Create an (n, 3) virtual dataset showing the (n, 2) source plus a zero column."""
        if self.file is None:
            return
        source = self.file[source_path]
        layout = h5py.VirtualLayout(shape=(source.shape[0], 3), dtype=source.dtype)
        layout[:, 0:2] = h5py.VirtualSource(source)
        self.file.create_virtual_dataset(path, layout, fillvalue=0.0)

    def set_attrs(self, path: str, **attrs) -> None:
        if self.file is not None:
            self.file[path].attrs.update(attrs)

    def flush(self) -> None:
        if self.file is not None:
            self.file.flush()

    def close(self) -> None:
        if self.file is not None:
            self.file.close()


class _MpioStore(_Store):
    """Every rank writes its own block of the shared file through MPI-IO."""

    def __init__(self, comm: MPI.Comm, path: Path, mode: str = "w"):
        self._comm = comm
        self.file = h5py.File(path, mode, driver="mpio", comm=comm)
        self._collective = h5p.create(h5p.DATASET_XFER)
        self._collective.set_dxpl_mpio(h5fd.MPIO_COLLECTIVE)

    def write_block(self, path: str, block: _Block, local: np.ndarray) -> None:
        dataset = self.file[path]
        file_space = dataset.id.get_space()
        block.select(file_space)
        local = np.ascontiguousarray(local, dtype=dataset.dtype)
        memory_space = h5s.create_simple(local.shape)
        # Ranks with an empty block still take part: collective I/O needs everyone.
        dataset.id.write(memory_space, file_space, local, dxpl=self._collective)

    def append_time(self, time: float) -> None:
        times = self.file["times"]
        k = times.shape[0]
        times.resize((k + 1,))
        # /times is a one-row grid k + 1 wide; rank 0 writes its last entry.
        if self._comm.rank == 0:
            self.write_block("times", _Block(0, 1, k, k + 1, k + 1), np.array([[time]]))
        else:
            self.write_block("times", _Block(0, 0, 0, 0, k + 1), np.empty((0, 0)))


class _GatherStore(_Store):
    """Serial h5py: ranks send their blocks to rank 0, which alone holds the file."""

    def __init__(self, comm: MPI.Comm, path: Path, mode: str = "w"):
        self._comm = comm
        self.file = h5py.File(path, mode) if comm.rank == 0 else None
        # Known on every rank, so all ranks send in the dataset's type.
        self._layouts: dict[str, tuple[tuple[int, ...], np.dtype]] = {}

    def create_dataset(self, path: str, shape: tuple[int, ...], dtype, **options) -> None:
        self._layouts[path] = (shape, np.dtype(dtype))
        super().create_dataset(path, shape, dtype, **options)

    def write_block(self, path: str, block: _Block, local: np.ndarray) -> None:
        shape, dtype = self._layouts[path]
        send = np.ascontiguousarray(local, dtype=dtype).reshape(-1)
        blocks = self._comm.gather(block, root=0)
        if self.file is None:
            self._comm.Gatherv(send, None, root=0)
            return
        components = shape[1:]
        counts = [b.size * int(np.prod(components)) for b in blocks]
        received = np.empty(sum(counts), dtype=dtype)
        self._comm.Gatherv(send, (received, counts), root=0)

        grid = np.empty((shape[0] // block.ncols, block.ncols) + components, dtype)
        offsets = np.cumsum([0] + counts)
        for b, start, stop in zip(blocks, offsets[:-1], offsets[1:]):
            grid[b.row0:b.row1, b.col0:b.col1] = received[start:stop].reshape(b.shape + components)
        self.file[path][...] = grid.reshape(shape)

    def append_time(self, time: float) -> None:
        if self.file is not None:
            times = self.file["times"]
            times.resize((times.shape[0] + 1,))
            times[-1] = time


def open_store(comm: MPI.Comm, path, mode: str = "w", use_mpio: bool | None = None,
               what: str = "field file") -> _MpioStore | _GatherStore:
    """Open an HDF5 file (``what``, for messages) for block writes by all ranks (collective).

    ``use_mpio`` = None uses MPI-IO when h5py has MPI support and otherwise gathers to
    rank 0; False forces gathering.  ``mode`` is h5py's ("w" creates, "r+" appends).
    """
    has_mpi = h5py_is_parallel()
    if use_mpio is None:
        use_mpio = has_mpi
        if not has_mpi and comm.rank == 0:
            _log.warning("h5py has no MPI support: gathering the blocks of %d ranks to "
                         "rank 0 for serial HDF5 output", comm.size)
    elif use_mpio and not has_mpi:
        raise ValueError("use_mpio=True but this h5py was built without MPI")
    store_type = _MpioStore if use_mpio else _GatherStore
    store, error = None, None
    try:
        store = store_type(comm, Path(path), mode)
    except OSError as exc:
        error = f"cannot {'create' if mode == 'w' else 'open'} {what} {path}: {exc}"
    _raise_on_all_ranks(comm, error, FieldOutputError)
    return store


@dataclass(frozen=True)
class _Step:
    index: int
    time: float
    fields: tuple[tuple[str, tuple[int, ...]], ...]  # (name, trailing component shape)


class FieldWriter:
    """Write node fields of a DMDA-decomposed grid to ``fields.h5`` + ``fields.xdmf``.

    Collective: every rank of ``comm`` constructs it and calls ``write`` with the
    same field names and component counts.  ``use_mpio`` = None uses MPI-IO when
    h5py has MPI support and otherwise gathers to rank 0; False forces gathering
    (e.g. on file systems where MPI-IO misbehaves).

    ``keep_outputs`` = k continues an existing file instead (a restarted run): its first
    k outputs are kept, later ones (written by a run killed after its checkpoint) dropped,
    and the next ``write`` is output k.
    """

    def __init__(self, comm: MPI.Comm, path_h5, nx: int, ny: int, dx: float, origin,
                 ownership: tuple[int, int, int, int], *, use_mpio: bool | None = None,
                 keep_outputs: int | None = None):
        if nx < 2 or ny < 2:
            raise ValueError(f"need at least 2 x 2 nodes to form elements, got {nx} x {ny}")
        xs, xe, ys, ye = ownership
        if not (0 <= xs <= xe <= nx and 0 <= ys <= ye <= ny):
            raise ValueError(f"ownership {ownership} outside the {nx} x {ny} grid")
        self._comm = comm
        self._nx, self._ny = nx, ny
        self._path_h5 = Path(path_h5)
        self._path_xdmf = self._path_h5.with_suffix(".xdmf")
        self._nodes = node_block(nx, ownership)
        self._elements = element_block(nx, ny, ownership)
        self._steps: list[_Step] = []
        if keep_outputs is not None:
            self._store = open_store(comm, self._path_h5, "r+", use_mpio)
            self._steps = self._keep_outputs(keep_outputs)
            self._write_xdmf()
            return
        self._store = open_store(comm, self._path_h5, "w", use_mpio)
        self._write_mesh(dx, origin)
        self._store.flush()
        if comm.rank == 0:
            # A sidecar left by an earlier run would point into the file just truncated.
            self._path_xdmf.unlink(missing_ok=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc_info):
        self.close()

    @property
    def n_nodes(self) -> int:
        return self._nx * self._ny

    @property
    def n_elements(self) -> int:
        return (self._nx - 1) * (self._ny - 1)

    @property
    def outputs(self) -> int:
        """The number of outputs in the file so far."""
        return len(self._steps)

    def write(self, time: float, fields: dict[str, np.ndarray]) -> None:
        """Append the next output (k = 0, 1, ...) at ``time``; collective."""
        if self._store is None:
            raise ValueError(f"{self._path_h5} is closed")
        arrays = {name: np.asarray(data, dtype=np.float64) for name, data in fields.items()}
        self._check_fields(arrays)
        step = _Step(len(self._steps), float(time),
                     tuple((name, a.shape[2:]) for name, a in arrays.items()))
        for name, local in arrays.items():
            self._write_field(step, name, local)
        self._store.append_time(step.time)
        # Data must be on disk before the sidecar that points at it.
        self._store.flush()
        self._steps.append(step)
        self._write_xdmf()

    def close(self) -> None:
        if self._store is not None:
            self._store.close()
            self._store = None

    def _write_mesh(self, dx: float, origin) -> None:
        store = self._store
        store.create_dataset("mesh/geometry", (self.n_nodes, 2), np.float64)
        store.write_block("mesh/geometry", self._nodes, self._local_coordinates(dx, origin))
        store.create_dataset("mesh/topology", (self.n_elements, 4), np.int64)
        store.write_block("mesh/topology", self._elements, self._local_quads())
        store.set_attrs("mesh", nx=self._nx, ny=self._ny, dx=float(dx),
                        origin=np.asarray(origin, dtype=np.float64))
        store.create_dataset("times", (0,), np.float64, maxshape=(None,), chunks=(1024,))
        # in the order written, so that a continued file lists each output's fields as before
        store.create_group("fields", track_order=True)

    def _keep_outputs(self, count: int) -> list[_Step]:
        """Truncate the file to its first ``count`` outputs; the steps kept, on every rank."""
        f, steps, error = self._store.file, None, None
        if f is not None:
            times = f["times"][()]
            if times.size < count:
                error = f"{self._path_h5} holds {times.size} outputs, fewer than {count}"
            else:
                steps = self._drop_outputs_from(f, count, times)
        _raise_on_all_ranks(self._comm, error, FieldOutputError)
        return self._comm.bcast(steps, root=0)

    @staticmethod
    def _drop_outputs_from(f: h5py.File, count: int, times: np.ndarray) -> list[_Step]:
        fields, views = f["fields"], f.get("xdmf", {})
        for name in fields:
            for key in [key for key in fields[name] if int(key) >= count]:
                del fields[name][key]
                if name in views and key in views[name]:
                    del views[name][key]
        f["times"].resize((count,))
        return [_Step(k, float(times[k]), tuple((name, fields[name][str(k)].shape[1:])
                                                for name in fields if str(k) in fields[name]))
                for k in range(count)]

    def _local_coordinates(self, dx: float, origin) -> np.ndarray:
        b = self._nodes
        x = origin[0] + (np.arange(b.col0, b.col1) + 0.5) * dx
        y = origin[1] + (np.arange(b.row0, b.row1) + 0.5) * dx
        xx, yy = np.meshgrid(x, y)  # shape (rows, cols), x fastest
        return np.stack([xx, yy], axis=-1)

    def _local_quads(self) -> np.ndarray:
        b = self._elements
        i = np.arange(b.col0, b.col1)
        j = np.arange(b.row0, b.row1)
        first = j[:, None] * self._nx + i[None, :]  # node (i, j) of element (i, j)
        # (i,j) -> (i+1,j) -> (i+1,j+1) -> (i,j+1): counter-clockwise with y up.
        return np.stack([first, first + 1, first + 1 + self._nx, first + self._nx], axis=-1)

    def _check_fields(self, arrays: dict[str, np.ndarray]) -> None:
        rows, cols = self._nodes.shape
        error = None
        for name, a in arrays.items():
            if not name or "/" in name:
                error = f"field name {name!r} must be non-empty and contain no '/'"
            elif a.ndim not in (2, 3) or a.shape[:2] != (rows, cols):
                error = (f"rank {self._comm.rank}: field {name!r} has shape {a.shape}, "
                         f"expected ({rows}, {cols}) or ({rows}, {cols}, c)")
        _raise_on_all_ranks(self._comm, error, ValueError)
        # Dataset creation is collective: all ranks must create the same datasets.
        signature = [(name, a.shape[2:]) for name, a in arrays.items()]
        signatures = self._comm.allgather(signature)
        if any(s != signatures[0] for s in signatures):
            raise ValueError(f"ranks passed different fields: {signatures}")

    def _write_field(self, step: _Step, name: str, local: np.ndarray) -> None:
        path = f"fields/{name}/{step.index}"
        self._store.create_dataset(path, (self.n_nodes,) + local.shape[2:], np.float64)
        self._store.write_block(path, self._nodes, local)
        self._store.set_attrs(path, time=step.time)
        if local.shape[2:] == (2,):
            self._store.create_zero_z_view(f"xdmf/{name}/{step.index}", path)

    def _write_xdmf(self) -> None:
        error = None
        if self._comm.rank == 0:
            document = _xdmf_document(self._path_h5.name, self.n_nodes, self.n_elements,
                                      self._steps)
            try:
                _replace_atomically(self._path_xdmf, document)
            except OSError as exc:
                error = f"cannot write {self._path_xdmf}: {exc}"
        _raise_on_all_ranks(self._comm, error, FieldOutputError)


def _xdmf_document(h5_name: str, n_nodes: int, n_elements: int, steps) -> ET.ElementTree:
    """XDMF 3 temporal collection with one Uniform grid per output.

    Each grid repeats the Topology/Geometry elements, all pointing at the single
    copy in HDF5 (the layout legacy DOLFIN writes).  meshio's TimeSeriesReader
    takes the mesh from the first grid of the collection and reads only plain
    HDF DataItems, so xi:include or Reference items would break it, and a
    separate mesh grid in the Domain would show up in ParaView as an extra block.
    """
    root = ET.Element("Xdmf", Version="3.0")
    series = ET.SubElement(ET.SubElement(root, "Domain"), "Grid", Name="fields",
                           GridType="Collection", CollectionType="Temporal")
    for step in steps:
        grid = ET.SubElement(series, "Grid", Name=f"step_{step.index}", GridType="Uniform")
        ET.SubElement(grid, "Time", Value=repr(step.time))
        topology = ET.SubElement(grid, "Topology", TopologyType="Quadrilateral",
                                 NumberOfElements=str(n_elements))
        _hdf_item(topology, f"{h5_name}:/mesh/topology", (n_elements, 4), "Int")
        geometry = ET.SubElement(grid, "Geometry", GeometryType="XY")
        _hdf_item(geometry, f"{h5_name}:/mesh/geometry", (n_nodes, 2), "Float")
        for name, components in step.fields:
            _node_attribute(grid, h5_name, n_nodes, step.index, name, components)
    ET.indent(root)
    return ET.ElementTree(root)


def _node_attribute(grid, h5_name, n_nodes, index, name, components) -> None:
    if components == ():
        kind, path, shape = "Scalar", f"fields/{name}/{index}", (n_nodes,)
    elif components == (2,):
        # ParaView's Xdmf3 reader makes a Vector attribute the active VTK vectors
        # (what Glyph and Warp By Vector use) only if it has 3 components; with 2
        # it is a plain array, and older readers misread it as 3-tuples (meshio
        # issue 507).  So the HDF5 data stay (N, 2) and the XDMF points at an
        # (N, 3) virtual dataset with zero z: no extra storage, read like any
        # dataset by HDF5 >= 1.10 (ParaView >= 5.5) and by meshio through h5py.
        kind, path, shape = "Vector", f"xdmf/{name}/{index}", (n_nodes, 3)
    else:
        # Component meaning is unknown (a 3-component field in 2D is more likely a
        # symmetric tensor than a vector): Matrix makes ParaView keep it as is.
        kind, path, shape = "Matrix", f"fields/{name}/{index}", (n_nodes,) + components
    attribute = ET.SubElement(grid, "Attribute", Name=name, AttributeType=kind, Center="Node")
    _hdf_item(attribute, f"{h5_name}:/{path}", shape, "Float")


def _hdf_item(parent: ET.Element, reference: str, shape: tuple[int, ...], data_type: str) -> None:
    item = ET.SubElement(parent, "DataItem", Dimensions=" ".join(map(str, shape)),
                         DataType=data_type, Precision="8", Format="HDF")
    item.text = reference


def _replace_atomically(path: Path, document: ET.ElementTree) -> None:
    """Write ``document`` to ``path`` so that readers see the old or the new file, never a part."""
    temporary = path.with_name(path.name + ".tmp")
    try:
        with open(temporary, "wb") as stream:
            document.write(stream, encoding="utf-8", xml_declaration=True)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except OSError:
        temporary.unlink(missing_ok=True)
        raise


def read_field(path_h5, name: str, index: int) -> np.ndarray:
    """Return output ``index`` of field ``name`` as an array of shape (ny, nx[, c])."""
    with h5py.File(path_h5, "r") as f:
        nx, ny = int(f["mesh"].attrs["nx"]), int(f["mesh"].attrs["ny"])
        data = f[f"fields/{name}/{index}"][()]
    return data.reshape((ny, nx) + data.shape[1:])
