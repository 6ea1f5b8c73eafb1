"""The crack along its line: crack length (the main crack, connected to x = 0), damage front
(the farthest cracked column, forerunning zones included, edge damage not), tip speed and broken bonds in the
history, the
crack record (tip, forerunning events, tip speed) in the results, Fig. 6.6 of one case as a
figure, and a warning when the tip outruns the solid's Rayleigh wave.

Per column, the broken share of the bonds across the line (reduced over ranks) feeds a
``CrackTracker`` (``pdflow.analysis.cracks``, where the rules are stated), whose record is
part of a checkpoint. The history's ``tip_speed`` is the tracker's trailing speed over
``speed_window`` (known as the run goes); the results' speeds are its centred ones. A
running crack tip cannot move faster than the Rayleigh speed c_R of the solid: damage that
spreads faster is carried ahead by something else (a wave, pore pressure), and the warning
says so.
"""

import os

import numpy as np

from pdflow import parallel
from pdflow.analysis import fracture_plots
from pdflow.analysis.cracks import CrackTracker
from pdflow.observers.base import Observer
from pdflow.peridynamics import fracture


FIGURE = "crack_length.png"


def crack_case(label, times, lengths, fronts, events, marks):
    """One run's curves of the crack-length figure (``fracture_plots.plot_crack_lengths``)."""
    return {"label": label, "times": times, "lengths": lengths, "fronts": fronts,
            "events": events, "marks": marks}


def draw(outdir, cases, title=None):
    """crack_length.png of one run or several (``crack_case``); the figure."""
    return fracture_plots.plot_crack_lengths(os.path.join(outdir, FIGURE), cases, title)


class Crack(Observer):
    """``line_y``: the crack line; ``critical_stretch``: the summary's record of s_c (used,
    formula, the consistent and the printed values); ``marks``: times marked on the curve."""

    name = "crack"
    reserved = ("crack_length", "damage_front", "tip_speed", "broken_bonds")

    def __init__(self, comm, grid, solid, line_y, threshold, critical_stretch, label, marks,
                 speed_window, rayleigh_speed):
        self.comm, self.grid, self.solid = comm, grid, solid
        self.crossing, midpoint = fracture.crossing_masks(grid, solid.family, line_y)
        self.column_of_bond = np.clip(np.floor(midpoint / grid.dx).astype(int), 0, grid.nx - 1)
        # within a horizon of the far side a reflected wave breaks bonds: edge damage
        edge = int(np.ceil(solid.family.horizon / grid.dx - 1e-9))
        self.tracker = CrackTracker(grid.dx, threshold=threshold, edge_columns=edge)
        self.critical_stretch = critical_stretch
        self.label, self.marks = label, marks
        self.speed_window, self.rayleigh_speed = speed_window, rayleigh_speed

    @property
    def columns(self):
        return ["crack_length", "damage_front", "tip_speed", "broken_bonds"]

    def broken_fraction(self):
        """Per column, the broken share of the bonds across the line (0 without any)."""
        solid, grid = self.solid, self.grid
        broken, total = fracture.broken_fraction_by_column(
            solid.vol, solid.family, grid.owned, solid.intact, self.crossing,
            self.column_of_bond, grid.nx)
        broken, total = parallel.total(self.comm, broken), parallel.total(self.comm, total)
        return np.divide(broken, total, out=np.zeros_like(total), where=total > 0)

    def sample(self, snapshot):
        """[crack length, damage front (the right edge of the farthest cracked column),
        trailing tip speed, bonds broken so far] at the snapshot's time."""
        self.tracker.update(snapshot.t, self.broken_fraction())
        _, lengths = self.tracker.lengths()
        speed = self.tracker.trailing_speed(self.speed_window)
        return [lengths[-1], self.tracker.front(), 0.0 if np.isnan(speed) else speed,
                parallel.total(self.comm, self.solid.broken_total)]

    def results(self, history):
        speeds = np.asarray(history.column("tip_speed"))
        fastest = float(speeds.max()) if speeds.size else 0.0
        _, running = self.tracker.running_speed(self.speed_window)
        running = float(np.max(running[np.isfinite(running)], initial=0.0))
        return {**self.tracker.summary(), "critical_stretch": self.critical_stretch,
                "tip_speed": {"trailing_window": self.speed_window, "max_trailing": fastest,
                              "max_running": running, "rayleigh_speed": self.rayleigh_speed,
                              "max_over_rayleigh": fastest / self.rayleigh_speed,
                              "running_over_rayleigh": running / self.rayleigh_speed}}

    def warnings(self, results):
        speed = results["tip_speed"]
        c_R = f"the Rayleigh speed {speed['rayleigh_speed']:.4g} m/s of the solid"
        if speed["running_over_rayleigh"] > 1.0:
            return [f"the crack tip cut the line at up to {speed['max_running']:.4g} m/s, "
                    f"{speed['running_over_rayleigh']:.2f} times {c_R}: a running tip cannot; "
                    f"the damage is carried ahead by something else (a wave, pore pressure)"]
        if speed["max_over_rayleigh"] > 1.0:
            return [f"the main crack grew at up to {speed['max_trailing']:.4g} m/s, "
                    f"{speed['max_over_rayleigh']:.2f} times {c_R}, by joining damage zones "
                    f"ahead of it; its tip's own advance stayed below (at most "
                    f"{speed['max_running']:.4g} m/s)"]
        return []

    def describe(self, results):
        events, edge = results["forerunning_events"], results["edge_damage"]
        return [f"crack length {results['crack_length_final']:.4g} m (half model), damage "
                f"front {results['damage_front_final']:.4g} m, {len(events)} forerunning "
                f"event(s)" + "".join(f"; at {e['time']:.4g} s, {e['distance_ahead']:.4g} m "
                                      f"ahead" for e in events)
                + ("; edge damage at " + ", ".join(f"{e['time']:.4g} s" for e in edge)
                   if edge else "")]

    def plot(self, outdir, history):
        times, lengths = self.tracker.lengths()
        draw(outdir, [crack_case(self.label, times, lengths, self.tracker.fronts(),
                                 self.tracker.events(), self.marks)])

    def state(self):
        return self.tracker.to_dict()

    def restore(self, state):
        self.tracker = CrackTracker.from_dict(state)
