"""Figures of finished runs, from their folders (``python -m pdflow plot``).

One run: its figures drawn again (``redraw``) by the functions its end drew them with, from
what it wrote: the history, the summary's crack record, fields.h5, the event maps' .npz, the
scene. Several runs: their histories on shared axes (``overlay``), each run named by what
sets its scene apart from the others' ("grid.dx = 0.005"; the rank count, else its folder,
when the scenes are the same): the crack length and damage front, the probes, the energies,
the crack's opening, the fluid volume and the flow solver's iterations, whichever the runs
have.
"""

import os

import numpy as np

from pdflow import build
from pdflow.analysis import plots
from pdflow.observers import (consolidation, crack, energy, event_maps, field_maps,
                              leak_off, probes)
from pdflow.observers.crack_opening import CrackOpening
from pdflow.observers.flow_solver import FlowSolver
from pdflow.observers.fluid_lag import FluidLag
from pdflow.observers.fluid_volume import FluidVolume
from pdflow.scene.differences import run_labels

#: the overlaid figures of history columns: file -> the columns it may show
HISTORY_FIGURES = {"energy.png": energy.Energy.reserved,
                   "crack_opening.png": CrackOpening.reserved,
                   "fluid_volume.png": FluidVolume.reserved + FluidLag.reserved,
                   "flow_iterations.png": FlowSolver.reserved}

#: units of the history columns (SI; volumes per unit thickness)
UNITS = {**{name: "m^2" for name in FluidVolume.reserved}, "volume_crack": "m^2",
         "crack_mouth_opening": "m", "crack_open_length": "m", "liquid_front": "m",
         **{name: "J/m" for name in energy.Energy.reserved}}


def events_of(run):
    """The forerunning events of a finished run's crack record (none for another run)."""
    return run.summary.get("results", {}).get("forerunning_events", [])


def grid_of(run):
    """(nx, ny, dx) of the run's grid, from its summary."""
    grid = run.summary["grid"]
    return int(grid["nx"]), int(grid["ny"]), float(grid["dx"])


def crack_line_of(run):
    return build.crack_line(run.scene["fracture"])


# -- one run -------------------------------------------------------------------------------

def redraw_probes(run, outdir):
    shown = [p for p in run.scene["probes"] if p["name"] in run.history]
    if not shown:
        return []
    plots.plot_probes(os.path.join(outdir, probes.FIGURE), run.history["time"], shown,
                      {p["name"]: run.history[p["name"]] for p in shown},
                      probes.probes_title(run.scene["name"]))
    return [probes.FIGURE]


def redraw_energy(run, outdir):
    h = run.history
    if "kinetic_energy" not in h:
        return []
    plots.plot_energy(os.path.join(outdir, energy.FIGURE), h["time"], h["kinetic_energy"],
                      h["strain_energy"])
    return [energy.FIGURE]


def redraw_consolidation(run, outdir):
    """consolidation.png: the exact solution computed again, as a finished run does."""
    if run.summary.get("status") != "done":
        return []
    nx, ny, dx = grid_of(run)
    observers = build.consolidation_errors(run.scene, dx, ny)
    for observer in observers:
        observer.results(run.history)
        observer.plot(outdir, run.history)
    return [consolidation.FIGURE] if observers else []


def redraw_leak_off(run, outdir):
    h = run.history
    if "volume_leaked" not in h:
        return []
    plots.plot_leak_off(os.path.join(outdir, leak_off.FIGURE), h["time"], h["volume_leaked"],
                        h["volume_leaked_carter"])
    return [leak_off.FIGURE]


def redraw_crack(run, outdir):
    h = run.history
    if "crack_length" not in h:
        return []
    crack.draw(outdir, [crack.crack_case(run.scene["name"], h["time"], h["crack_length"],
                                         h["damage_front"], events_of(run),
                                         run.scene["output"]["times"])])
    return [crack.FIGURE]


def redraw_maps(run, outdir):
    """The damage and pressure maps, framed by the crack record as the run framed them."""
    h = run.history
    wanted = field_maps.maps_wanted(run.scene["output"], run.field_names())
    if "crack_length" not in h or not wanted:
        return []
    nx, ny, dx = grid_of(run)
    events, line_y = events_of(run), crack_line_of(run)

    def frame(t):
        return field_maps.framing(t, h["time"], h["crack_length"], events, nx * dx, line_y)
    field_maps.draw(outdir, run.fields_path, (np.arange(nx) + 0.5) * dx,
                    (np.arange(ny) + 0.5) * dx, wanted, frame)
    return [f"{name}_maps.png" for name in wanted]


def redraw_event_maps(run, outdir):
    path = run.path / event_maps.RECORD
    if not path.is_file():
        return []
    with np.load(path) as saved:
        record = {key: saved[key] for key in saved.files}
    nx, _, dx = grid_of(run)
    event_maps.draw(outdir, record, nx * dx, crack_line_of(run))
    return [event_maps.FIGURE]


REDRAWS = (redraw_probes, redraw_energy, redraw_consolidation, redraw_crack, redraw_maps,
           redraw_event_maps, redraw_leak_off)


def redraw(run, outdir):
    """A run's figures (``pdflow.io.RunOutput``) drawn again into ``outdir``; the files."""
    os.makedirs(outdir, exist_ok=True)
    return [name for draw in REDRAWS for name in draw(run, outdir)]


# -- several runs --------------------------------------------------------------------------

def labels_of(runs):
    """(a label per run, the title naming them all): ``run_labels`` of their scenes."""
    names = [run.path.name for run in runs]
    if len(set(names)) < len(names):
        names = [str(run.path) for run in runs]
    return run_labels([run.scene for run in runs],
                      [{"mpi_size": run.summary.get("mpi_size")} for run in runs], names)


def overlay_crack(runs, labels, title, outdir):
    cases = [crack.crack_case(label, run.history["time"], run.history["crack_length"],
                              run.history["damage_front"], events_of(run), None)
             for run, label in zip(runs, labels) if "crack_length" in run.history]
    return {crack.FIGURE: crack.draw(outdir, cases, title)} if cases else {}


def probe_units(runs):
    return {p["name"]: plots.PROBE_UNITS.get(p["field"]) for run in runs
            for p in run.scene["probes"]}


def overlay_histories(runs, labels, title, outdir):
    """A figure per group of history columns, the columns any of the runs has."""
    histories = list(zip(labels, [run.history for run in runs]))
    probe_names = [p["name"] for run in runs for p in run.scene["probes"]]
    groups = {probes.FIGURE: list(dict.fromkeys(probe_names)), **HISTORY_FIGURES}
    units = {**UNITS, **probe_units(runs)}
    drawn = {}
    for name, candidates in groups.items():
        columns = [c for c in candidates if any(c in run.history for run in runs)]
        if columns:
            drawn[name] = plots.plot_histories(os.path.join(outdir, name), histories,
                                               columns, units, title)
    return drawn


def overlay(runs, outdir):
    """Several runs' histories on shared axes in ``outdir``: {file name: the (closed)
    figure}."""
    os.makedirs(outdir, exist_ok=True)
    labels, title = labels_of(runs)
    return {**overlay_crack(runs, labels, title, outdir),
            **overlay_histories(runs, labels, title, outdir)}
