"""Damage maps at the forerunning events: the damage field when a zone detached from the main
crack is first seen (the crack observer's record), in a window around the tip and the zone,
with both marked, on the banded damage scale of the output maps (damage_event_maps.png; the
fields and the events' record in damage_event_maps.npz). Output times fixed in
advance rarely catch an event; this map is taken at the history step that detects it.

The field is gathered to rank 0 at an event's step only; the most forerunning-like events
(the farthest ahead of the tip) are kept, at most ``KEEP``, so memory stays bounded. Maps are
not part of a checkpoint: after a restart they show the events found since."""

import os

import numpy as np

from pdflow import parallel
from pdflow.analysis import fracture_plots
from pdflow.observers.base import Observer
from pdflow.observers.field_maps import tip_window

#: the most events drawn
KEEP = 6

FIGURE, RECORD = "damage_event_maps.png", "damage_event_maps.npz"
#: what the record keeps of each event
EVENT_KEYS = ("tip", "zone_start", "zone_end")


class EventMaps(Observer):
    """``crack``: the run's crack observer (sampled before this one), whose tracker detects
    the events; ``line_y``: the crack line."""

    name = "event_maps"

    def __init__(self, comm, grid, crack, line_y):
        self.comm, self.grid, self.crack, self.line_y = comm, grid, crack, line_y
        self.x = (np.arange(grid.nx) + 0.5) * grid.dx
        self.y = (np.arange(grid.ny) + 0.5) * grid.dx
        self.seen = None
        self.kept = []          # (distance ahead, time, event, damage field), rank 0

    def sample(self, snapshot):
        events = self.crack.tracker.events()
        if self.seen is None:
            self.seen = len(events)      # events before this run's first sample (a restart)
        new = events[self.seen:]
        self.seen = len(events)
        if new:
            field = self.gathered(snapshot.field("damage"))
            if parallel.on_root(self.comm):
                for event in new:
                    self.keep(event, field)
        return []

    def gathered(self, owned):
        """The whole field on rank 0 (None elsewhere)."""
        blocks = parallel.on_root_gathered(self.comm, (self.grid.ownership, owned))
        if blocks is None:
            return None
        field = np.empty((self.grid.ny, self.grid.nx))
        for (xs, xe, ys, ye), block in blocks:
            field[ys:ye, xs:xe] = block
        return field

    def keep(self, event, field):
        self.kept.append((event["distance_ahead"], event["time"], event, field))
        self.kept.sort(key=lambda k: (-k[0], k[1]))
        del self.kept[KEEP:]

    def record(self):
        """What the maps show, as saved in damage_event_maps.npz: x, y, and per kept event
        (in time order) its damage field, time, tip and zone."""
        chosen = sorted(self.kept, key=lambda k: k[1])
        return {"x": self.x, "y": self.y, "damage": np.array([k[3] for k in chosen]),
                "time": np.array([k[1] for k in chosen]),
                **{key: np.array([k[2][key] for k in chosen]) for key in EVENT_KEYS}}

    def plot(self, outdir, history):
        if not self.kept:
            return
        record = self.record()
        np.savez_compressed(os.path.join(outdir, RECORD), **record)
        draw(outdir, record, self.grid.nx * self.grid.dx, self.line_y)


def panels(record):
    """One panel per event time of a record (events found at one step share it): (time,
    field, tip, zones), in time order."""
    by_time = {}
    for k, t in enumerate(record["time"]):
        panel = by_time.setdefault(float(t), (float(t), record["damage"][k],
                                              float(record["tip"][k]), []))
        panel[3].append((float(record["zone_start"][k]), float(record["zone_end"][k])))
    return [by_time[t] for t in sorted(by_time)]


def draw(outdir, record, width, line_y):
    """damage_event_maps.png of a record (``EventMaps.record``, or the .npz read back) on a
    body ``width`` wide with the crack along ``line_y``."""
    shown = panels(record)
    fracture_plots.plot_field_maps(
        os.path.join(outdir, FIGURE), record["x"], record["y"],
        {t: field for t, field, _, _ in shown}, "damage", "viridis",
        windows=[tip_window(tip, width, max(end for _, end in zones))
                 for _, _, tip, zones in shown],
        marks=[{"tip": tip, "zones": zones, "y": line_y} for _, _, tip, zones in shown],
        norm=fracture_plots.damage_norm())
