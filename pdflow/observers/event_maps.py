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

    def panels(self):
        """One panel per event time (events found at one step share it): (time, field, tip,
        zones), in time order."""
        by_time = {}
        for _, t, event, field in self.kept:
            panel = by_time.setdefault(t, (t, field, event["tip"], []))
            panel[3].append((event["zone_start"], event["zone_end"]))
        return [by_time[t] for t in sorted(by_time)]

    def plot(self, outdir, history):
        if not self.kept:
            return
        chosen = sorted(self.kept, key=lambda k: k[1])
        np.savez_compressed(os.path.join(outdir, "damage_event_maps.npz"),
                            x=self.x, y=self.y, damage=np.array([k[3] for k in chosen]),
                            **{key: np.array([k[2][key] for k in chosen])
                               for key in ("time", "tip", "zone_start", "zone_end")})
        panels = self.panels()
        fracture_plots.plot_field_maps(
            os.path.join(outdir, "damage_event_maps.png"), self.x, self.y,
            {t: field for t, field, _, _ in panels}, "damage", "viridis",
            windows=[tip_window(tip, self.grid.nx * self.grid.dx, max(end for _, end in zones))
                     for _, _, tip, zones in panels],
            marks=[{"tip": tip, "zones": zones, "y": self.line_y} for _, _, tip, zones in panels],
            norm=fracture_plots.damage_norm())
