"""The bonds at the initial crack's tip, one by one: when each bond across the crack line in
the first ``columns`` columns ahead of the tip breaks (``output.tip_bonds``).

The crack observer sees a column as cracked when the quadrature-weighted broken share of its
bonds reaches the threshold; this log shows what is under that share: which bonds (offset,
length in dx, the row of the end below the line, the quadrature weight) go at which time, so
that a growth load can be split into the load that breaks a column's shortest bond and the
load that breaks enough of it to count. Each bond is listed once, from its end below the line;
a bond not broken by the end has time null. The times are those of the history steps
(``output.history_every``) at which a bond was first seen broken.
"""

import numpy as np

from pdflow import parallel
from pdflow.observers.base import Observer
from pdflow.peridynamics import fracture, osb


class TipBonds(Observer):
    name = "tip_bonds"

    def __init__(self, comm, grid, solid, line_y, tip_x, columns):
        self.comm, self.solid = comm, solid
        crossing, midpoint = fracture.crossing_masks(grid, solid.family, line_y)
        column = np.floor(midpoint / grid.dx).astype(int)
        first = int(np.floor(tip_x / grid.dx + 1e-9))
        _, y = grid.owned_coordinates()
        below = np.broadcast_to(y < line_y, crossing.shape)
        ahead = (column >= first) & (column < first + columns)
        self.k, self.j, self.i = np.nonzero(crossing & below & ahead)
        family = solid.family
        weights = np.zeros(crossing.shape)
        for k in range(family.size):
            weights[k] = family.factors[k] * solid.vol[osb.shifted(grid.owned,
                                                                   family.offsets[k])]
        self.bonds = [{"column": int(column[k, j, i] - first),
                       "offset": [int(v) for v in family.offsets[k]],
                       "length": float(family.lengths[k] / grid.dx),
                       "row": int(grid.ys + j), "weight": float(weights[k, j, i])}
                      for k, j, i in zip(self.k, self.j, self.i)]
        self.broken_at = [None] * len(self.bonds)

    def sample(self, snapshot):
        intact = self.solid.intact[self.k, self.j, self.i]
        for n in np.flatnonzero(intact == 0):
            if self.broken_at[n] is None:
                self.broken_at[n] = float(snapshot.t)
        return []

    def results(self, history):
        mine = [dict(bond, time=t) for bond, t in zip(self.bonds, self.broken_at)]
        found = [bond for part in parallel.gathered(self.comm, mine) for bond in part]
        found.sort(key=lambda b: (b["column"], b["length"], b["row"], b["offset"]))
        return {"tip_bonds": found}

    def describe(self, results):
        bonds = results["tip_bonds"]
        broken = sum(b["time"] is not None for b in bonds)
        return [f"tip bonds: {broken} of {len(bonds)} broken in the "
                f"{1 + max((b['column'] for b in bonds), default=-1)} columns ahead of the tip"]

    def state(self):
        """The broken bonds of all ranks, by row, column and offset (collective: the
        checkpoint's attribute is the same on all ranks, whatever owns each bond)."""
        mine = [[b["row"], b["column"], *b["offset"], t]
                for b, t in zip(self.bonds, self.broken_at) if t is not None]
        return {"broken": [bond for part in parallel.gathered(self.comm, mine)
                           for bond in part]}

    def restore(self, state):
        times = {tuple(bond[:4]): bond[4] for bond in state["broken"]}
        self.broken_at = [times.get((b["row"], b["column"], *b["offset"]))
                          for b in self.bonds]
