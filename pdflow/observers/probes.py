"""Point probes: the value of a field at the material point nearest a given position.

The rank that owns the point reads it; one reduction per sample brings every probe to all
ranks (a probe costs a few bytes of a reduction, not a gather of the field).
"""

import os

import numpy as np

from pdflow import parallel
from pdflow.analysis import plots
from pdflow.errors import SceneError
from pdflow.observers.base import Observer
from pdflow.scene.schema import shown

FIELD_COMPONENT = {"u_x": ("displacement", 0), "u_y": ("displacement", 1),
                   "v_x": ("velocity", 0), "v_y": ("velocity", 1),
                   "dilatation": ("dilatation", None), "pressure": ("pressure", None),
                   "damage": ("damage", None)}


FIGURE = "probes.png"


def probes_title(scene_name):
    return f"{scene_name}: probes"


class Probes(Observer):
    """The scene's probes, located once on their owning ranks; ``reserved``: the history
    columns the other observers may write, which no probe may be named."""

    name = "probes"

    def __init__(self, comm, grid, scene_probes, title, reserved):
        for k, probe in enumerate(scene_probes):
            if probe["name"] in reserved:
                raise SceneError(f"probes[{k}].name = {shown(probe['name'])}: a history column "
                                 f"of its own ({', '.join(reserved)}); choose another name")
        self.comm, self.probes, self.title = comm, scene_probes, title
        self.names = [p["name"] for p in scene_probes]
        self.specs = [(FIELD_COMPONENT[p["field"]], grid.owned_index(*p["at"]))
                      for p in scene_probes]

    @property
    def columns(self):
        return list(self.names)

    def sample(self, snapshot):
        """Probe values of a snapshot (its owned fields, read where this rank owns a probe)."""
        local = np.zeros(len(self.specs))
        for k, ((field, component), index) in enumerate(self.specs):
            if index is not None:
                value = snapshot.field(field)[index]
                local[k] = value if component is None else value[component]
        return parallel.total(self.comm, local)

    def plot(self, outdir, history):
        if not self.probes:
            return
        series = {name: history.column(name) for name in self.names}
        plots.plot_probes(os.path.join(outdir, FIGURE), history.column("time"), self.probes,
                          series, self.title)
