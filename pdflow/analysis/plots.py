"""PNG figures of a run (rank 0 only; matplotlib with the Agg backend, no display needed)."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

PROBE_UNITS = {"u_x": "m", "u_y": "m", "v_x": "m/s", "v_y": "m/s", "dilatation": "-",
               "pressure": "Pa"}


def save(fig, path):
    """Lay out, write (its folder made if missing) and close a figure."""
    import os
    folder = os.path.dirname(str(path))
    if folder:
        os.makedirs(folder, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_probes(path, times, probes, series, title):
    """One panel per probe field kind, all probes of that kind overlaid against time."""
    kinds = sorted({p["field"] for p in probes})
    fig, axes = plt.subplots(len(kinds), 1, figsize=(7, 2.6 * len(kinds)), squeeze=False,
                             sharex=True)
    for ax, kind in zip(axes[:, 0], kinds):
        for probe in probes:
            if probe["field"] == kind:
                ax.plot(times, series[probe["name"]], label=probe["name"])
        ax.set_ylabel(f"{kind} [{PROBE_UNITS[kind]}]")
        ax.legend(fontsize="small")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    axes[0, 0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_energy(path, times, kinetic, strain):
    fig, ax = plt.subplots(figsize=(7, 3))
    total = [k + s for k, s in zip(kinetic, strain)]
    ax.plot(times, kinetic, label="kinetic")
    ax.plot(times, strain, label="strain")
    ax.plot(times, total, "k", label="total")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("energy [J/m]")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_leak_off(path, times, leaked, carter):
    """The fluid the rock took from the crack, and Carter's estimate, over time; their
    ratio below."""
    times, leaked, carter = (np.asarray(a, dtype=float) for a in (times, leaked, carter))
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    top.plot(times, leaked, label="run: s_r int p dA")
    top.plot(times, carter, "k--", lw=1, label="Carter (1D, the run's crack and pressure)")
    top.set_ylabel("leaked [m$^2$]")
    top.legend(fontsize="small")
    ratio = np.divide(leaked, carter, out=np.full_like(leaked, np.nan), where=carter > 0)
    bottom.plot(times, ratio)
    bottom.axhline(1.0, color="0.6", lw=0.8)
    bottom.set_ylabel("run / Carter")
    bottom.set_xlabel("time [s]")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_against_exact(path, times, numerical, exact_times, exact, title):
    """Numerical probes (lines) over the exact solution (dashed), one panel each: the form
    of the paper's Figs. 5.1 and 5.2."""
    fig, axes = plt.subplots(len(exact), 1, figsize=(7, 3 * len(exact)), squeeze=False)
    for ax, name in zip(axes[:, 0], exact):
        ax.plot(times, numerical[name], label=f"{name} pdflow")
        ax.plot(exact_times, exact[name], "k--", lw=1, label=f"{name} exact (u-p)")
        ax.set_ylabel(name)
        ax.set_xlabel("time [s]")
        ax.legend(fontsize="small")
        ax.grid(alpha=0.3)
    axes[0, 0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_histories(path, runs, columns, units, title):
    """One panel per history column, a line per run, against time: ``runs`` is [(label,
    {column: array, "time": array})]; a run without a column has no line in its panel.
    Lines carry gids '<label>:<column>'. Returns the (closed) figure."""
    fig, axes = plt.subplots(len(columns), 1, figsize=(7, 2.4 * len(columns) + 0.6),
                             squeeze=False, sharex=True)
    for ax, column in zip(axes[:, 0], columns):
        for k, (label, history) in enumerate(runs):
            if column in history:
                ax.plot(history["time"], history[column], color=f"C{k}", label=label,
                        gid=f"{label}:{column}")
        unit = units.get(column)
        ax.set_ylabel(f"{column} [{unit}]" if unit else column, fontsize="small")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 0].ticklabel_format(axis="x", style="sci", scilimits=(0, 0))
    if title:
        axes[0, 0].set_title(title, fontsize="medium")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return fig
