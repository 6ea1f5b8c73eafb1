"""Point probes: the value of a field at the material point nearest a given position.

The rank that owns the point reads it; one reduction per sample brings every probe to all
ranks (a probe costs a few bytes of an allreduce, not a gather of the field).
"""

import numpy as np
from mpi4py import MPI

FIELD_COMPONENT = {"u_x": ("displacement", 0), "u_y": ("displacement", 1),
                   "v_x": ("velocity", 0), "v_y": ("velocity", 1),
                   "dilatation": ("dilatation", None), "pressure": ("pressure", None),
                   "damage": ("damage", None)}


class Probes:
    """The scene's probes, located once on their owning ranks."""

    def __init__(self, comm, grid, scene_probes):
        self.comm = comm
        self.names = [p["name"] for p in scene_probes]
        self.specs = [(FIELD_COMPONENT[p["field"]], grid.owned_index(*p["at"]))
                      for p in scene_probes]

    def sample(self, snapshot):
        """Probe values of a snapshot (its owned fields, read where this rank owns a probe)."""
        local = np.zeros(len(self.specs))
        for k, ((field, component), index) in enumerate(self.specs):
            if index is not None:
                value = snapshot.field(field)[index]
                local[k] = value if component is None else value[component]
        total = np.zeros_like(local)
        self.comm.Allreduce(local, total, op=MPI.SUM)
        return total
