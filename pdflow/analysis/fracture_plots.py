"""PNG figures of the forerunning-fracture runs (paper section 6): field maps at chosen times
(Figs. 6.1-6.5) and crack length against time (Fig. 6.6).

Rank 0 only, matplotlib with the Agg backend; the callers pass arrays they gathered or read
back from HDF5. Each function saves the PNG and returns the (closed) figure, so a caller or
a test can inspect its panels and artists.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

# Width of one field-map figure [in]; panel heights follow the specimen's aspect ratio.
MAP_WIDTH = 8.0


def time_label(t):
    """A time as the paper prints it, e.g. 2.77e-4 -> '2.77 x 10^-4 s' in mathtext."""
    if t == 0.0:
        return "0 s"
    exponent = int(np.floor(np.log10(abs(t))))
    mantissa = t / 10.0 ** exponent
    return rf"${mantissa:.3g}\times10^{{{exponent}}}$ s"


def time_series(fields_by_time):
    """(time, field) pairs from a mapping time -> field or a sequence of pairs."""
    items = fields_by_time.items() if hasattr(fields_by_time, "items") else fields_by_time
    return [(float(t), np.ma.masked_invalid(np.asarray(f, dtype=float))) for t, f in items]


#: damage bands: a point beside a cracked line (7/18 = 0.39 at m_r = 2) stands out from the
#: faint damage of the next row (1/18) and from a broken point's (above 1/2)
DAMAGE_LEVELS = (0.0, 0.02, 0.1, 0.2, 0.3, 0.45, 0.6, 1.0)


def damage_norm():
    """A banded colour scale for damage maps (``DAMAGE_LEVELS``)."""
    from matplotlib.colors import BoundaryNorm
    return BoundaryNorm(DAMAGE_LEVELS, ncolors=256)


def plot_field_maps(path, x, y, fields_by_time, label, cmap, vmin=None, vmax=None,
                    windows=None, marks=None, norm=None):
    """One panel per time (top to bottom) of a 2D field on the point grid, each titled with
    its time, equal aspect, one shared colorbar; the form of the paper's Figs. 6.1, 6.2, 6.4
    (damage, pass vmin=0, vmax=1, or ``norm=damage_norm()``) and 6.3, 6.5 (pore pressure).

    ``x`` (nx), ``y`` (ny): point coordinates (cell centres); each field (ny, nx), row j at
    y[j]. Unset limits span all panels, so that one colorbar reads every panel. ``windows``:
    per panel the x range (x0, x1) shown (a window following the crack tip), None for all;
    ``marks``: per panel {"tip": x, "zones": [(start, end), ...]}: the main crack's tip (a
    solid line) and the forerunning zones (bars), drawn on the crack line at ``marks_y``.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    series = time_series(fields_by_time)
    if not series:
        raise ValueError("plot_field_maps needs at least one field")
    for t, field in series:
        if field.shape != (y.size, x.size):
            raise ValueError(f"field at t = {t} has shape {field.shape}, expected "
                             f"(ny, nx) = {(y.size, x.size)}")
    vmin = min(float(f.min()) for _, f in series) if vmin is None else vmin
    vmax = max(float(f.max()) for _, f in series) if vmax is None else vmax
    shown = [w[1] - w[0] for w in (windows or []) if w is not None]
    width = max(shown) if shown else np.ptp(x)
    aspect = np.ptp(y) / max(width, np.finfo(float).tiny)
    # Room for a title above each panel and the shared colorbar at the right.
    panel_height = 0.78 * MAP_WIDTH * aspect + 0.55
    name = label.split(" [")[0]      # the titles name the field; its unit is on the colorbar
    fig, axes = plt.subplots(len(series), 1, figsize=(MAP_WIDTH, panel_height * len(series)),
                             squeeze=False, sharex=windows is None, layout="constrained")
    limits = {"norm": norm} if norm is not None else {"vmin": vmin, "vmax": vmax}
    for k, (ax, (t, field)) in enumerate(zip(axes[:, 0], series)):
        # shading="nearest": x and y are the points, each owns the cell around it.
        mesh = ax.pcolormesh(x, y, field, cmap=cmap, shading="nearest", rasterized=True,
                             **limits)
        ax.set_aspect("equal")
        if windows is not None and windows[k] is not None:
            ax.set_xlim(*windows[k])
        if marks is not None and marks[k] is not None:
            draw_marks(ax, marks[k])
        ax.set_title(f"{name} at {time_label(t)}", fontsize="medium")
        ax.set_ylabel("y [m]")
    axes[-1, 0].set_xlabel("x [m]")
    colorbar = fig.colorbar(mesh, ax=axes[:, 0].tolist(), label=label, shrink=0.9)
    colorbar.formatter.set_powerlimits((-3, 4))     # pressures in MPa read as x 10^6
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return fig


def draw_marks(ax, marks):
    """The main tip (a white line across the specimen) and the forerunning zones (red bars
    on the crack line) of one map panel."""
    ax.axvline(marks["tip"], color="w", lw=1.0, ls="-", gid="tip")
    for start, end in marks.get("zones", ()):
        ax.plot([start, end], [marks["y"], marks["y"]], color="r", lw=3, solid_capstyle="butt",
                gid="zone")


def length_at(times, lengths, instants):
    """The recorded crack length at each instant: the last record at or before it (the
    length is a staircase), the first record for instants before the record starts."""
    index = np.searchsorted(times, instants, side="right") - 1
    return lengths[np.clip(index, 0, len(lengths) - 1)]


def plot_crack_lengths(path, cases, title=None):
    """Crack length of the half model against time for several cases in one panel (the
    paper's Fig. 6.6).

    Each case: {label, times, lengths, events, marks, fronts}. The length is drawn as a
    staircase (it changes in column jumps), the damage front (``fronts``, optional: the
    farthest cracked column) dashed beside it; forerunning events (dicts with ``time``, optionally
    ``zone_end``) are open circles on the curve, with a dotted line up to the far end of the
    detached zone when it is given; ``marks`` (e.g. the times of the damage maps) are solid
    dots. Artists carry gids '<label>:length', ':front', ':events', ':zones', ':marks'.
    """
    fig, ax = plt.subplots(figsize=(10, 4.2))
    event_legend = "forerunning event"     # one legend entry for all cases' events
    for k, case in enumerate(cases):
        color = f"C{k}"
        label = case["label"]
        times = np.asarray(case["times"], dtype=float)
        lengths = np.asarray(case["lengths"], dtype=float)
        ax.plot(times, lengths, color=color, drawstyle="steps-post", label=label,
                gid=f"{label}:length")
        if case.get("fronts") is not None:
            ax.plot(times, np.asarray(case["fronts"], dtype=float), color=color, ls="--",
                    lw=0.9, drawstyle="steps-post", label=f"{label}: damage front",
                    gid=f"{label}:front")
        events = case.get("events") or []
        if events:
            t_event = np.array([e["time"] for e in events])
            at_event = length_at(times, lengths, t_event)
            ax.plot(t_event, at_event, "o", mfc="none", mec=color, ms=8, mew=1.5,
                    gid=f"{label}:events", label=event_legend)
            event_legend = None
            for e, tip in zip(events, at_event):
                if e.get("zone_end") is not None:
                    ax.plot([e["time"], e["time"]], [tip, e["zone_end"]], ":", color=color,
                            lw=1.2, gid=f"{label}:zones")
        marks = np.asarray(case.get("marks") or [], dtype=float)
        if marks.size:
            ax.plot(marks, length_at(times, lengths, marks), "o", color=color, ms=6,
                    gid=f"{label}:marks")
    if title:
        ax.set_title(title, fontsize="medium")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("crack length, damage front (half model) [m]")
    ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))   # off the curves
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return fig
