"""Crack length, tip speed and forerunning events along the crack line (paper section 6).

The half model spans 0 <= x <= W from the symmetry line; material-point column i holds the
points at x = (i + 1/2) dx. The crack may only run along the centreline y = H/2. Input, at
each history step: ``broken_fraction[i]``, the quadrature-weighted share of the bonds that
cross the centreline and are attributed to column i (by the x of the bond's midpoint) that
are broken; so a cracked column means the line is cut there. Bonds across the initial crack
are broken from the start, which is how the initial crack x in [0, a0] enters.

Rules (checkable by hand from ``broken_fraction``):

1. Cracked column: column i is cracked when ``broken_fraction[i] >= threshold`` (default
   0.5: at least half of its crossing bonds are broken). A column with no crossing bonds
   (NaN) is not cracked.
2. Main crack: the run of consecutive cracked columns that starts at column 0 (x = 0), the
   initial crack included. Crack tip: x_tip = (i + 1) dx, the right edge of the last column
   of that run; x_tip = 0 when column 0 is not cracked. Crack length (of the half model) =
   x_tip. Detached zones do not count towards it.
3. Forerunning zone: a run of at least ``min_zone_columns`` consecutive cracked columns
   separated from the main crack by at least one uncracked column, i.e. a damaged zone ahead
   of, and not connected to, the main crack. It spans [zone_start, zone_end) =
   [i_first dx, (i_last + 1) dx).
4. Forerunning event: a forerunning zone that overlaps (shares a column with) neither the
   main crack nor any forerunning zone of the previous update. It is recorded once, at the
   update where it first appears, with ``time``, ``tip`` (x_tip then), ``zone_start``,
   ``zone_end`` and ``distance_ahead = zone_start - x_tip`` (>= dx). A zone that grows out
   of the main crack without a gap is never an event, and neither is the growth or merging
   of a known zone.
5. Joining: the event's zone is followed from update to update as the union of the cracked
   runs overlapping it; ``joined_at`` is the first update time at which it overlaps the
   main crack (None while it stays detached).
6. Tip speed: at each update, the slope of the least-squares line through the crack
   lengths recorded within a window of duration ``window`` centred on it (truncated at the
   ends of the record; default window: a tenth of the recorded duration). Why a fit: the
   length is a staircase quantised to dx that jumps when a forerunning zone joins, so a
   finite difference is either 0 or dx / (update interval); a line fitted over a window
   spanning N column advances averages the staircase to an error of order 1/N.
   ``mean_tip_speed`` is the tip advance divided by the time since propagation began (the
   last update before the length first exceeded its first recorded value);
   ``max_tip_speed`` is the largest windowed speed.

   Running advance: the main crack's advance into columns that were not cracked at the
   previous update, summed over updates (a join's jump over a known zone left out); its
   windowed slope is the speed of the tip cutting the line itself, which the Rayleigh
   speed bounds.

7. Edge damage: a zone that reaches into the last ``edge_columns`` columns (within a horizon
   of the far side x = W, where a reflected wave breaks bonds) is edge damage, reported apart
   (``edge_damage``, once, when it first appears) and never a forerunning event; it is not
   part of the damage front either. Damage front: the right edge of the farthest cracked
   column outside edge damage (the main crack's tip when nothing lies ahead of it).

Events are resolved at the update cadence: a zone that appears and joins between two
updates is not seen. Each update costs O(nx). Pure numpy: no PETSc, no MPI.
"""

import numpy as np


def cracked_columns(broken_fraction, threshold):
    """Rule 1: the columns whose broken fraction reaches the threshold (NaN: not cracked)."""
    with np.errstate(invalid="ignore"):
        return np.asarray(broken_fraction, dtype=float) >= threshold


def cracked_runs(cracked):
    """Maximal runs of consecutive cracked columns as (starts, ends), column indices with the
    end exclusive, in increasing order."""
    edges = np.diff(np.concatenate(([0], cracked.astype(np.int8), [0])))
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)


def main_crack_columns(starts, ends):
    """Rule 2: number of columns of the main crack (the run starting at column 0), 0 if none."""
    return int(ends[0]) if starts.size and starts[0] == 0 else 0


def forerunning_zones(starts, ends, min_zone_columns):
    """Rule 3: the detached runs of at least ``min_zone_columns`` columns, as (starts, ends)."""
    detached = starts > 0
    wide = (ends - starts) >= min_zone_columns
    keep = detached & wide
    return starts[keep], ends[keep]


def run_labels(cracked, starts):
    """Per column, the index of the cracked run holding it (as ordered by ``cracked_runs``),
    -1 where uncracked."""
    first = np.zeros(cracked.size, dtype=int)
    first[starts] = 1
    return np.where(cracked, np.cumsum(first) - 1, -1)


def windowed_slope(times, values, window):
    """Slope of the least-squares line through the samples within ``window`` / 2 of each
    time (times strictly increasing), from cumulative sums (O(n)); NaN where the window
    holds a single sample."""
    t = np.asarray(times, dtype=float)
    v = np.asarray(values, dtype=float)
    # Shift to the first time: the sums then lose fewer digits to cancellation.
    s = t - t[0]
    lo = np.searchsorted(t, t - 0.5 * window, side="left")
    hi = np.searchsorted(t, t + 0.5 * window, side="right")

    def window_sum(a):
        c = np.concatenate(([0.0], np.cumsum(a)))
        return c[hi] - c[lo]

    n = (hi - lo).astype(float)
    st, sv, stt, stv = window_sum(s), window_sum(v), window_sum(s * s), window_sum(s * v)
    slope = np.full(t.size, np.nan)
    fit = n >= 2
    slope[fit] = (n * stv - st * sv)[fit] / (n * stt - st * st)[fit]
    return slope


class CrackTracker:
    """Crack length against time and forerunning events, by the rules of the module docstring.

    ``dx`` column width [m]; ``threshold`` of rule 1; ``min_zone_columns`` of rule 3 (raise
    it to ignore isolated broken columns); ``edge_columns`` of rule 7.
    """

    def __init__(self, dx, threshold=0.5, min_zone_columns=1, edge_columns=0):
        if dx <= 0.0:
            raise ValueError(f"dx must be positive, got {dx}")
        if min_zone_columns < 1:
            raise ValueError(f"min_zone_columns must be at least 1, got {min_zone_columns}")
        self.dx = float(dx)
        self.threshold = float(threshold)
        self.min_zone_columns = int(min_zone_columns)
        self.edge_columns = int(edge_columns)
        self._edge = []         # edge-damage zones, when first seen
        self._fronts = []
        self._times = []
        self._lengths = []
        self._running = []      # the running advance (rule 6) at every update
        self._events = []
        self._extents = []      # per event, the columns [s, e) of its zone at the last update
        self._known = None      # columns of the main crack and zones at the previous update

    def update(self, t, broken_fraction):
        """Record the crack at time ``t`` (strictly after the previous update) from the broken
        fraction per column; returns the crack length x_tip [m]."""
        if self._times and t <= self._times[-1]:
            raise ValueError(f"update times must increase: {t} after {self._times[-1]}")
        cracked = cracked_columns(broken_fraction, self.threshold)
        if cracked.ndim != 1 or (self._known is not None and cracked.size != self._known.size):
            raise ValueError(f"broken_fraction must be 1D of a fixed length, got {cracked.shape}")
        starts, ends = cracked_runs(cracked)
        n_main = main_crack_columns(starts, ends)
        tip = n_main * self.dx
        labels = run_labels(cracked, starts)
        self._follow_events(t, starts, ends, labels)
        zone_starts, zone_ends = forerunning_zones(starts, ends, self.min_zone_columns)
        at_edge = zone_ends > cracked.size - self.edge_columns
        self._detect_edge_damage(t, zone_starts[at_edge], zone_ends[at_edge])
        self._detect_events(t, n_main, zone_starts[~at_edge], zone_ends[~at_edge])
        known = np.zeros(cracked.size, dtype=bool)
        known[:n_main] = True
        for s, e in zip(zone_starts, zone_ends):
            known[s:e] = True
        self._running.append(self._running_advance(n_main))
        self._known = known
        inner = ends[ends <= cracked.size - self.edge_columns] if at_edge.any() else ends
        self._fronts.append(float(max(inner.max(initial=0), n_main) * self.dx))
        self._times.append(float(t))
        self._lengths.append(tip)
        return tip

    def _running_advance(self, n_main):
        """Rule 6's running advance after this update: the previous one plus the new main
        columns that nothing cracked held at the previous update."""
        if self._known is None:
            return 0.0
        before = int(round(self._lengths[-1] / self.dx))
        cut = np.count_nonzero(~self._known[before:n_main]) if n_main > before else 0
        return self._running[-1] + cut * self.dx

    def _detect_edge_damage(self, t, zone_starts, zone_ends):
        """Rule 7: edge zones overlapping nothing known at the previous update."""
        for s, e in zip(zone_starts, zone_ends):
            if self._known is not None and self._known[s:e].any():
                continue
            self._edge.append({"time": float(t), "zone_start": float(s * self.dx),
                               "zone_end": float(e * self.dx)})

    def _follow_events(self, t, starts, ends, labels):
        """Rule 5 for the events still detached: grow each to the runs now overlapping it and
        mark it joined when one of them is the main crack (run 0 starting at column 0)."""
        for event, extent in zip(self._events, self._extents):
            if event["joined_at"] is not None:
                continue
            runs = np.unique(labels[extent[0]:extent[1]])
            runs = runs[runs >= 0]
            if runs.size == 0:
                continue    # the zone's columns dropped below the threshold: keep its extent
            if starts[runs[0]] == 0:
                event["joined_at"] = float(t)
            extent[:] = [int(starts[runs].min()), int(ends[runs].max())]

    def _detect_events(self, t, n_main, zone_starts, zone_ends):
        """Rule 4: the zones overlapping nothing known at the previous update are events."""
        for s, e in zip(zone_starts, zone_ends):
            if self._known is not None and self._known[s:e].any():
                continue
            self._events.append({
                "time": float(t),
                "tip": float(n_main * self.dx),
                "zone_start": float(s * self.dx),
                "zone_end": float(e * self.dx),
                # From the column count: an exact multiple of dx, free of cancellation.
                "distance_ahead": float((s - n_main) * self.dx),
                "joined_at": None,
            })
            self._extents.append([int(s), int(e)])

    def to_dict(self):
        """The whole state as JSON-safe data, from which ``from_dict`` continues exactly."""
        return {"dx": self.dx, "threshold": self.threshold,
                "min_zone_columns": self.min_zone_columns, "edge_columns": self.edge_columns,
                "times": list(self._times), "lengths": list(self._lengths),
                "running": list(self._running),
                "fronts": list(self._fronts), "edge_damage": [dict(e) for e in self._edge],
                "events": self.events(),
                "extents": [list(extent) for extent in self._extents],
                "known": None if self._known is None else self._known.tolist()}

    @classmethod
    def from_dict(cls, state):
        tracker = cls(state["dx"], state["threshold"], state["min_zone_columns"],
                      state["edge_columns"])
        tracker._times, tracker._lengths = list(state["times"]), list(state["lengths"])
        # a record from before the running advance: every advance counted as the tip's own
        tracker._running = list(state.get("running", np.subtract(state["lengths"],
                                                                  state["lengths"][:1])))
        tracker._fronts = list(state["fronts"])
        tracker._edge = [dict(e) for e in state["edge_damage"]]
        tracker._events = [dict(event) for event in state["events"]]
        tracker._extents = [list(extent) for extent in state["extents"]]
        if state["known"] is not None:
            tracker._known = np.array(state["known"], dtype=bool)
        return tracker

    def front(self):
        """The damage front at the last update [m] (rule 7)."""
        return self._fronts[-1]

    def fronts(self):
        """The damage front at every update [m]."""
        return np.array(self._fronts)

    def length(self):
        """The crack length at the last update [m]."""
        return self._lengths[-1]

    def lengths(self):
        """(times, crack lengths) of all updates, as float arrays [s], [m]."""
        return np.array(self._times), np.array(self._lengths)

    def events(self):
        """The forerunning events in order of appearance, as JSON-safe dicts (copies)."""
        return [dict(event) for event in self._events]

    def default_window(self):
        """A tenth of the recorded duration (rule 6)."""
        return 0.1 * (self._times[-1] - self._times[0]) if self._times else 0.0

    def tip_speed(self, window=None):
        """(times, tip speed [m/s]) by rule 6; NaN where the window holds a single update."""
        times, lengths = self.lengths()
        if times.size == 0:
            return times, lengths
        return times, windowed_slope(times, lengths, self._window(window))

    def running_speed(self, window=None):
        """(times, speed of the running advance [m/s]) by rule 6's window: the tip's own speed,
        joins left out."""
        times = np.array(self._times)
        if times.size == 0:
            return times, times
        return times, windowed_slope(times, np.array(self._running), self._window(window))

    def trailing_speed(self, window):
        """The tip speed at the last update from the updates within ``window`` before it (a
        least-squares line, as rule 6 but looking back only, so that it is known as the run
        goes); NaN with a single update in the window."""
        times, lengths = self.lengths()
        if times.size == 0:
            return float("nan")
        first = int(np.searchsorted(times, times[-1] - window, side="left"))
        return float(windowed_slope(times[first:], lengths[first:], np.inf)[-1])

    def _window(self, window):
        return self.default_window() if window is None else float(window)

    def mean_tip_speed(self):
        """Tip advance over the time since propagation began (rule 6); 0 if it never began,
        None before the first update."""
        times, lengths = self.lengths()
        if times.size == 0:
            return None
        advanced = np.flatnonzero(lengths > lengths[0])
        if advanced.size == 0:
            return 0.0
        onset = times[advanced[0] - 1]
        return float((lengths[-1] - lengths[0]) / (times[-1] - onset))

    def summary(self, window=None):
        """JSON-safe digest: final length, events, mean and max tip speed (None if unknown)."""
        times, lengths = self.lengths()
        _, speed = self.tip_speed(window)
        finite = speed[np.isfinite(speed)]
        _, running = self.running_speed(window)
        running = running[np.isfinite(running)]
        return {
            "rule": f"column cracked when broken_fraction >= {self.threshold}; crack length = "
                    "right edge of the cracked run connected to x = 0",
            "dx": self.dx,
            "threshold": self.threshold,
            "min_zone_columns": self.min_zone_columns,
            "crack_length_initial": float(lengths[0]) if times.size else None,
            "crack_length_final": float(lengths[-1]) if times.size else None,
            "forerunning_events": self.events(),
            "edge_damage": [dict(e) for e in self._edge],
            "damage_front_final": self._fronts[-1] if self._fronts else None,
            "mean_tip_speed": self.mean_tip_speed(),
            "max_tip_speed": float(finite.max()) if finite.size else None,
            "max_running_speed": float(running.max()) if running.size else None,
            "running_advance": self._running[-1] if self._running else None,
            "speed_window": self._window(window),
        }
