#!/usr/bin/env python3
"""What the paper's section-6 claims depend on: the forerunning cases under each
reconstructed choice, varied one at a time from the default reconstruction.

For every variant: case 1 (dry) and case 2 (saturated) under crack-face pressure, and case 3
(injection). Per case: crack length (main crack) and damage front at 0.3, 0.6 and 1 ms,
forerunning events (edge damage apart), mean tip speed, the largest pore pressure on the
crack line ahead of the main tip at 1 ms, wall time; per variant the saturated/dry ratio of
crack length and damage front at 1 ms and whether the paper's claim "the saturated crack runs
further than the dry one under the same load" holds. Writes OUTDIR/study.csv and
OUTDIR/study.md; runs that finished are read again, killed ones continued from their checkpoint.

The study has a resolution axis and a time-step axis: ``--dx`` takes several grids and
``--dt-factors`` several steps as fractions of time.dt = auto's (1: the stable bound's 0.9,
0.5: half of it); each (variant, case, dx, dt) is one run. OUTDIR/convergence.csv holds the
columns variant,case,dx,dt,m_r,crack_0.5ms,crack_1ms,front_0.5ms,front_1ms,events (SI), and
``--data PATH`` writes the same table there too (docs/data/forerunning_convergence.csv);
with several grids OUTDIR/ratio_vs_dx.png plots the saturated / dry ratio against dx.

    python scripts/forerunning_study.py [-o pdflow-out/forerunning-study] [--ranks 2]
        [--dx 0.005 ...] [--dt-factors 1 ...] [--only VARIANT ...]
        [--cases dry saturated injection] [--set k=v ...] [--data PATH] [--read-only]
        [--study-data PATH] [--recorded CSV ...] [--list | --task N]

On a cluster each run can be one task of an array job (jobs/slurm/pdflow-study-array.sbatch):
``--list`` prints the runs, ``--task N`` makes the N-th alone, and ``--read-only`` with the
same grids and steps writes the tables from the finished runs. ``--recorded CSV ...`` (with
``--read-only``) lets stored tables stand for the runs not found in OUTDIR, so
that the ratios, verdicts, figure and ``--data`` come out whole on a machine that holds only
some of the runs; ``--study-data PATH`` writes every measure of the runs (study.csv's
columns, docs/data/forerunning_study.csv), and such a table, read by ``--recorded``, gives
the event tables too.

The default reconstruction is the built-in scenes' (docs/forerunning.md); ``--set`` goes to
every run (a larger specimen, say: ``--set domain.width=2.0``).
"""

import argparse
import csv
import json
import shlex
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pdflow.analysis.fronts import value_at  # noqa: E402
from pdflow.scene import load_scene  # noqa: E402
from pdflow.verification.runs import finished_run, first_run, study_run  # noqa: E402

CASES = (("dry", "forerunning-dry"), ("saturated", "forerunning-saturated"),
         ("injection", "forerunning-injection"))
TIMES = (3e-4, 5e-4, 6e-4, 1e-3)
#: a zone at least this far ahead of the main tip is beyond the horizon of every grid of the
#: study (2 dx at 5 mm): forerunning, not the tip's own non-local damage; the same length
#: at every grid, so that its count can converge
FAR = 0.01

#: variant -> (what it changes, overrides of the dry, saturated and injection runs)
VARIANTS = {
    "default": ("the built-in reconstruction", [], [], []),
    "free sides": ("solid top and bottom free instead of clamped",
                   ["boundaries.top=free", "boundaries.bottom=free"],
                   ["boundaries.top=free", "boundaries.bottom=free"],
                   ["boundaries.top=free", "boundaries.bottom=free"]),
    "impermeable sides": ("flow outer sides impermeable instead of drained", None,
                          ["flow.boundaries.top=impermeable", "flow.boundaries.bottom=impermeable",
                           "flow.boundaries.right=impermeable"],
                          ["flow.boundaries.top=impermeable", "flow.boundaries.bottom=impermeable",
                           "flow.boundaries.right=impermeable"]),
    "H 0.8 m": ("specimen height 0.8 m instead of 0.4 m",
                ["domain.height=0.8", "fracture.crack_path.y=0.4", "fracture.initial_crack.y=0.4",
                 "loads.0.y=0.4"],
                ["domain.height=0.8", "fracture.crack_path.y=0.4", "fracture.initial_crack.y=0.4",
                 "loads.0.y=0.4"],
                ["domain.height=0.8", "fracture.crack_path.y=0.4", "fracture.initial_crack.y=0.4",
                 "flow.sources.0.at=[0.0,0.4]", "probes.0.at=[0.0,0.4]"]),
    "loaded 50 mm": ("crack faces loaded over x in [0, 50 mm] instead of [0, 25 mm]",
                     ["loads.0.to=0.05"], ["loads.0.to=0.05"], None),
    "c2 0.5": ("fracture threshold c2 = 0.5 (c1 = 0.4) instead of 0.35 (0.25)", None,
               ["fracture.c1=0.4", "fracture.c2=0.5"], ["fracture.c1=0.4", "fracture.c2=0.5"]),
    "pd coupling": ("momentum coupling through the PD term (Eq. 2.14) instead of the FE Q", None,
                    ["flow.coupling=pd"], ["flow.coupling=pd"]),
    "pd symmetric": ("the PD term in the momentum row and its transpose (alpha d(V theta)) in "
                     "the flow row instead of the FE Q in both", None,
                     ["flow.coupling=pd-symmetric"], ["flow.coupling=pd-symmetric"]),
    "conserved": ("volume-conserving fracture flow (transmissivity law)", None,
                  ["fracture.volume_coupling=conserved",
                   "fracture.permeability_law=transmissivity"],
                  ["fracture.volume_coupling=conserved",
                   "fracture.permeability_law=transmissivity"]),
    "conserved cavitation": ("volume-conserving fracture flow with a cavitation floor at "
                             "-0.1 MPa (a vapour-filled lag)", None,
                             ["fracture.volume_coupling=conserved",
                              "fracture.permeability_law=transmissivity",
                              "flow.min_pressure=-1e5"],
                             ["fracture.volume_coupling=conserved",
                              "fracture.permeability_law=transmissivity",
                              "flow.min_pressure=-1e5"]),
    "cavitation": ("a cavitation floor at -0.1 MPa", None, ["flow.min_pressure=-1e5"],
                   ["flow.min_pressure=-1e5"]),
    "m_r 3": ("m_r = 3 instead of 2 at the same dx (a horizon 1.5 times larger; the m_r = 2 "
              "family traps a crack at about 1.5 times Griffith's load)",
              ["grid.m_r=3"], ["grid.m_r=3"], None),
    "in situ 10 MPa": ("an in-situ pore pressure of 10 MPa with the floor at -0.1 MPa", None,
                       ["flow.initial_pressure=1e7", "flow.drained_pressure=1e7",
                        "flow.min_pressure=-1e5"],
                       ["flow.initial_pressure=1e7", "flow.drained_pressure=1e7",
                        "flow.min_pressure=-1e5"]),
    "update every 10": ("the injection's flow properties follow damage every 10 steps "
                        "instead of every step", None, None, ["fracture.flow_update_every=10"]),
}
CONVERGENCE_COLUMNS = ("variant", "case", "dx", "dt", "m_r", "crack_0.5ms", "crack_1ms",
                       "front_0.5ms", "front_1ms", "events")
COLUMNS = ("variant", "case", "dx", "dt", "dt_factor", "m_r", "status") + \
    tuple(f"{m}_{t * 1e3:g}ms" for m in ("crack", "front") for t in TIMES) + \
    ("events", "edge_damage", "far_events", "farthest_ahead", "joins", "largest_jump",
     "first_event_time", "first_event_ahead",
     "mean_tip_speed", "max_pressure_ahead", "wall_time")
#: the saturated / dry measures the claim "saturated further" is judged on
RATIOS = ("crack_1ms", "crack_0.5ms", "front_1ms", "front_0.5ms")


def coarse(dx, case):
    fields = "[displacement,damage]" if case == "dry" else "[displacement,damage,pressure]"
    return [f"grid.dx={dx}", "time.dt=auto", "output.times=[1e-3]", f"output.fields={fields}",
            "output.damage_map_times=[]"] + \
        ([] if case == "dry" else ["output.pressure_map_times=[]"])


def run_one(out, scene_name, overrides, ranks, read_only=False):
    """(run, summary) of one run, read again when it finished for the same scene, or one
    whose outputs differ only in what observers write (a scene's own full-size run moved into
    the study's folder; with ``read_only``, a run not found is reported as not run)."""
    try:
        scene = load_scene(scene_name, overrides)
    except Exception as err:          # a refused combination: reported, not run
        return None, {"status": f"refused: {err}"}
    found = finished_run(out, scene, observers_may_differ=True)
    if found is not None:
        return found, found.summary()
    if read_only:
        return None, {"status": "not run"}
    run = study_run(out, scene_name, overrides, ranks, observers_may_differ=True)
    summary = run.summary() or {"status": f"exit {run.returncode}: {run.error_line()[:200]}"}
    if run.returncode == 2:
        summary = {"status": f"refused: {run.error_line()[:200]}"}
    return run, summary


def pressure_ahead(run, summary):
    """The largest pore pressure on the point row above the crack line, ahead of the main tip,
    at the last field output."""
    import h5py
    from pdflow.io.fields import read_field
    path = run.out / "fields.h5"
    with h5py.File(path, "r") as f:
        last = len(f["times"][()]) - 1
    scene = summary["parameters"]
    dx = scene["grid"]["dx"]
    row = int(np.floor(scene["fracture"]["crack_path"]["y"] / dx))
    tip = int(round(summary["results"]["crack_length_final"] / dx))
    line = read_field(path, "pressure", last)[row]
    return float(line[tip:].max()) if tip < line.size else float("nan")


def time_step_overrides(out, scene_name, overrides, factor, read_only=False):
    """time.dt for ``factor`` times the step time.dt = auto takes (none for 1), from the
    probe run in ``out`` when it is there (a read-only study finds it so), else a new one."""
    if factor == 1.0:
        return []
    path = out / "summary.json"
    if path.exists():
        summary = json.loads(path.read_text())
    elif read_only:
        return []
    else:
        summary = first_run(out, scene_name, overrides)
    return [f"time.dt={factor * summary['dt']!r}"]


def measure(variant, case, run, summary, dx, factor):
    row = {"variant": variant, "case": case, "dx": dx, "dt_factor": factor,
           "status": summary["status"]}
    if summary["status"] != "done":
        return row
    row.update(dt=summary["dt"], m_r=summary["parameters"]["grid"]["m_r"])
    h = run.history()
    results = summary["results"]
    for t in TIMES:
        label = f"{t * 1e3:g}ms"
        row[f"crack_{label}"] = value_at(h["time"], h["crack_length"], t)
        row[f"front_{label}"] = value_at(h["time"], h["damage_front"], t)
    row.update(event_measures(h, results["forerunning_events"]))
    row.update(events=len(results["forerunning_events"]), edge_damage=len(results["edge_damage"]),
               mean_tip_speed=results["mean_tip_speed"], wall_time=summary["wall_time"],
               max_pressure_ahead=pressure_ahead(run, summary) if case != "dry" else None)
    return row


#: the statuses of a row whose every measure is known (a run read here, or a stored row of
#: ``--study-data``'s columns); a stored row of ``--data``'s columns alone is "recorded"
MEASURED = ("done", "recorded in full")
COUNTS = ("events", "edge_damage", "far_events", "joins")


def read_recorded(path):
    """The rows of a stored table (``--data``'s or ``--study-data``'s columns), numbers as
    numbers, an empty cell as None."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for key, text in r.items():
            if key not in ("variant", "case", "status"):
                r[key] = None if text in ("", None) else int(text) if key in COUNTS \
                    else float(text)
    return rows


def recorded_row(table, variant, case, dx, factor):
    """The stored row standing for run (variant, case, dx, dt factor), or None: a row is
    the first step's when its dt is the largest stored for its variant, case and dx, and
    factor f's when its dt is f times that one."""
    same = [r for r in table if (r["variant"], r["case"]) == (variant, case) and
            np.isclose(r["dx"], dx, rtol=1e-9)]
    if not same:
        return None
    first = max(r["dt"] for r in same)
    full = [r for r in same if all(key in r for key in COLUMNS)]
    for r in full + same:             # a row of every measure first
        if np.isclose(r["dt"], factor * first, rtol=1e-9):
            return dict(r, dt_factor=factor,
                        status="recorded in full" if r in full else "recorded")
    return None


def event_measures(h, events):
    """The first forerunning event's time and distance ahead of the tip, the events at least
    FAR ahead and the farthest, how many zones joined the main crack, and the largest jump of
    the main crack at a join (its length at the first history row after the join less the
    row before)."""
    t, crack = np.asarray(h["time"]), np.asarray(h["crack_length"])
    jumps = []
    for event in events:
        k = int(np.searchsorted(t, event.get("joined_at") or np.inf))
        if 0 < k < t.size:
            jumps.append(float(crack[k] - crack[k - 1]))
    first = events[0] if events else {}
    ahead = [e["distance_ahead"] for e in events]
    return {"first_event_time": first.get("time"), "first_event_ahead": first.get("distance_ahead"),
            "far_events": sum(a >= FAR for a in ahead), "farthest_ahead": max(ahead, default=None),
            "joins": len(jumps), "largest_jump": max(jumps) if jumps else None}


def claim(rows):
    """Saturated / dry of each of RATIOS and whether the saturated crack is further at
    1 ms."""
    by_case = {r["case"]: r for r in rows}
    dry, wet = by_case.get("dry"), by_case.get("saturated")
    if not dry or not wet or "crack_1ms" not in dry or "crack_1ms" not in wet:
        return None
    ratios = {m: wet[m] / dry[m] if dry[m] else float("nan") for m in RATIOS}
    return dict(ratios, holds=bool(ratios["crack_1ms"] > 1.0))


def grid_verdicts(ratios):
    """Per variant and measure of RATIOS: the ratio at every (dx, dt factor), the Richardson
    estimate of the three finest grids at the first dt factor, the finest grid's dt spread
    and the verdict on "saturated further" (pdflow.analysis.grid_convergence)."""
    from pdflow.analysis.grid_convergence import richardson, verdict
    out = []
    for variant in dict.fromkeys(v for v, _, _ in ratios):
        found = {(dx, f): c for (v, dx, f), c in ratios.items() if v == variant and c}
        grids = sorted({dx for dx, _ in found}, reverse=True)
        factors = list(dict.fromkeys(f for _, f in found))
        if not grids:
            continue
        for measure in RATIOS:
            by = {key: c[measure] for key, c in found.items()}
            main = [dx for dx in grids if (dx, factors[0]) in by]
            estimate = richardson(main[-3:], [by[(dx, factors[0])] for dx in main[-3:]]) \
                if len(main) >= 3 else None
            finest = [by[(grids[-1], f)] for f in factors if (grids[-1], f) in by]
            judged = verdict(finest, estimate)
            if len(factors) > 1 and len(finest) < len(factors):
                judged += f" (no dt spread at {grids[-1] * 1e3:.3g} mm)"
            out.append({"variant": variant, "measure": measure, "grids": grids,
                        "factors": factors, "values": by, "estimate": estimate,
                        "verdict": judged, "extrapolated": main[-3:]})
    return out


def verdict_markdown(verdicts):
    lines = ["| variant | saturated / dry | ratio at dx [mm] (dt auto / spread over dt) | "
             "order (of the grids [mm]) | Richardson limit +- GCI | "
             "verdict on \"saturated further\" |",
             "|---|---|---|---|---|---|"]
    for v in verdicts:
        cells = []
        for dx in v["grids"]:
            at = [v["values"][(dx, f)] for f in v["factors"] if (dx, f) in v["values"]]
            spread = f" [{min(at):.3f}, {max(at):.3f}]" if len(at) > 1 else ""
            cells.append(f"{dx * 1e3:.3g}: {cell(at[0], '.3f')}{spread}")
        e = v["estimate"]
        used = "/".join(f"{dx * 1e3:.3g}" for dx in v["extrapolated"])
        order = "-" if e is None else f"{e.order:.2f} ({used})"
        lines.append(f"| {v['variant']} | {v['measure'].replace('_', ' at ')} | "
                     f"{'; '.join(cells)} | {order} | "
                     f"{'not converged' if e is None else f'{e.limit:.3f} +- {e.gci:.3f}'} | "
                     f"{v['verdict']} |")
    return "\n".join(lines)


def event_markdown(rows):
    lines = [f"| variant | case | dx [mm] | dt x | events | at least {FAR * 1e3:g} mm ahead | "
             "farthest ahead [mm] | joins | largest jump [mm] | first event [us] | "
             "its distance ahead [mm] |", "|---" * 11 + "|"]
    for r in rows:
        if r["status"] in MEASURED:
            lines.append(f"| {r['variant']} | {r['case']} | {r['dx'] * 1e3:.3g} | "
                         f"{r['dt_factor']:g} | {r['events']} | {r['far_events']} | "
                         f"{scaled(r['farthest_ahead'], 1e3)} | {r['joins']} | "
                         f"{scaled(r['largest_jump'], 1e3)} | "
                         f"{scaled(r['first_event_time'], 1e6)} | "
                         f"{scaled(r['first_event_ahead'], 1e3)} |")
    return "\n".join(lines)


def event_verdicts(rows):
    """Per variant and case, over every grid and dt that ran: the range of the event count,
    of the joins and of the largest jump, and the verdicts on the paper's first two claims,
    "forerunning occurs" (an event at least FAR ahead of the tip) and "the crack advances by
    jumps" (a zone joins it): holds / fails when every run agrees, else not settled."""
    def judge(counts):
        return "holds" if min(counts) > 0 else "fails" if max(counts) == 0 else "not settled"
    out = {}
    for r in (r for r in rows if r["status"] in MEASURED):
        out.setdefault((r["variant"], r["case"]), []).append(r)
    lines = [f"| variant | case | runs | events | at least {FAR * 1e3:g} mm ahead | "
             "forerunning occurs | joins | largest jump [mm] | advances by jumps |",
             "|---" * 9 + "|"]
    for (variant, case), found in out.items():
        events, joins = [r["events"] for r in found], [r["joins"] for r in found]
        far = [r["far_events"] for r in found]
        jumps = [r["largest_jump"] for r in found if r["largest_jump"] is not None]
        jump = "-" if not jumps else f"{min(jumps) * 1e3:.3g}-{max(jumps) * 1e3:.3g}"
        lines.append(f"| {variant} | {case} | {len(found)} | {min(events)}-{max(events)} | "
                     f"{min(far)}-{max(far)} | {judge(far)} | {min(joins)}-{max(joins)} | "
                     f"{jump} | {judge(joins)} |")
    return "\n".join(lines)


def scaled(value, factor):
    return "-" if value is None else format(value * factor, ".3g")


def compare_with(path, rows, measures=("crack_0.5ms", "crack_1ms")):
    """The study's finished rows against those of a stored convergence table with the same
    variant, case, dx and dt: a markdown table and the largest relative difference."""
    with open(path, newline="") as f:
        stored = list(csv.DictReader(f))
    heads = " | ".join(f"{m} stored / now [m]" for m in measures)
    lines = [f"| variant | case | dx [mm] | {heads} |", "|---|---|---|" + "---|" * len(measures)]
    worst = 0.0
    for r in (r for r in rows if r["status"] == "done"):
        for old in stored:
            if (old["variant"], old["case"]) == (r["variant"], r["case"]) and \
                    np.isclose(float(old["dx"]), r["dx"], rtol=1e-9) and \
                    np.isclose(float(old["dt"]), r["dt"], rtol=1e-9):
                pairs = [(float(old[m]), r[m]) for m in measures]
                worst = max([worst] + [abs(b - a) / abs(a) for a, b in pairs if a])
                lines.append(f"| {r['variant']} | {r['case']} | {r['dx'] * 1e3:.3g} | " +
                             " | ".join(f"{a:.4g} / {b:.4g}" for a, b in pairs) + " |")
    return "\n".join(lines), worst


def cell(value, fmt):
    return "-" if value is None or (isinstance(value, float) and np.isnan(value)) else \
        format(value, fmt)


def markdown(rows, claims):
    times = " / ".join(f"{t * 1e3:g}" for t in TIMES)
    lines = [f"| variant | case | dx [m] | dt [s] | status | crack {times} ms [m] | "
             f"front {times} ms [m] | events (edge) | mean tip speed [m/s] | "
             "max p ahead of the tip [MPa] | wall [s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["status"] == "recorded":
            lines.append(f"| {r['variant']} | {r['case']} | {r['dx']:g} | {r['dt']:.3g} | "
                         f"recorded | - / {r['crack_0.5ms']:.3f} / - / {r['crack_1ms']:.3f} | "
                         f"- / {r['front_0.5ms']:.3f} / - / {r['front_1ms']:.3f} | "
                         f"{r['events']} | | | |")
            continue
        if r["status"] not in MEASURED:
            lines.append(f"| {r['variant']} | {r['case']} | {r['dx']:g} | | {r['status']} "
                         "| | | | | | |")
            continue
        crack = " / ".join(cell(r[f"crack_{t * 1e3:g}ms"], ".3f") for t in TIMES)
        front = " / ".join(cell(r[f"front_{t * 1e3:g}ms"], ".3f") for t in TIMES)
        pressure = cell(None if r["max_pressure_ahead"] is None else
                        r["max_pressure_ahead"] / 1e6, ".3g")
        lines.append(f"| {r['variant']} | {r['case']} | {r['dx']:g} | {r['dt']:.3g} | "
                     f"{r['status']} | "
                     f"{crack} | {front} | "
                     f"{r['events']} ({r['edge_damage']}) | {cell(r['mean_tip_speed'], '.4g')} | "
                     f"{pressure} | {r['wall_time']:.0f} |")
    lines += ["", "| variant | what it changes | saturated / dry crack at 1 ms | "
              "saturated / dry front at 1 ms | saturated further (the paper's claim) |",
              "|---|---|---|---|---|"]
    for variant, (name, c) in claims.items():
        what = VARIANTS[name][0]
        if c is None:
            lines.append(f"| {variant} | {what} | - | - | - |")
        else:
            lines.append(f"| {variant} | {what} | {c['crack_1ms']:.3f} | "
                         f"{c['front_1ms']:.3f} | {'yes' if c['holds'] else 'no'} |")
    return "\n".join(lines)


def plot_ratios(path, ratios):
    """The saturated / dry crack at 1 ms against dx, a line per variant (the first dt
    factor's), the other dt factors as open markers and the spread over them as a band."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.0, 4.8))
    grids_drawn = set()
    for variant in dict.fromkeys(v for v, _, _ in ratios):
        by_dx = {}
        for (name, dx, factor), c in ratios.items():
            if name == variant and c is not None:
                by_dx.setdefault(dx, []).append((factor, c["crack_1ms"]))
        if not by_dx:
            continue
        grids = sorted(by_dx)
        grids_drawn.update(grids)
        first = [values[0][1] for values in (by_dx[dx] for dx in grids)]
        line, = ax.plot([dx * 1e3 for dx in grids], first, "o-", label=variant)
        others = [(dx * 1e3, r) for dx in grids for _, r in by_dx[dx][1:]]
        if others:
            ax.plot(*zip(*others), "o", mfc="none", color=line.get_color())
        ax.fill_between([dx * 1e3 for dx in grids], [min(r for _, r in by_dx[dx]) for dx in grids],
                        [max(r for _, r in by_dx[dx]) for dx in grids], color=line.get_color(),
                        alpha=0.2)
    ax.axhline(1.0, color="k", lw=0.8, ls=":")
    ax.set_xscale("log")
    ticks = sorted(dx * 1e3 for dx in grids_drawn)
    ax.set_xticks(ticks, [f"{t:.3g}" for t in ticks])
    ax.minorticks_off()
    ax.invert_xaxis()
    ax.set_xlabel("dx [mm] (open markers: half the time step; band: the spread over dt)")
    ax.set_ylabel("saturated / dry crack length at 1 ms")
    ax.set_title("The paper's claim (above 1: saturated faster) against the grid")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_folder(outdir, variant, case, dx, factor):
    name = f"{variant.replace(' ', '-')}-{case}-dx{dx:g}"
    return outdir / (name if factor == 1.0 else f"{name}-dt{factor:g}")


def write_csv(path, rows, columns):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def task_lines(args):
    """One line of arguments per run of the study (variant, case, dx, dt factor), which run
    alone make that run; the dry case of a variant that leaves it alone is the default's."""
    lines = []
    for dx in args.dx:
        for factor in args.dt_factors:
            for variant in args.only:
                _, *per_case = VARIANTS[variant]
                for (case, _), extra in zip(CASES, per_case):
                    if extra is not None and case in args.cases:
                        lines.append(f"--only '{variant}' --cases {case} --dx {dx!r} "
                                     f"--dt-factors {factor:g}")
    return lines


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="pdflow-out/forerunning-study")
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--dx", type=float, nargs="+", default=[0.005])
    parser.add_argument("--dt-factors", type=float, nargs="+", default=[1.0],
                        help="time steps as fractions of time.dt = auto's")
    parser.add_argument("--only", nargs="*", default=list(VARIANTS), choices=list(VARIANTS),
                        metavar="VARIANT", help=f"the variants: {', '.join(VARIANTS)}")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--cases", nargs="*", default=[case for case, _ in CASES],
                        choices=[case for case, _ in CASES],
                        help="the cases to run (the claim needs dry and saturated)")
    parser.add_argument("--data", help="also write the convergence table here")
    parser.add_argument("--study-data", metavar="PATH",
                        help="also write every measure of the runs (study.csv's columns) "
                             "here: a table --recorded reads with the event tables too")
    parser.add_argument("--compare", metavar="CSV",
                        help="compare the finished runs with a stored convergence table "
                             "(same variant, case, dx and dt) and report the largest "
                             "relative difference of the crack at 0.5 and 1 ms")
    parser.add_argument("--read-only", action="store_true",
                        help="read the finished runs, run nothing (tables of what exists)")
    parser.add_argument("--recorded", metavar="CSV", nargs="+", default=[],
                        help="with --read-only, stored tables whose rows stand for the runs "
                             "not found here (a machine that lost its outputs, tasks run "
                             "elsewhere): they enter the ratios, the verdicts, the figure and "
                             "--data, and the event tables where the table is --study-data's")
    parser.add_argument("--list", action="store_true",
                        help="print the study's runs, one line of this script's arguments "
                             "each (an array job's tasks: jobs/study_task.sh), run nothing")
    parser.add_argument("--task", type=int, default=None, metavar="N",
                        help="make only the N-th run of --list (from 0) and write no tables: "
                             "one array task; --read-only afterwards assembles them")
    args = parser.parse_args()
    tasks = task_lines(args)
    if args.list:
        print("\n".join(tasks))
        return 0
    if args.task is not None:
        if not 0 <= args.task < len(tasks):
            raise SystemExit(f"--task {args.task}: the study has runs 0..{len(tasks) - 1}")
        args = parser.parse_args(sys.argv[1:] + shlex.split(tasks[args.task]))
    outdir = Path(args.output)
    outdir.mkdir(parents=True, exist_ok=True)
    rows, claims, ratios = [], {}, {}
    recorded = [r for path in args.recorded for r in read_recorded(path)]
    for dx in args.dx:
        for factor in args.dt_factors:
            for variant in args.only:
                _, *per_case = VARIANTS[variant]
                found = []
                for (case, scene_name), extra in zip(CASES, per_case):
                    if extra is None or case not in args.cases:   # not this variant's
                        continue
                    out = run_folder(outdir, variant, case, dx, factor)
                    overrides = coarse(dx, case) + args.set + extra
                    overrides += time_step_overrides(out.with_name(out.name + "-probe"),
                                                     scene_name, overrides, factor,
                                                     args.read_only)
                    run, summary = run_one(out, scene_name, overrides, args.ranks,
                                           args.read_only)
                    stored = recorded_row(recorded, variant, case, dx, factor) \
                        if summary["status"] == "not run" else None
                    found.append(stored or measure(variant, case, run, summary, dx, factor))
                    print(json.dumps(found[-1]), flush=True)
                # a variant that leaves the dry case alone compares with the default's dry run
                default_dry = [r for r in rows if r["variant"] == "default" and
                               r["case"] == "dry" and r["dx"] == dx and r["dt_factor"] == factor]
                label = variant if (len(args.dx), len(args.dt_factors)) == (1, 1) else \
                    f"{variant} (dx {dx:g}, dt x {factor:g})"
                claims[label] = (variant, claim(found if any(r["case"] == "dry" for r in found)
                                                else default_dry + found))
                ratios[(variant, dx, factor)] = claims[label][1]
                rows += [r for r in found if r["variant"] == variant]
    if args.task is not None:
        return 0
    write_csv(outdir / "study.csv", rows, COLUMNS)
    tabled = [r for r in rows if r["status"] in MEASURED + ("recorded",)]
    write_csv(outdir / "convergence.csv", tabled, CONVERGENCE_COLUMNS)
    for path, found, columns in ((args.data, tabled, CONVERGENCE_COLUMNS),
                                 (args.study_data, [r for r in rows if r["status"] in MEASURED],
                                  COLUMNS)):
        if path:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            write_csv(path, found, columns)
    if len(args.dx) > 1 and any(c is not None for c in ratios.values()):
        plot_ratios(outdir / "ratio_vs_dx.png", ratios)     # none for case 3 alone
    text = markdown(rows, claims)
    if len(args.dx) > 1:
        text += "\n\n" + verdict_markdown(grid_verdicts(ratios))
    text += "\n\n" + event_markdown(rows) + "\n\n" + event_verdicts(rows)
    if args.compare:
        table, worst = compare_with(args.compare, rows)
        text += f"\n\nAgainst {args.compare}: largest relative difference {worst:.3g}\n\n{table}"
    (outdir / "study.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
