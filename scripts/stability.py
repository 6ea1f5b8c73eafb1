#!/usr/bin/env python3
"""Stiffness and extremes: pdflow on the cases where a coupled explicit/implicit scheme breaks.

Each case runs ``python -m pdflow run`` (one rank, small coarsened scenes) on an extreme of
the model (permeability, fluid stiffness, Biot coefficient, theta, dt at the stable bound,
crack-face load, injection rate) and checks a stated expected behaviour with numbers. The
general rule: a run either finishes with damage in [0, 1], finite fields and bounded energy,
or stops with exit 3 and a diagnosis (step, time, field, node); a refused input exits 2 with
a one-line message and writes nothing. Never silent garbage.

Prints one Markdown table (case, expected behaviour, outcome, key number, pass/fail) and
writes it to OUTDIR/stability.md with the failed checks listed below it; each case's runs
are kept in OUTDIR/<case>/. Exit status 1 if a case fails.

    python scripts/stability.py [-o pdflow-out/stability] [--jobs 2] [--only NAME ...]

``tests/test_stability.py`` imports ``CASES`` from this file and asserts each case's checks;
cases marked ``known_bug`` document a pdflow defect (strict xfail there).

Stable bounds are read from a first (one- or two-step) run's summary.json
(``stable_step.dt_critical``), as a user would.
"""

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUTDIR = Path("pdflow-out") / "stability"
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

P_LOAD = 1.0            # Pa, the consolidation scene's sudden top load
COLUMN_HEIGHT = 3.0     # m
NARROW = 0.015          # m: a 2-column column (symmetry sides make it exactly 1D)

DIAGNOSIS = re.compile(r"numerical instability at step (\d+), t = (\S+) s: (\w+) is (.+?) at "
                       r"node \(i=(\d+), j=(\d+)\), x = (\S+) m, y = (\S+) m")

# A free square body set vibrating by a smooth initial velocity: no load, no flow, so its
# energy is conserved by the central-difference scheme up to O(dt^2) (free sides only).
FREE_BODY_SCENE = """\
name: free-body
description: A free square body set vibrating by a smooth initial velocity (stability suite).
domain: {width: 0.1, height: 0.1}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
boundaries: {left: free, right: free, bottom: free, top: free}
initial:
  velocity: {amplitude: [0.1, 0.05], center: [0.04, 0.055], width: 0.02}
time: {dt: 5.0e-7, t_end: 2.0e-3}
output: {history_every: 20, energy: true, progress_every: 60.0}
"""


# --------------------------------------------------------------------------------------
# Running pdflow and reading what it wrote
# --------------------------------------------------------------------------------------

def environment():
    env = dict(os.environ)
    env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               PYTHONPATH=str(ROOT),
               # numpy's BLAS threads only contend with the other runs on a 2-core machine
               OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    return env


@dataclass
class Run:
    """One ``python -m pdflow run`` and its output folder."""
    args: list
    out: Path
    returncode: int
    stdout: str
    stderr: str
    wall: float

    @property
    def command(self):
        return "python -m pdflow " + " ".join(_quote(a) for a in self.args)

    def summary(self):
        path = self.out / "summary.json"
        return json.loads(path.read_text()) if path.exists() else None

    def history(self):
        path = self.out / "history.csv"
        if not path.exists():
            return {}
        with open(path) as f:
            rows = list(csv.DictReader(f))
        if not rows:
            return {}
        import numpy as np
        return {key: np.array([float(r[key]) for r in rows]) for key in rows[0]}

    def fields(self):
        """{name: [array per output]} from fields.h5, or {} if none was written."""
        path = self.out / "fields.h5"
        if not path.exists():
            return {}
        import h5py
        from pdflow.io.fields import read_field
        with h5py.File(path, "r") as f:
            if "fields" not in f or "times" not in f:
                return {}
            names = list(f["fields"].keys())
            count = len(f["times"][()])
        return {name: [read_field(path, name, k) for k in range(count)] for name in names}

    def diagnosis(self):
        """The exit-3 message parsed into step, time, field, node; None if it is not there."""
        match = DIAGNOSIS.search(self.stderr)
        if match is None:
            return None
        step, t, name, what, i, j, x, y = match.groups()
        return {"step": int(step), "time": float(t), "field": name, "what": what,
                "node": (int(i), int(j)), "x": float(x), "y": float(y)}

    def error_line(self):
        lines = [line for line in self.stderr.strip().splitlines() if line.strip()]
        return lines[-1] if lines else ""


def message(run):
    """The one-line error without its prefix, up to its first parenthesis."""
    text = run.error_line().replace("pdflow: error: ", "")
    return text.split(" (")[0]


def _quote(text):
    text = str(text)
    return f"'{text}'" if any(c in text for c in " {}[],:") else text


def pdflow(out, scene, overrides=(), extra=(), timeout=900):
    """Run ``python -m pdflow run SCENE -o OUT --set ...`` in a subprocess."""
    args = ["run", str(scene), "-o", str(out)]
    for text in overrides:
        args += ["--set", text]
    args += list(extra)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "pdflow", *args], capture_output=True,
                          text=True, timeout=timeout, env=environment(), cwd=ROOT)
    return Run(args, Path(out), done.returncode, done.stdout, done.stderr,
               time.perf_counter() - start)


def first_run(out, scene, overrides=()):
    """summary.json of a first run of one or two steps (dt = auto, no outputs)."""
    probe = pdflow(out, scene, list(overrides) + ["time.t_end=1e-6", "output.times=[]",
                                                  "results=[]", "time.dt=auto"])
    summary = probe.summary()
    if probe.returncode != 0 or summary is None:
        raise RuntimeError(f"first run failed ({probe.returncode}): {probe.error_line()}\n"
                           f"{probe.command}")
    return summary


def stable_bound(out, scene, overrides=()):
    """dt_critical from a first run's summary.json, as a user finds it."""
    return first_run(out, scene, overrides)["stable_step"]["dt_critical"]


def narrow_column(t_end, times="auto"):
    """Overrides for the consolidation column 2 cells wide, probes on its axis."""
    times = f"[{t_end}]" if times == "auto" else times
    return [f"domain.width={NARROW}", f"probes.0.at=[{NARROW / 2}, {COLUMN_HEIGHT}]",
            f"probes.1.at=[{NARROW / 2}, 0.0]", f"time.t_end={t_end}", f"output.times={times}"]


def column_of(summary):
    """The exact u-p column (pdflow.analysis.consolidation) of a run's resolved scene."""
    from pdflow.analysis.consolidation import Column
    from pdflow.flow.properties import poro_properties
    scene = summary["parameters"]
    m = scene["material"]
    E, nu = m["E"], m["nu"]
    E_c = E * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu))
    poro = poro_properties(scene["flow"])
    return Column(L=scene["domain"]["height"], E_c=E_c, alpha=poro.biot, S=poro.storage,
                  rho=m["rho"], mobility=poro.mobility, P_s=P_LOAD)


# --------------------------------------------------------------------------------------
# Checks and outcomes
# --------------------------------------------------------------------------------------

@dataclass
class Check:
    label: str
    value: object
    ok: bool
    bound: str = ""

    def describe(self):
        value = f"{self.value:.4g}" if isinstance(self.value, float) else str(self.value)
        return f"{self.label}: {value}" + (f" (wanted {self.bound})" if self.bound else "")


def at_most(label, value, bound):
    value = float(value)
    return Check(label, value, bool(value <= bound), f"<= {bound:g}")


def at_least(label, value, bound):
    value = float(value)
    return Check(label, value, bool(value >= bound), f">= {bound:g}")


def within(label, value, low, high):
    value = float(value)
    return Check(label, value, bool(low <= value <= high), f"in [{low:g}, {high:g}]")


def holds(label, condition, value=None):
    return Check(label, condition if value is None else value, bool(condition),
                 "" if value is None else "true")


def equals(label, value, wanted):
    return Check(label, value, value == wanted, f"= {wanted}")


@dataclass
class Outcome:
    outcome: str
    key: str
    checks: list
    commands: list = field(default_factory=list)
    wall: float = 0.0

    @property
    def passed(self):
        return bool(self.checks) and all(c.ok for c in self.checks)

    def failed(self):
        return [c for c in self.checks if not c.ok]


@dataclass
class Case:
    name: str
    title: str
    expected: str
    run: Callable
    known_bug: Optional[str] = None     # a pdflow defect this case shows (xfail in the test)


def exit_text(run):
    if run.returncode == 0:
        return "exit 0"
    return f"exit {run.returncode}: {run.error_line()[:160]}"


def finite_outputs(run, checks, damage=False):
    """Checks that every written field and history column is finite (damage in [0, 1]);
    returns the fields read."""
    import numpy as np
    fields = run.fields()
    history = run.history()
    bad = [name for name, arrays in fields.items()
           if not all(np.isfinite(a).all() for a in arrays)]
    checks.append(holds(f"fields finite ({', '.join(sorted(fields)) or 'none written'})",
                        not bad, ", ".join(bad) or "all finite"))
    bad_columns = [k for k, v in history.items() if not np.isfinite(v).all()]
    checks.append(holds("history finite", not bad_columns, ", ".join(bad_columns) or "yes"))
    if damage:
        arrays = fields.get("damage", [])
        checks.append(holds("damage written", bool(arrays), len(arrays)))
        if arrays:
            low = min(float(a.min()) for a in arrays)
            high = max(float(a.max()) for a in arrays)
            checks.append(within("damage min", low, 0.0, 1.0))
            checks.append(within("damage max", high, 0.0, 1.0))
    return fields


def refused(run, checks, names):
    """Exit 2, one line naming ``names``, no traceback, no output folder."""
    checks.append(equals("exit code", run.returncode, 2))
    lines = [line for line in run.stderr.strip().splitlines() if line.strip()]
    checks.append(equals("stderr lines", len(lines), 1))
    checks.append(holds("no traceback", "Traceback" not in run.stderr))
    for name in names:
        checks.append(holds(f"message names {name}", name in run.stderr))
    checks.append(holds("nothing written", not run.out.exists()))


def diagnosed(run, checks):
    """Exit 3 with step, time, field and node, no traceback, summary status unstable."""
    checks.append(equals("exit code", run.returncode, 3))
    found = run.diagnosis()
    checks.append(holds("diagnosis (step, t, field, node) in stderr", found is not None,
                        "found" if found else run.error_line()[:100]))
    checks.append(holds("no traceback", "Traceback" not in run.stderr))
    summary = run.summary()
    checks.append(equals("summary status", summary and summary.get("status"), "unstable"))
    return found


def zigzags(values):
    """Sign changes of the step-to-step increments (an oscillation in time)."""
    import numpy as np
    d = np.diff(np.asarray(values, dtype=float))
    d = d[np.abs(d) > 1e-12 * max(np.abs(values).max(), 1e-300)]
    return int(np.sum(d[1:] * d[:-1] < 0.0))


def mean_over(times, values, t0, t1):
    import numpy as np
    mask = (times >= t0) & (times <= t1)
    return float(np.mean(values[mask]))


# --------------------------------------------------------------------------------------
# The cases
# --------------------------------------------------------------------------------------

def undrained_plateau(run, after_arrival, t_end=0.004):
    """(errors of the summary, mean bottom pressure, exact undrained plateau, t0, t1) of a
    column run: the mean of p_bottom from the undrained wave's arrival plus
    ``after_arrival`` to 0.1 ms before its return from the top (or t_end)."""
    s = run.summary()
    column = column_of(s)
    h = run.history()
    c_u = column.wave_speed_undrained()
    t0 = COLUMN_HEIGHT / c_u + after_arrival
    t1 = min(3.0 * COLUMN_HEIGHT / c_u, t_end) - 0.1e-3
    plateau = mean_over(h["time"], h["p_bottom"], t0, t1)
    return s["results"]["error"], plateau, column.pressure_plateau(0.0), t0, t1


def case_permeability_tiny(base):
    run = pdflow(base / "run", "consolidation", narrow_column(0.004) +
                 ["flow.permeability=1e-20"])
    checks = [equals("exit code", run.returncode, 0)]
    key = exit_text(run)
    if run.returncode == 0:
        finite_outputs(run, checks)
        error, plateau, undrained, t0, t1 = undrained_plateau(run, 0.25e-3)
        checks += [at_most("u_top rel L2 vs exact (k = 1e-20)", error["u_top"]["rel_l2"], 5e-3),
                   at_most("p_bottom rel L2 vs exact (k = 1e-20)", error["p_bottom"]["rel_l2"],
                           0.1),
                   within("p_bottom plateau / undrained 2 alpha P/(S E_c + alpha^2)",
                          plateau / undrained, 0.99, 1.01)]
        key = (f"plateau {plateau:.4f} Pa = {plateau / undrained:.4f} x undrained "
               f"{undrained:.4f} Pa (mean over {t0 * 1e3:.2f}-{t1 * 1e3:.2f} ms); rel L2 "
               f"u_top {error['u_top']['rel_l2']:.2e}, p_bottom "
               f"{error['p_bottom']['rel_l2']:.2e} (the jump at the wave front)")
    return Outcome(exit_text(run) + ", runs", key, checks, [run.command])


def case_permeability_zero(base):
    run = pdflow(base / "run", "consolidation", narrow_column(0.004) +
                 ["flow.permeability=0"])
    checks = [holds("exit 0 (runs) or 2 (refused)", run.returncode in (0, 2), run.returncode)]
    key = exit_text(run)
    if run.returncode == 0:
        finite_outputs(run, checks)
        error = run.summary()["results"]["error"]
        values = [error[k][m] for k in ("u_top", "p_bottom") for m in ("rel_l2", "rel_max")]
        finite = all(isinstance(v, float) and math.isfinite(v) for v in values)
        checks.append(holds("summary errors vs exact finite", finite,
                            ", ".join(str(v) for v in values)))
        key = (f"summary.json errors: u_top rel L2 {error['u_top']['rel_l2']}, p_bottom rel "
               f"L2 {error['p_bottom']['rel_l2']} (and stdout prints them)")
        return Outcome("exit 0" + ("" if finite else ", errors nan"), key, checks,
                       [run.command])
    return Outcome(exit_text(run), key, checks, [run.command])


def case_permeability_huge(base):
    import numpy as np
    t_end = 0.03
    run = pdflow(base / "run", "consolidation", narrow_column(t_end) +
                 ["flow.permeability=1e-6"])
    checks = [equals("exit code", run.returncode, 0)]
    key = exit_text(run)
    if run.returncode == 0:
        fields = finite_outputs(run, checks)
        s = run.summary()
        column = column_of(s)
        h = run.history()
        drained = column.settlement_drained()                      # -P L / E_c
        c_d = math.sqrt(column.E_c / column.rho)
        period = 4.0 * COLUMN_HEIGHT / c_d
        mask = h["time"] <= period
        mean_u = float(np.trapz(h["u_top"][mask], h["time"][mask]) / h["time"][mask][-1])
        p_max = max(float(np.abs(h["p_bottom"]).max()),
                    max(float(np.abs(a).max()) for a in fields["pressure"]))
        error = s["results"]["error"]
        checks += [at_most("max |p| / P (drained: tiny)", p_max / P_LOAD, 1e-2),
                   within("min u_top / (2 x drained settlement) (step response peak)",
                          h["u_top"].min() / (2.0 * drained), 0.98, 1.02),
                   within("mean u_top over a period 4L/c / drained settlement",
                          mean_u / drained, 0.98, 1.02),
                   at_most("u_top rel L2 vs exact", error["u_top"]["rel_l2"], 1e-2),
                   at_most("p_bottom rel L2 vs exact", error["p_bottom"]["rel_l2"], 2e-2)]
        key = (f"max |p| {p_max:.2e} Pa (undrained plateau would be "
               f"{2 * column.alpha * P_LOAD / (column.S * column.E_c + column.alpha ** 2):.3f}); "
               f"peak u_top = {h['u_top'].min() / (2 * drained):.4f} x 2 PL/E_c, mean over "
               f"{period * 1e3:.1f} ms = {mean_u / drained:.4f} x drained {drained:.3e} m; "
               f"flow solve {s['time_per_stage'].get('Flow solve', 0):.2f} s")
    return Outcome(exit_text(run) + ", runs", key, checks, [run.command])


def case_stiff_fluid_default_dt(base):
    run = pdflow(base / "run", "consolidation", narrow_column(0.004) +
                 ["flow.fluid_bulk_modulus=1e15"])
    checks = []
    refused(run, checks, ["time.dt", "stable limit"])
    return Outcome(f"exit {run.returncode}, refused", message(run), checks, [run.command])


def case_stiff_fluid_auto(base):
    first = first_run(base / "bound-reference", "consolidation", narrow_column(0.004))
    reference = first["stable_step"]["dt_critical"]
    run = pdflow(base / "run", "consolidation", narrow_column(0.004) +
                 ["flow.fluid_bulk_modulus=1e15", "time.dt=auto"])
    checks = [equals("exit code", run.returncode, 0)]
    key = exit_text(run)
    if run.returncode == 0:
        finite_outputs(run, checks)
        s = run.summary()
        stiff = column_of(s)
        soft = column_of(first)
        ratio = s["stable_step"]["dt_critical"] / reference
        expected = soft.wave_speed_undrained() / stiff.wave_speed_undrained()
        error = s["results"]["error"]
        checks += [within("dt_crit ratio / c_u ratio (K_w = 1e15 vs 3.3e9)", ratio / expected,
                          0.95, 1.05),
                   at_most("u_top rel L2 vs exact", error["u_top"]["rel_l2"], 1.5e-2),
                   at_most("p_bottom rel L2 vs exact", error["p_bottom"]["rel_l2"], 1.5e-2)]
        key = (f"dt_crit {s['stable_step']['dt_critical']:.4g} s = {ratio:.4f} x the column's "
               f"{reference:.4g} s (c_u ratio {expected:.4f}); {s['steps']} steps; rel L2 "
               f"u_top {error['u_top']['rel_l2']:.2e}, p_bottom {error['p_bottom']['rel_l2']:.2e}")
    return Outcome(exit_text(run) + ", runs", key, checks, [run.command])


def case_incompressible_constituents(base):
    run = pdflow(base / "run", "consolidation", narrow_column(2e-5) +
                 ["flow.fluid_bulk_modulus=1e15", "flow.grain_bulk_modulus=1e30",
                  "flow.biot=1.0", "time.dt=auto"])
    checks = [holds("exit 0 or 2", run.returncode in (0, 2), run.returncode)]
    if run.returncode == 0:
        finite_outputs(run, checks)
        key = f"runs at dt = {run.summary()['dt']:.3g} s"
    else:
        refused(run, checks, ["flow"])
        key = message(run)
    return Outcome(f"exit {run.returncode}" + (", refused" if run.returncode == 2 else ""), key,
                   checks, [run.command])


def dalembert_top(t, L, c, rho, load):
    """Elastic rod fixed at the bottom, step load at the top (tests/test_consolidation.py)."""
    import numpy as np
    period = 4.0 * L / c
    phase = np.mod(t, period)
    return -load / (rho * c) * np.minimum(phase, period - phase)


def case_biot_zero(base):
    import numpy as np
    run = pdflow(base / "run", "consolidation", narrow_column(0.03) +
                 ["flow.biot=0.0", "time.dt=auto"])
    checks = [equals("exit code", run.returncode, 0)]
    key = exit_text(run)
    if run.returncode == 0:
        fields = finite_outputs(run, checks)
        h = run.history()
        s = run.summary()
        column = column_of(s)
        c = math.sqrt(column.E_c / column.rho)
        exact = dalembert_top(h["time"], COLUMN_HEIGHT, c, column.rho, P_LOAD)
        rod = float(np.linalg.norm(h["u_top"] - exact) / np.linalg.norm(exact))
        p_max = max(float(np.abs(h["p_bottom"]).max()),
                    max(float(np.abs(a).max()) for a in fields["pressure"]))
        peak = h["u_top"].min() / (-2.0 * P_LOAD * COLUMN_HEIGHT / column.E_c)
        checks += [at_most("u_top rel L2 vs the d'Alembert rod", rod, 0.02),
                   within("min u_top / (-2 P L / E_c)", peak, 0.98, 1.02),
                   equals("max |p| (uncoupled: exactly 0)", p_max, 0.0)]
        err = s["results"]["error"]["p_bottom"]["abs_max"]
        key = (f"rod rel L2 {rod:.2e}, peak {peak:.4f} x 2PL/E_c, max |p| {p_max:g}; dt auto "
               f"{s['dt']:.3g} s ({s['stable_step']['stiffness']}); summary p_bottom abs max = "
               f"{err:g}")
    return Outcome(exit_text(run) + ", runs", key, checks, [run.command])


def case_biot_zero_results(base):
    run = pdflow(base / "run", "consolidation", narrow_column(0.004) + ["flow.biot=0.0"])
    checks = [equals("exit code", run.returncode, 0)]
    key = exit_text(run)
    if run.returncode == 0:
        error = run.summary()["results"]["error"]["p_bottom"]
        values = [error["abs_l2"], error["abs_max"]]
        checks.append(holds("summary p_bottom absolute errors finite (exact p = 0)",
                            all(isinstance(v, float) and math.isfinite(v) for v in values),
                            ", ".join(map(str, values))))
        checks.append(holds("no relative error of a zero field", "rel_l2" not in error,
                            sorted(error)))
        warned = "RuntimeWarning" in run.stderr
        checks.append(holds("no numpy warning", not warned, warned))
        key = (f"results.error.p_bottom abs_l2 = {error['abs_l2']:.3g}, abs_max = "
               f"{error['abs_max']:.3g}")
        return Outcome("exit 0" + ("" if checks[-1].ok else ", errors nan"), key, checks,
                       [run.command])
    return Outcome(exit_text(run), key, checks, [run.command])


def case_biot_one(base):
    run = pdflow(base / "run", "consolidation", narrow_column(0.004) +
                 ["flow.biot=1.0", "time.dt=auto"])
    checks = [equals("exit code", run.returncode, 0)]
    key = exit_text(run)
    if run.returncode == 0:
        finite_outputs(run, checks)
        error, plateau, undrained, _, _ = undrained_plateau(run, 0.4e-3)
        s = run.summary()
        checks += [at_most("u_top rel L2 vs exact", error["u_top"]["rel_l2"], 5e-3),
                   at_most("p_bottom rel L2 vs exact", error["p_bottom"]["rel_l2"], 3e-3),
                   within("p_bottom plateau / undrained", plateau / undrained, 0.99, 1.01)]
        key = (f"rel L2 u_top {error['u_top']['rel_l2']:.2e}, p_bottom "
               f"{error['p_bottom']['rel_l2']:.2e}; plateau {plateau / undrained:.4f} x "
               f"undrained {undrained:.4f} Pa; dt auto {s['dt']:.3g} s")
    return Outcome(exit_text(run) + ", runs", key, checks, [run.command])


PROBES_WITH_TOP = ("probes=[{name: u_top, field: u_y, at: [%g, 3.0]}, "
                   "{name: p_bottom, field: pressure, at: [%g, 0.0]}, "
                   "{name: p_below_top, field: pressure, at: [%g, 2.989]}]"
                   % (NARROW / 2, NARROW / 2, NARROW / 2))


def theta_pair(base, overrides):
    """A Crank-Nicolson and a backward-Euler run of the same scene, by theta."""
    runs = {}
    for theta in (0.5, 1.0):
        runs[theta] = pdflow(base / f"theta-{theta}", "consolidation",
                             list(overrides) + [PROBES_WITH_TOP, f"flow.theta={theta}",
                                                "output.history_every=1"])
    return runs


def case_theta_mechanical(base):
    import numpy as np
    runs = theta_pair(base, narrow_column(0.004))
    checks = [equals(f"exit code theta = {th}", r.returncode, 0) for th, r in runs.items()]
    key = "; ".join(exit_text(r) for r in runs.values())
    if all(r.returncode == 0 for r in runs.values()):
        plateau = column_of(runs[0.5].summary()).pressure_plateau(0.0)
        numbers = {}
        for theta, r in runs.items():
            finite_outputs(r, checks)
            h = r.history()
            numbers[theta] = {"overshoot": h["p_bottom"].max() / plateau - 1.0,
                              "zigzags": zigzags(h["p_below_top"][:21]),
                              "top": h["p_below_top"], "bottom": h["p_bottom"]}
        cn, be = numbers[0.5], numbers[1.0]
        gap = float(np.abs(cn["bottom"] - be["bottom"]).max() / plateau)
        checks += [at_most("CN p_bottom overshoot over the plateau", cn["overshoot"], 0.03),
                   at_most("BE p_bottom overshoot over the plateau", be["overshoot"], 0.03),
                   at_most("CN zigzags - BE zigzags (p below the drain, 20 steps)",
                           cn["zigzags"] - be["zigzags"], 1),
                   at_most("max |p_bottom CN - BE| / plateau", gap, 0.05)]
        key = (f"p_bottom overshoot CN {100 * cn['overshoot']:+.2f} %, BE "
               f"{100 * be['overshoot']:+.2f} %; increment sign changes of p below the drain "
               f"in 20 steps CN {cn['zigzags']}, BE {be['zigzags']}; max |CN - BE| "
               f"{100 * gap:.2f} % of the plateau")
    return Outcome("both run, smooth", key, checks, [r.command for r in runs.values()])


def case_theta_fluid_step(base):
    import numpy as np
    overrides = narrow_column(1e-4, "[]") + ["loads=[]", "results=[]",
                                             "flow.drained_pressure=1.0"]
    runs = theta_pair(base, overrides)
    checks = [equals(f"exit code theta = {th}", r.returncode, 0) for th, r in runs.items()]
    key = "; ".join(exit_text(r) for r in runs.values())
    outcome = "both run"
    if all(r.returncode == 0 for r in runs.values()):
        numbers = {}
        for theta, r in runs.items():
            finite_outputs(r, checks)
            p = r.history()["p_below_top"]
            second = np.abs(p[2:] - 2.0 * p[1:-1] + p[:-2])
            numbers[theta] = {"zigzags": zigzags(p), "late": zigzags(p[-8:]),
                              "max": float(p.max()), "ring": float(second.max()),
                              "first": p[:4]}
        cn, be = numbers[0.5], numbers[1.0]
        checks += [at_most("BE sign changes of the increments (20 steps)", be["zigzags"], 2),
                   at_most("BE max p below the drain / step", be["max"], 1.0),
                   at_most("CN max p below the drain / step (bounded)", cn["max"], 2.0),
                   at_most("CN sign changes in the last 8 steps (ringing decays)", cn["late"], 1)]
        outcome = f"CN rings ({cn['zigzags']} sign changes), BE does not"
        key = (f"p just below the drain after a 1 Pa step of the drain pressure: CN "
               f"{', '.join(f'{v:.3f}' for v in cn['first'])}... ({cn['zigzags']} increment sign "
               f"changes in 20 steps, max |2nd difference| {cn['ring']:.3f} Pa); BE "
               f"{', '.join(f'{v:.3f}' for v in be['first'])}... ({be['zigzags']}, "
               f"{be['ring']:.3f} Pa)")
    return Outcome(outcome, key, checks, [r.command for r in runs.values()])


def case_dt_099_saturated(base):
    import numpy as np
    overrides = narrow_column(0.02)
    bound = stable_bound(base / "bound", "consolidation", overrides)
    run = pdflow(base / "run", "consolidation", overrides +
                 [f"time.dt={0.99 * bound!r}", "output.energy=true"])
    checks = [equals("exit code", run.returncode, 0)]
    key = exit_text(run)
    if run.returncode == 0:
        finite_outputs(run, checks)
        h = run.history()
        s = run.summary()
        energy = h["kinetic_energy"] + h["strain_energy"]
        work = P_LOAD * NARROW * np.maximum.accumulate(np.abs(h["u_top"]))
        ratio = float(np.max(np.where(work > 0, energy / np.where(work > 0, work, 1.0), 0.0)))
        n = len(energy)
        growth = float(np.abs(energy[3 * n // 4:]).max() / np.abs(energy[:3 * n // 4]).max())
        error = s["results"]["error"]
        checks += [within("dt / dt_crit", s["stable_step"]["dt_over_dt_critical"], 0.989, 0.991),
                   at_most("max energy / (P W max|u_top|) (energy below the load's work)",
                           ratio, 1.0),
                   at_most("max energy last quarter / before", growth, 1.5),
                   at_most("u_top rel L2 vs exact", error["u_top"]["rel_l2"], 5e-3),
                   at_most("p_bottom rel L2 vs exact", error["p_bottom"]["rel_l2"], 3e-3)]
        key = (f"dt = 0.99 x {bound:.5g} s, {s['steps']} steps; energy <= {ratio:.3f} x the "
               f"load's work; last-quarter energy {growth:.2f} x earlier max; rel L2 u_top "
               f"{error['u_top']['rel_l2']:.2e}, p_bottom {error['p_bottom']['rel_l2']:.2e}")
    return Outcome(exit_text(run) + ", runs", key, checks, [run.command])


def case_dt_101_saturated(base):
    overrides = narrow_column(0.02)
    bound = stable_bound(base / "bound", "consolidation", overrides)
    run = pdflow(base / "run", "consolidation", overrides + [f"time.dt={1.01 * bound!r}"])
    checks = []
    refused(run, checks, ["time.dt", "stable limit"])
    return Outcome(f"exit {run.returncode}, refused", message(run), checks, [run.command])


def free_body_scene(base):
    path = Path(base) / "free-body.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(FREE_BODY_SCENE)
    return path


def energy_case(run, checks, drift_bound):
    """Exit 0 with the energy drift below the bound, or exit 3 with a diagnosis; returns
    (outcome, key number)."""
    import numpy as np
    checks.append(holds("exit 0 (bounded energy) or 3 (diagnosis)", run.returncode in (0, 3),
                        run.returncode))
    if run.returncode == 3:
        found = diagnosed(run, checks)
        if found is None:
            return "exit 3, no diagnosis", exit_text(run)
        return (f"exit 3 at step {found['step']}",
                f"{found['field']} {found['what']} at node (i, j) = {found['node']}")
    if run.returncode != 0:
        return exit_text(run)[:60], exit_text(run)
    finite_outputs(run, checks)
    h = run.history()
    energy = h["kinetic_energy"] + h["strain_energy"]
    e0 = abs(energy[0])
    drift = float(np.abs(energy - energy[0]).max() / e0)
    checks.append(at_most("energy drift max |E - E0| / E0", drift, drift_bound))
    return ("exit 0" + (", energy not conserved" if drift > drift_bound else ""),
            f"energy drift {drift:.3g} E0; max strain energy {h['strain_energy'].max() / e0:.3g} "
            f"E0, min (time-centred) kinetic energy {h['kinetic_energy'].min() / e0:.3g} E0")


def free_body_run(base, fraction, overrides=(), t_end=2e-3):
    scene = free_body_scene(base)
    bound = stable_bound(base / "bound", scene, overrides)
    dt = "auto" if fraction == "auto" else repr(fraction * bound)
    run = pdflow(base / "run", scene, list(overrides) + [f"time.dt={dt}",
                                                        f"time.t_end={t_end}"])
    return run, bound


def case_dt_099_free(base):
    run, bound = free_body_run(base, 0.99)
    checks = []
    outcome, key = energy_case(run, checks, 1e-3)
    checks.append(equals("exit code (dt below the bound must run)", run.returncode, 0))
    return Outcome(outcome, f"dt = 0.99 x {bound:.4g} s: {key}", checks, [run.command])


def case_dt_095_free(base):
    run, bound = free_body_run(base, 0.95)
    checks = []
    outcome, key = energy_case(run, checks, 1e-3)
    return Outcome(outcome, f"dt = 0.95 x {bound:.4g} s: {key}", checks, [run.command])


def case_dt_auto_free_mr25(base):
    run, bound = free_body_run(base, "auto", ["grid.m_r=2.5"], t_end=5e-3)
    checks = []
    outcome, key = energy_case(run, checks, 1e-3)
    checks.append(equals("exit code (dt = auto must run)", run.returncode, 0))
    return Outcome(outcome, f"dt = auto = 0.9 x {bound:.4g} s: {key}", checks, [run.command])


def assembled_stable_step(scene_path, overrides):
    """2 / sqrt(max eig M^-1 K) of the whole finite body, K assembled column by column from
    pdflow's own force (central differences of +-1e-9 dx: linear to round-off), and the
    bound pdflow uses (the lattice's, lowered by its surface factor, which it takes from a
    16 x 16 body: the body here is another size, so the check is not circular). In-process,
    serial."""
    import numpy as np
    import petsc4py
    if "petsc4py.PETSc" not in sys.modules:
        petsc4py.init([])
    from mpi4py import MPI
    from pdflow.scene import load_scene
    from pdflow.simulation import build_solid
    from pdflow.stability import finite_difference_stiffness, stable_step, surface_factor
    scene = load_scene(str(scene_path), list(overrides))
    grid, family, solid = build_solid(scene, MPI.COMM_SELF)
    K = finite_difference_stiffness(grid, solid)
    lam = np.linalg.eigvals(K / solid.material.rho)
    solid.destroy()
    surface = surface_factor(family, solid.material, scene["boundaries"])
    return (2.0 / math.sqrt(lam.real.max()),
            stable_step(family, solid.material, surface).dt_critical)


def case_assembled_bound(base):
    scene = free_body_scene(base)
    small = ["domain.width=0.05", "domain.height=0.045"]
    sym = ["boundaries.left=symmetry", "boundaries.right=symmetry",
           "boundaries.bottom=symmetry", "boundaries.top=symmetry"]
    clamped = ["boundaries.left=symmetry", "boundaries.bottom=clamped", "boundaries.top=clamped"]
    ratios = {}
    for label, overrides in (("free m_r=2", []), ("free m_r=2.5", ["grid.m_r=2.5"]),
                             ("symmetry m_r=2", sym), ("clamped top/bottom m_r=2", clamped)):
        true, lattice = assembled_stable_step(scene, small + overrides)
        ratios[label] = true / lattice
    checks = [at_least(f"true bound / dt_crit, {label}", r, 1.0) for label, r in ratios.items()]
    key = ", ".join(f"{label}: {r:.5f}" for label, r in ratios.items())
    return Outcome("computed", "2/omega_max of the assembled 20 x 18 body / dt_crit: " + key,
                   checks, ["in-process: K from pdflow.peridynamics.solid.Solid.force"])


def case_clamped_cracked_energy(base):
    overrides = ["grid.dx=0.01", "output.times=[]", "output.damage_map_times=[]",
                 "output.pressure_map_times=[]", "time.t_end=2e-3", "loads=[]",
                 "output.energy=true", "output.history_every=50", "time.dt=auto",
                 "initial.velocity={amplitude: [0.0, 0.1], center: [0.3, 0.25], width: 0.03}"]
    run = pdflow(base / "run", "forerunning-dry", overrides)
    checks = []
    # Clamped top and bottom are fixed layers (pdflow.peridynamics.layer): the stiffness is
    # symmetric with a real spectrum, cracked or not. The history's strain energy is the
    # body's, without the layer points' own, which takes and gives back about 2 % of E0 here
    # (with it the drift is 6e-4); the odd mirror the layer replaced grew 3e8-fold.
    outcome, key = energy_case(run, checks, 0.05)
    return Outcome(outcome, "no load, 0.1 m/s kick, dt auto, 2 ms: " + key, checks,
                   [run.command])


FRACTURE_COARSE = ["grid.dx=0.005", "time.dt=auto", "time.t_end=2e-4",
                   "output.times=[5e-5,1e-4,1.5e-4,2e-4]", "output.damage_map_times=[]",
                   "output.pressure_map_times=[]",
                   "output.fields=[displacement,velocity,damage,pressure]",
                   "output.energy=true", "output.history_every=20"]


def extreme_fracture(base, scene, overrides):
    """The general rule: exit 0 with damage in [0, 1], finite fields and energy, or exit 3
    with a diagnosis (and what was written before it finite, damage in [0, 1])."""
    import numpy as np
    run = pdflow(base / "run", scene, FRACTURE_COARSE + list(overrides))
    checks = [holds("exit 0 or 3", run.returncode in (0, 3), run.returncode)]
    fields = finite_outputs(run, checks, damage=True)
    h = run.history()
    numbers = []
    if "damage" in fields:
        numbers.append(f"damage in [{min(a.min() for a in fields['damage']):.3g}, "
                       f"{max(a.max() for a in fields['damage']):.3g}]")
    if "pressure" in fields:
        numbers.append(f"max |p| {max(np.abs(a).max() for a in fields['pressure']):.3g} Pa")
    if "velocity" in fields:
        speed = max(np.linalg.norm(a, axis=-1).max() for a in fields["velocity"])
        numbers.append(f"max |v| {speed:.3g} m/s")
    if "kinetic_energy" in h:
        numbers.append(f"max E {np.max(h['kinetic_energy'] + h['strain_energy']):.3g} J/m")
    if run.returncode == 3:
        found = diagnosed(run, checks)
        outcome = (f"exit 3 at step {found['step']}, t = {found['time']:.3g} s: "
                   f"{found['field']} {found['what']}" if found else exit_text(run))
    elif run.returncode == 0:
        s = run.summary()
        checks.append(equals("summary status", s["status"], "done"))
        numbers.append(f"crack {s['results']['crack_length_final']:.3g} m, "
                       f"{len(s['results']['forerunning_events'])} forerunning events")
        outcome = "exit 0, runs"
    else:
        outcome = exit_text(run)
    return Outcome(outcome, "; ".join(numbers), checks, [run.command])


def case_crack_face_15gpa(base):
    return extreme_fracture(base, "forerunning-saturated", ["loads.0.value=1.5e9"])


def case_crack_face_15gpa_anywhere(base):
    return extreme_fracture(base, "forerunning-saturated", ["loads.0.value=1.5e9",
                                                            "fracture.crack_path=null"])


def case_injection_100(base):
    return extreme_fracture(base, "forerunning-injection", ["flow.sources.0.rate=50"])


RULE = "exit 0 with damage in [0, 1], finite fields and energy, or exit 3 with a diagnosis"
CASES = [
    Case("permeability-1e-20", "near-zero permeability k = 1e-20 m^2 (column, 4 ms)",
         "undrained limit: matches the exact column for that k; bottom plateau = "
         "2 alpha P/(S E_c + alpha^2)", case_permeability_tiny),
    Case("permeability-0", "permeability exactly 0 (allowed by the schema)",
         "runs and reports finite errors against the undrained exact column, or is refused "
         "(exit 2)", case_permeability_zero),
    Case("permeability-1e-6", "very high permeability k = 1e-6 m^2 (column, 30 ms)",
         "drained limit: |p| tiny, u_top the drained rod (peak 2PL/E_c, mean PL/E_c); "
         "implicit flow stiff but stable", case_permeability_huge),
    Case("fluid-1e15-default-dt", "K_w = 1e15 Pa at the scene's dt = 5e-6 s",
         "the stable dt shrinks below 5e-6 s: refused, exit 2, one line naming time.dt, "
         "nothing written", case_stiff_fluid_default_dt),
    Case("fluid-1e15-auto", "K_w = 1e15 Pa with dt = auto (column, 4 ms)",
         "dt_crit shrinks as 1/c_u; completes with finite fields, still on the exact column",
         case_stiff_fluid_auto),
    Case("incompressible-constituents", "K_w = 1e15, K_s = 1e30, alpha = 1 (S = n/K_w)",
         "completes with finite fields, or exit 2 with a one-line message",
         case_incompressible_constituents),
    Case("biot-0", "Biot alpha = 0 (column, 30 ms, dt auto)",
         "uncoupled: the elastic d'Alembert rod; p stays exactly 0", case_biot_zero),
    Case("biot-0-results", "alpha = 0: summary.json errors",
         "finite numbers (the exact p is 0: report an absolute error)", case_biot_zero_results),
    Case("biot-1", "Biot alpha = 1 (column, 4 ms, dt auto)",
         "matches the exact column; plateau = undrained value", case_biot_one),
    Case("theta-sudden-load", "theta = 0.5 vs 1 after the sudden 1 Pa load",
         "both smooth: the solid's wave spreads the load over steps, no CN ringing; "
         "overshoot < 3 %", case_theta_mechanical),
    Case("theta-drain-step", "theta = 0.5 vs 1 after a sudden 1 Pa step of the drain pressure",
         "CN may ring (stiff modes, amplification near -1) but bounded (< 2 Pa) and decaying; "
         "BE without ringing, no overshoot", case_theta_fluid_step),
    Case("dt-0.99-saturated", "dt = 0.99 dt_crit, saturated column (20 ms)",
         "runs: finite fields, energy below the load's work, no growth",
         case_dt_099_saturated),
    Case("dt-1.01-saturated", "dt = 1.01 dt_crit, saturated column",
         "refused: exit 2 naming time.dt, nothing written", case_dt_101_saturated),
    Case("dt-0.99-free-body", "dt = 0.99 dt_crit, dry free body (2 ms)",
         "runs with energy drift < 1e-3", case_dt_099_free),
    Case("dt-0.95-free-body", "dt = 0.95 dt_crit, dry free body (2 ms)",
         "energy drift < 1e-3, or exit 3 with a diagnosis; never exit 0 with garbage",
         case_dt_095_free),
    Case("dt-auto-free-body-mr2.5", "dt = auto, dry free body at m_r = 2.5 (5 ms)",
         "auto (0.9 dt_crit) is safe: runs with energy drift < 1e-3", case_dt_auto_free_mr25),
    Case("assembled-bound", "2/omega_max of the assembled finite body vs dt_crit",
         "dt_crit is a bound: the ratio >= 1 for free, symmetry and clamped sides",
         case_assembled_bound),
    Case("clamped-cracked-energy", "forerunning-dry at dx = 1 cm, no load, small kick, dt auto",
         "bounded energy (drift < 5 %), or exit 3", case_clamped_cracked_energy),
    Case("crack-face-1.5GPa", "crack-face load 1.5 GPa, forerunning-saturated (coarse, 0.2 ms)",
         RULE, case_crack_face_15gpa),
    Case("crack-face-1.5GPa-anywhere", "1.5 GPa with bonds free to break anywhere "
         "(crack_path null): massive fragmentation", RULE, case_crack_face_15gpa_anywhere),
    Case("injection-100", "injection 100 m^3/s (rate 50 in the half model), coarse", RULE,
         case_injection_100),
]


# --------------------------------------------------------------------------------------
# Table
# --------------------------------------------------------------------------------------

def run_case(case, outdir):
    base = Path(outdir) / case.name
    base.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    try:
        outcome = case.run(base)
    except Exception as err:          # a case that cannot even be measured is a failure
        outcome = Outcome(f"suite error: {type(err).__name__}", str(err)[:200],
                          [holds("case ran", False, str(err)[:100])])
    outcome.wall = time.perf_counter() - start
    return outcome


def cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def table(results):
    lines = ["| case | expected behaviour | outcome | key number | result |",
             "|---|---|---|---|---|"]
    for case, outcome in results:
        verdict = "PASS" if outcome.passed else "FAIL"
        lines.append(f"| {cell(case.title)} | {cell(case.expected)} | {cell(outcome.outcome)} | "
                     f"{cell(outcome.key)} | {verdict} |")
    return "\n".join(lines) + "\n"


def failure_notes(results):
    lines = []
    for case, outcome in results:
        if outcome.passed:
            continue
        lines.append(f"- **{case.name}**" + (f" (pdflow: {case.known_bug})" if case.known_bug
                                             else ""))
        for check in outcome.failed():
            lines.append(f"  - {check.describe()}")
        for command in outcome.commands:
            lines.append(f"  - `{command}`")
    return "\n".join(lines) + "\n" if lines else ""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default=str(DEFAULT_OUTDIR))
    parser.add_argument("--jobs", type=int, default=2, help="cases run at once (default 2)")
    parser.add_argument("--only", nargs="*", default=None, metavar="NAME",
                        help="run only these cases")
    args = parser.parse_args(argv)
    cases = [c for c in CASES if args.only is None or c.name in args.only]
    unknown = set(args.only or ()) - {c.name for c in CASES}
    if unknown:
        parser.error(f"unknown case(s) {', '.join(sorted(unknown))}; "
                     f"known: {', '.join(c.name for c in CASES)}")
    outdir = Path(args.output)
    outdir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        outcomes = list(pool.map(lambda c: run_case(c, outdir), cases))
    results = list(zip(cases, outcomes))
    text = table(results)
    notes = failure_notes(results)
    wall = time.perf_counter() - start
    passed = sum(o.passed for o in outcomes)
    footer = f"\n{passed}/{len(outcomes)} cases pass ({wall:.0f} s wall).\n"
    print(text + footer, end="")
    if notes:
        print("\nFailed checks:\n" + notes, end="")
    document = ("# pdflow stiffness and extremes\n\n" + text + footer +
                ("\n## Failed checks\n\n" + notes if notes else ""))
    (outdir / "stability.md").write_text(document)
    print(f"\nwritten {outdir / 'stability.md'}")
    return 0 if passed == len(outcomes) else 1


if __name__ == "__main__":
    sys.exit(main())
