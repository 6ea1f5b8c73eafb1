#!/usr/bin/env python3
"""Turn the per-point CSVs of a scaling sweep into a table, a plot and a weak-scaling model.

    python scripts/scaling_report.py RESULTS_DIR [-o REPORT_DIR] [--latency 2e-6]
                                     [--bandwidth 5e9] [--project 1024]

Reads every CSV under RESULTS_DIR (as written by ``bench_scaling.py``: one row per run),
prints strong scaling (speed-up and efficiency T(1) / (P T(P)) per scene) and writes
scaling.md and scaling.png.

The weak-scaling projection is a MODEL, not a measurement: with N points per rank in a
square block of side n = sqrt(N) and ghost width g, a PD step exchanges u (2 values per
point) and the dilatation (1) with 8 neighbours (BOX stencil), about 4 g n + 4 g^2 points
each time, so
    T(P) = c N + 2 * 8 * latency + 8 bytes * 3 * (4 g n + 4 g^2) / bandwidth   (P > 1)
with c, the cost per point and step, taken from the measured 1-rank run, and latency and
bandwidth network parameters given on the command line (defaults: 2 us, 5 GB/s per rank,
InfiniBand-class). Collective reductions (probes, once every history step) add
log2(P) * latency per reduction.

The coupled step is modelled for the flow multigrid (``scaling-coupled-mg`` runs), whose CG
iteration count k does not depend on the ranks (measured on 1-3 ranks); block Jacobi's grows
with them and is not modelled. Its flow part adds, per step,
    c_f N + (k + 2) [2 log2(P) latency + sum over levels l of 4 (8 latency +
              8 bytes * 4 n_l / bandwidth)] + (k + 2) T_coarse(P)
with c_f the measured 1-rank flow cost per point (coupled-mg minus PD), n_l = n / 2^l the
block side on level l (levels while n_l >= 2), four one-value halo exchanges a level and
V-cycle (smoothing before and after, residual, transfer), and T_coarse the redundant direct
solve of the coarsest grid, which grows with P (about 4 P nodes, band 2 sqrt(P)): 32 P^1.5
flops at an assumed 1 GFlop/s plus the gather of its right-hand side.
"""

import argparse
import csv
import glob
import math
import os


def read_points(results):
    rows = []
    for path in glob.glob(os.path.join(results, "**", "*.csv"), recursive=True):
        with open(path) as f:
            for row in csv.DictReader(f):
                if "wall_per_step_s" in row:
                    row["path"] = path
                    rows.append(row)
    for row in rows:
        for key in ("ranks", "points", "steps"):
            row[key] = int(row[key])
        row["wall_per_step_s"] = float(row["wall_per_step_s"])
        row["cg_iterations_per_step"] = float(row.get("cg_iterations_per_step") or 0.0)
    return rows


WEAK = "-weak"    # the label suffix of weak-scaling runs (jobs/common.sh)


def weak_table(rows):
    """Measured weak scaling: efficiency T(1) / T(P) at a fixed number of points a rank."""
    group = sorted((r for r in rows if r["scene"].endswith(WEAK)), key=lambda r: r["ranks"])
    if not group:
        return None
    lines = ["| scene | ranks | points | s/step | efficiency |", "|---" * 5 + "|"]
    base = group[0]
    for row in group:
        lines.append(f"| {row['scene']} | {row['ranks']} | {row['points']} "
                     f"| {row['wall_per_step_s']:.4g} "
                     f"| {base['wall_per_step_s'] / row['wall_per_step_s']:.2f} |")
    return "\n".join(lines)


def strong_table(rows):
    lines = ["| scene | ranks | points | s/step | speed-up | efficiency |", "|---" * 6 + "|"]
    by_scene = {}
    for row in rows:
        if not row["scene"].endswith(WEAK):
            by_scene.setdefault((row["scene"], row["points"]), []).append(row)
    for (scene, points), group in sorted(by_scene.items()):
        group.sort(key=lambda r: r["ranks"])
        base = group[0]
        t_base = base["wall_per_step_s"] * base["ranks"]
        for row in group:
            speedup = t_base / row["wall_per_step_s"] / base["ranks"]
            efficiency = t_base / (row["ranks"] * row["wall_per_step_s"])
            lines.append(f"| {scene} | {row['ranks']} | {points} | {row['wall_per_step_s']:.4g} "
                         f"| {speedup:.2f} | {efficiency:.2f} |")
    return "\n".join(lines)


def halo_time(points_per_rank, ghost, latency, bandwidth, values=3, neighbours=8,
              exchanges=2):
    n = math.sqrt(points_per_rank)
    halo_points = 4 * ghost * n + 4 * ghost * ghost
    return exchanges * neighbours * latency + 8.0 * values * halo_points / bandwidth


def weak_model(cost_per_point, points_per_rank, ghost, latency, bandwidth, ranks):
    """Projected time per step and weak-scaling efficiency at each rank count."""
    compute = cost_per_point * points_per_rank
    out = []
    for p in ranks:
        halo = halo_time(points_per_rank, ghost, latency, bandwidth) if p > 1 else 0.0
        reduction = math.log2(p) * latency if p > 1 else 0.0
        total = compute + halo + reduction
        out.append((p, total, compute / total))
    return out


def coupled_weak_model(pd_cost, flow_cost, iterations, points_per_rank, ghost, latency,
                       bandwidth, ranks, flop_rate=1e9):
    """Projected coupled (multigrid) step and its weak-scaling efficiency (see the module
    docstring): the PD step of ``weak_model`` plus the flow solve."""
    n = math.sqrt(points_per_rank)
    pd_model = weak_model(pd_cost, points_per_rank, ghost, latency, bandwidth, ranks)
    out = []
    for p, pd, _ in pd_model:
        flow = flow_cost * points_per_rank
        if p > 1:
            per_cycle, side = 2 * math.log2(p) * latency, n
            while side >= 2:
                per_cycle += 4 * (8 * latency + 8.0 * 4 * side / bandwidth)
                side /= 2
            coarse = 32 * p ** 1.5 / flop_rate + math.log2(p) * latency + 8.0 * 4 * p / bandwidth
            flow += (iterations + 2) * (per_cycle + coarse)
        total = pd + flow
        out.append((p, total, (pd_cost + flow_cost) * points_per_rank / total))
    return out


def one_rank_run(rows, case):
    """The 1-rank strong-scaling row of a case ("pd", "coupled-mg": bench_scaling's labels,
    or the job scripts' with the "scaling-" prefix), or None."""
    found = [r for r in rows if r["ranks"] == 1 and r["scene"] in (case, "scaling-" + case)]
    return found[0] if found else None


def model_table(model):
    """Markdown lines of a weak-scaling model's (ranks, time, efficiency) rows."""
    return (["| ranks | s/step (model) | efficiency (model) |", "|---|---|---|"] +
            [f"| {p} | {t:.4g} | {e:.3f} |" for p, t, e in model] + [""])


def coupled_model_text(rows, args, ranks):
    """The coupled weak-scaling model's lines, or [] without 1-rank PD and coupled-mg runs."""
    pd, mg = one_rank_run(rows, "pd"), one_rank_run(rows, "coupled-mg")
    if pd is None or mg is None or not mg.get("cg_iterations_per_step"):
        return []
    pd_cost = pd["wall_per_step_s"] / pd["points"]
    flow_cost = (mg["wall_per_step_s"] - pd["wall_per_step_s"]) / mg["points"]
    iterations = mg["cg_iterations_per_step"]
    model = coupled_weak_model(pd_cost, flow_cost, iterations, mg["points"], args.ghost,
                               args.latency, args.bandwidth, ranks)
    return ["## Weak scaling of the coupled step with the flow multigrid (model)", "",
            f"PD cost c = {pd_cost:.3e} s and flow cost c_f = {flow_cost:.3e} s a point and "
            f"step, {iterations:.2f} CG iterations a step (measured, 1 rank, {mg['points']} "
            "points); network as above; coarse solve at 1 GFlop/s (assumed)", ""] + \
        model_table(model)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results")
    parser.add_argument("-o", "--output", default=None)
    parser.add_argument("--latency", type=float, default=2e-6)
    parser.add_argument("--bandwidth", type=float, default=5e9)
    parser.add_argument("--ghost", type=int, default=2)
    parser.add_argument("--project", type=int, default=1024)
    args = parser.parse_args()
    out = args.output or os.path.join(args.results, "report")
    os.makedirs(out, exist_ok=True)
    rows = read_points(args.results)
    if not rows:
        raise SystemExit(f"no scaling CSVs under {args.results}")
    text = ["## Strong scaling (measured)", "", strong_table(rows), ""]
    weak = weak_table(rows)
    if weak:
        text += ["## Weak scaling (measured)", "", weak, ""]
    base = one_rank_run(rows, "pd")
    if base is not None:
        cost = base["wall_per_step_s"] / base["points"]
        ranks = [2 ** k for k in range(0, int(math.log2(args.project)) + 1)]
        model = weak_model(cost, base["points"], args.ghost, args.latency, args.bandwidth, ranks)
        text += ["## Weak scaling (model)", "",
                 f"cost per point and step c = {cost:.3e} s (measured, 1 rank, "
                 f"{base['points']} points); latency {args.latency:g} s, bandwidth "
                 f"{args.bandwidth:g} B/s, ghost width {args.ghost} (assumed)", ""]
        text += model_table(model) + coupled_model_text(rows, args, ranks)
    report = "\n".join(text) + "\n"
    print(report)
    with open(os.path.join(out, "scaling.md"), "w") as f:
        f.write(report)
    plot(rows, out)


def plot(rows, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    scenes = sorted({r["scene"] for r in rows if not r["scene"].endswith(WEAK)})
    for scene in scenes:
        group = sorted((r for r in rows if r["scene"] == scene), key=lambda r: r["ranks"])
        base = group[0]["wall_per_step_s"] * group[0]["ranks"]
        ax.plot([r["ranks"] for r in group],
                [base / (r["ranks"] * r["wall_per_step_s"]) for r in group], "o-", label=scene)
    ax.set_xscale("log", base=2)
    ax.set_xlabel("ranks")
    ax.set_ylabel("parallel efficiency")
    ax.set_ylim(0, 1.1)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, "scaling.png"), dpi=120)


if __name__ == "__main__":
    main()
