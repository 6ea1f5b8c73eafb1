"""The fluid lag of a crack under a cavitation floor: the end of the crack that the liquid
has not reached, held at the floor and filled with vapour (``ThetaStep._cavitate``).

``liquid_front`` is the position along the crack line of the first column, counted from
x = 0 (the mouth on the symmetry line), one of whose two nodes either side of the line holds
vapour; the crack's length without vapour if none does. ``results.fluid_lag`` sets it against
the main crack's length at the end: the lag is crack_length - liquid_front.
"""

import numpy as np

from pdflow import parallel
from pdflow.observers.base import Observer


class FluidLag(Observer):
    name = "fluid_lag"
    reserved = ("liquid_front",)

    def __init__(self, comm, grid, flow, rows):
        self.comm, self.grid, self.flow, self.rows = comm, grid, flow, rows

    @property
    def columns(self):
        return ["liquid_front"]

    def sample(self, snapshot):
        grid = self.grid
        vapour = self.flow.vapour()
        dry = np.zeros(grid.nx_local, dtype=bool)
        for row in self.rows:
            if grid.ys <= row < grid.ye:
                dry |= vapour[row - grid.ys] > 0.0
        columns = np.flatnonzero(dry)
        first = grid.xs + int(columns[0]) if columns.size else grid.nx
        return [parallel.smallest(self.comm, first) * grid.dx]

    def results(self, history):
        front = float(history.column("liquid_front")[-1])
        crack = float(history.column("crack_length")[-1]) \
            if "crack_length" in history.columns else None
        lag = None if crack is None else max(crack - front, 0.0)
        return {"fluid_lag": {"liquid_front": front, "crack_length": crack, "lag": lag}}

    def describe(self, results):
        r = results["fluid_lag"]
        if r["lag"] is None:
            return [f"liquid front at {r['liquid_front']:.4g} m"]
        return [f"fluid lag {r['lag']:.4g} m: liquid front at {r['liquid_front']:.4g} m of "
                f"the crack's {r['crack_length']:.4g} m"]
