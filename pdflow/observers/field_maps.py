"""Damage and pore-pressure maps at output times (the paper's Figs. 6.1-6.5), drawn from the
run's fields.h5 at the end of a run: in a window that follows the main crack's tip, with the
tip and the forerunning zones detached from it at that time marked, damage on a banded
scale on which a point beside a cracked line (damage 0.39) stands out."""

import os

import numpy as np

from pdflow.analysis import fracture_plots
from pdflow.io.fields import read_field
from pdflow.observers.base import Observer

#: field -> (colour-bar label, colour map, limits)
MAPS = {"damage": ("damage", "viridis", (0.0, 1.0)),
        "pressure": ("pore pressure [Pa]", "coolwarm", (None, None))}

#: the window's width, and how much of it lies behind the main tip
WINDOW, BEHIND = 0.8, 0.2


def tip_window(tip, size, reach=0.0):
    """The x range of a map WINDOW wide (at most the body's ``size``): a fifth of it behind the
    main tip, or less so that it reaches ``reach`` (a far zone's end), the tip still in it."""
    width = min(WINDOW, size)
    start = min(max(tip - BEHIND * width, reach + 0.05 * width - width), tip - 0.05 * width)
    start = min(max(start, 0.0), size - width)
    return start, start + width


def read_times(path):
    """The output times of a fields.h5."""
    import h5py
    with h5py.File(path, "r") as f:
        return f["times"][()]


def maps_wanted(output, fields):
    """{field: the times of its maps (empty: every output)} of the mapped fields among the
    ``fields`` written, from the scene's ``output`` section."""
    return {name: output[f"{name}_map_times"] for name in MAPS if name in fields}


def framing(t, times, lengths, events, width, line_y):
    """(x window, marks) of the map at time t, from the crack record: the main tip's length
    at each of ``times`` and the forerunning ``events``."""
    k = max(int(np.searchsorted(times, t * (1.0 + 1e-12), side="right")) - 1, 0)
    tip = float(lengths[k]) if len(lengths) else 0.0
    zones = [(e["zone_start"], e["zone_end"]) for e in events
             if e["time"] <= t and (e["joined_at"] is None or e["joined_at"] > t)]
    return tip_window(tip, width), {"tip": tip, "zones": zones, "y": line_y}


def draw(outdir, h5, x, y, wanted, frame):
    """<field>_maps.png in outdir of each ``wanted`` field (``maps_wanted``) of the fields.h5
    ``h5``, each map framed by ``frame(t)`` -> (x window, marks)."""
    output_times = list(read_times(h5))
    for name, times in wanted.items():
        label, cmap, limits = MAPS[name]
        # outputs fall on whole steps: take the written time nearest each wanted one
        nearest = sorted({int(np.argmin(np.abs(np.subtract(output_times, t))))
                          for t in (times or output_times)})
        maps = {output_times[k]: read_field(h5, name, k) for k in nearest}
        if name == "pressure":      # a diverging scale centred on 0: suction reads blue
            largest = max(float(np.abs(field).max()) for field in maps.values())
            limits = (-largest, largest)
        framed = [frame(t) for t in maps]
        fracture_plots.plot_field_maps(
            os.path.join(outdir, f"{name}_maps.png"), x, y, maps, label, cmap, *limits,
            windows=[w for w, _ in framed], marks=[m for _, m in framed],
            norm=fracture_plots.damage_norm() if name == "damage" else None)


class FieldMaps(Observer):
    """``wanted``: {field: the times of its maps (empty: every output)} of the fields that
    are written; ``crack``: the run's crack observer, whose record places the windows and
    the marks; ``line_y``: the crack line."""

    name = "field_maps"

    def __init__(self, grid, wanted, crack, line_y):
        self.x = (np.arange(grid.nx) + 0.5) * grid.dx
        self.y = (np.arange(grid.ny) + 0.5) * grid.dx
        self.wanted, self.crack, self.line_y = wanted, crack, line_y
        self.width = grid.nx * grid.dx

    def window_and_marks(self, t):
        """The x window and the marks of the map at time t, from the crack record."""
        tracker = self.crack.tracker
        times, lengths = tracker.lengths()
        return framing(t, times, lengths, tracker.events(), self.width, self.line_y)

    def plot(self, outdir, history):
        draw(outdir, os.path.join(outdir, "fields.h5"), self.x, self.y, self.wanted,
             self.window_and_marks)
