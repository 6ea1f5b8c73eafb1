"""Reductions over the ranks of a run: how a rank's share of a result becomes the result
(and the one halo exchange done on numpy arrays, ``broadcast_to_leaves``).

Physics modules compute on a rank's owned points and know nothing of MPI; observers, the
health check and the build step bring the shares together through these functions, so a
reader finds every place where results cross ranks by looking for this module. Each is
collective over ``comm`` (every rank calls it, in the same order).
"""

import numpy as np
from mpi4py import MPI


def total(comm, values):
    """The sum over ranks of a number or an array (a new float64 array for an array)."""
    if np.ndim(values) == 0 and not isinstance(values, np.ndarray):
        return comm.allreduce(values, op=MPI.SUM)
    local = np.ascontiguousarray(values, dtype=float)
    result = np.empty_like(local)
    comm.Allreduce(local, result, op=MPI.SUM)
    return result


def largest(comm, value):
    """The largest of each rank's number."""
    return comm.allreduce(value, op=MPI.MAX)


def smallest(comm, value):
    """The smallest of each rank's number."""
    return comm.allreduce(value, op=MPI.MIN)


def largest_each(comm, values):
    """Elementwise maxima over ranks of an integer or float array of one shape on every rank."""
    local = np.ascontiguousarray(values)
    result = np.empty_like(local)
    comm.Allreduce(local, result, op=MPI.MAX)
    return result


def anywhere(comm, flag):
    """True if any rank's flag is."""
    return bool(comm.allreduce(bool(flag), op=MPI.LOR))


def smallest_with_owner(comm, value):
    """(smallest value, rank holding it): ties go to the lowest rank."""
    return comm.allreduce((value, comm.rank), op=MPI.MIN)


def largest_record(comm, record):
    """The largest of each rank's tuple (compared as tuples: first entry first)."""
    return max(comm.allgather(record))


def gathered(comm, value):
    """Every rank's value, in rank order, on every rank."""
    return comm.allgather(value)


def on_root_gathered(comm, value):
    """Every rank's value, in rank order, on rank 0 (None elsewhere)."""
    return comm.gather(value, root=0)


def from_rank(comm, value, root):
    """``value`` as rank ``root`` has it, on every rank."""
    return comm.bcast(value, root=root)


def world():
    """All ranks of the job (MPI_COMM_WORLD)."""
    return MPI.COMM_WORLD


def on_root(comm):
    """True on the rank that writes files and prints (rank 0)."""
    return comm.rank == 0


def broadcast_to_leaves(sf, array):
    """Each root's value onto its leaves, in place in one float64 or float32 array: the star
    forest ``sf`` maps ghost entries (leaves) to the owned entries (roots) of the same array
    on their owners. Collective over sf's ranks."""
    unit = MPI.FLOAT if array.dtype == np.float32 else MPI.DOUBLE
    sf.bcastBegin(unit, array, array, MPI.REPLACE)
    sf.bcastEnd(unit, array, array, MPI.REPLACE)
