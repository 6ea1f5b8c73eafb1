"""What carries a damage front: its arrival at points of the crack line against the arrival
of a P wave, of a crack tip running at the Rayleigh speed and of a pore-pressure diffusion
front, all sent from the initial crack's tip at t = 0.

A running crack tip cannot outrun the Rayleigh wave, so a damage front that reaches x before
a0 + c_R t does was carried there by something else: by the stress wave (it cannot arrive
before a0 + c_p t either) or by pore pressure diffusing ahead, whose front is at
a0 + sqrt(4 D t). Pure numpy.
"""

import numpy as np


def value_at(times, values, t):
    """The value of the last history row at or before t (NaN before the first)."""
    k = np.searchsorted(times, t * (1.0 + 1e-9), side="right") - 1
    return float(values[k]) if k >= 0 else float("nan")


def first_arrival(times, front, x):
    """The first time the front is at or beyond x (NaN if never)."""
    passed = np.flatnonzero(np.asarray(front) >= x)
    return float(times[passed[0]]) if passed.size else float("nan")


def front_arrivals(times, front, a0, positions, c_p, c_R, diffusivity=None):
    """Per position x: the front's arrival, and those of the P wave (x - a0) / c_p, of a tip
    at c_R, (x - a0) / c_R, and of diffusion (x - a0)^2 / (4 D) (None when dry), with the
    verdict: "running tip" when the front arrives no earlier than a tip at c_R could,
    otherwise "wave" or "pore pressure", whichever front had reached x by then (the wave
    first when both had)."""
    rows = []
    for x in positions:
        t = first_arrival(times, front, x)
        if not np.isfinite(t):
            continue
        d = x - a0
        row = {"x": float(x), "time": t, "p_wave": d / c_p, "rayleigh_tip": d / c_R,
               "diffusion": None if diffusivity is None else d * d / (4.0 * diffusivity)}
        if t >= row["rayleigh_tip"]:
            row["carried_by"] = "running tip"
        elif t >= row["p_wave"]:
            row["carried_by"] = "wave"
        elif row["diffusion"] is not None and t >= row["diffusion"]:
            row["carried_by"] = "pore pressure"
        else:
            row["carried_by"] = "ahead of every front"
        rows.append(row)
    return rows
