"""Checkpoints: the whole state of a dynamic run in one parallel HDF5 file, in natural grid
order, so that a run continues from it at the same MPI size (bit for bit) or another one.

Layout of ``checkpoint.h5`` (N = nx * ny nodes, natural index j * nx + i; Ne elements,
j * (nx - 1) + i):

    /                      attrs format, version, scene_sha256 (of the resolved scene YAML),
                           scene, mpi_size (of the writer), step, time, outputs (field outputs
                           written so far), broken_bonds (over all ranks), crack_tracker (JSON
                           of CrackTracker.to_dict, with fracture)
    /nodes/<name>          (N,) or (N, c): u, v_half (at step - 1/2); saturated: u_previous,
                           pressure; fracture: bond_intact (N, K) uint8, one flag per family
                           offset k
    /elements/<name>       (Ne,): flow coefficients storage, mobility, biot, momentum_biot
                           (saturated with fracture: damage changes them)
    /matrices/<name>       (N, 9 dof): flow matrices S, H (dof 1), Qt, Qm (dof 2) (saturated
                           with fracture), as per-row stencils, see ``matrix_stencil``
    /history               (R, C) float64, attr columns: the history rows so far

What the model stores is its ``state()``: {group: {name: owned array}}, plus for "matrices"
{name: (Mat, DMDA of its rows)}. A restart builds the run afresh from the scene and reads
the checkpoint into the same arrays. Loads and flow sources are steps in time, so ``step``
restores them.

Written to ``checkpoint.h5.tmp`` by all ranks, closed collectively, then renamed by rank 0:
a reader finds the previous checkpoint or the new one, never a part of one.
"""

import hashlib
import os

import numpy as np
from petsc4py import PETSc

from pdflow.errors import SceneError
from pdflow.io.store import element_block, h5py_is_parallel, node_block, open_store, read_block
from pdflow.scene.yaml_io import complete_text
import h5py  # noqa: E402  (after pdflow.io.store, which picks h5py's MPI build)

FILE_NAME = "checkpoint.h5"
FORMAT, VERSION = "pdflow-checkpoint", 1


#: fields added after runs and checkpoints were made, whose default is what those runs did:
#: hashed only when set to something else, so that the earlier hashes still match
LATER_DEFAULTS = {("flow", "cavitation"): "split", ("flow", "coupling_gamma"): 0.5}


def scene_hash(scene):
    """sha256 of the resolved scene as YAML, every field written (but LATER_DEFAULTS at
    their defaults): what a checkpoint must belong to."""
    trimmed = None
    for (section, name), default in LATER_DEFAULTS.items():
        if (scene.get(section) or {}).get(name) == default:
            trimmed = trimmed or {key: dict(value) if isinstance(value, dict) else value
                                  for key, value in scene.items()}
            del trimmed[section][name]
    return hashlib.sha256(complete_text(trimmed or scene).encode("utf-8")).hexdigest()


def columns_per_node(mat):
    """1 for a matrix on p, 2 for one whose columns are (u_x, u_y) of each node."""
    rows, columns = mat.getSize()
    return columns // rows


def stencil_entries(mat, da):
    """The CSR entries of a matrix's owned rows, which have the Q1 pattern of the nodes of
    ``da`` (a 3 x 3 neighbourhood), with the place of each in the (rows, 9 dof) stencil:
    (indptr, columns, values, row, slot)."""
    indptr, columns, values = mat.getValuesCSR()
    nx = da.getSizes()[0]
    dof = columns_per_node(mat)
    start, end = mat.getOwnershipRange()
    row = np.repeat(np.arange(end - start), np.diff(indptr))
    ao = da.getAO()
    row_node = ao.petsc2app(np.arange(start, end, dtype=PETSc.IntType))[row]
    column_node = ao.petsc2app((columns // dof).astype(PETSc.IntType))
    di = column_node % nx - row_node % nx
    dj = column_node // nx - row_node // nx
    slot = (3 * (dj + 1) + di + 1) * dof + columns % dof
    return indptr, columns, values, row, slot


def matrix_stencil(mat, da):
    """Owned rows of a Q1-pattern matrix as [j, i, slot], slot = (3 (dj + 1) + di + 1) dof + c
    for the column of component c at node (i + di, j + dj): the entries by node and
    neighbour, the same whatever the decomposition (zero where there is none)."""
    _, _, values, row, slot = stencil_entries(mat, da)
    (xs, xe), (ys, ye) = da.getRanges()
    stencil = np.zeros(((ye - ys) * (xe - xs), 9 * columns_per_node(mat)))
    stencil[row, slot] = values
    return stencil.reshape(ye - ys, xe - xs, -1)


def set_matrix_stencil(mat, da, stencil):
    """Overwrite the entries of a Q1-pattern matrix from ``matrix_stencil`` (collective)."""
    indptr, columns, _, row, slot = stencil_entries(mat, da)
    values = stencil.reshape(len(indptr) - 1, -1)[row, slot]
    mat.setValuesCSR(indptr, columns, values, addv=PETSc.InsertMode.INSERT_VALUES)
    mat.assemble()


def write(comm, path, scene, grid, state, history_columns, history_rows, **attrs):
    """Write the model's ``state()``, the history so far and ``attrs`` to ``path``
    atomically (collective)."""
    temporary = f"{path}.tmp"
    store = open_store(comm, temporary, what="checkpoint")
    nodes = node_block(grid.nx, grid.ownership)
    elements = element_block(grid.nx, grid.ny, grid.ownership)
    n_elements = (grid.nx - 1) * (grid.ny - 1)
    blocks = {"nodes": (nodes, grid.points), "elements": (elements, n_elements),
              "matrices": (nodes, grid.points)}
    for group, arrays in state.items():
        block, n = blocks[group]
        for name, local in arrays.items():
            if group == "matrices":
                local = matrix_stencil(*local)
            store.create_dataset(f"{group}/{name}", (n,) + local.shape[2:], local.dtype)
            store.write_block(f"{group}/{name}", block, local)
    rows = np.asarray(history_rows, dtype=np.float64).reshape(-1, len(history_columns))
    store.create_dataset("history", rows.shape, np.float64)
    store.write_whole("history", rows)
    store.set_attrs("history", columns=list(history_columns))
    store.set_attrs("/", format=FORMAT, version=VERSION, scene_sha256=scene_hash(scene),
                    scene=scene["name"], mpi_size=comm.size, **attrs)
    store.close()
    if comm.rank == 0:
        os.replace(temporary, path)
    comm.Barrier()


def read(comm, path, scene, grid, state):
    """Read a checkpoint of ``scene`` into the arrays (and matrices) of ``state``; return its
    attributes and history rows. SceneError if there is none or it is of another scene."""
    if not os.path.exists(path):
        raise SceneError(f"--restart: there is no checkpoint {path} (one is written every "
                         f"output.checkpoint_every steps and on SIGTERM, SIGINT or SIGUSR1)")
    options = {"driver": "mpio", "comm": comm} if h5py_is_parallel() else {}
    with h5py.File(path, "r", **options) as f:
        attrs = dict(f.attrs)
        check_belongs(path, attrs, scene)
        nodes = node_block(grid.nx, grid.ownership)
        for name, target in state["nodes"].items():
            target[...] = read_block(f[f"nodes/{name}"], nodes)
        elements = element_block(grid.nx, grid.ny, grid.ownership)
        for name, target in state["elements"].items():
            target[...] = read_block(f[f"elements/{name}"], elements)
        for name, (mat, da) in state["matrices"].items():
            set_matrix_stencil(mat, da, read_block(f[f"matrices/{name}"], nodes))
        history = f["history"][()]
    return attrs, history


def check_belongs(path, attrs, scene):
    if attrs.get("format") != FORMAT or attrs.get("version") != VERSION:
        raise SceneError(f"--restart: {path} is not a pdflow checkpoint of version {VERSION}")
    if attrs["scene_sha256"] != scene_hash(scene):
        raise SceneError(f"--restart: {path} was written for another scene (scene "
                         f"{attrs['scene']!r}, or other --set values): restart with the "
                         f"scene and options it was written with, or run without --restart")
