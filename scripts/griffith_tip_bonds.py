#!/usr/bin/env python3
"""Why a crack at m_r = 2 needs about 1.5 times Griffith's load to grow: griffith-tension with
its tip bonds logged (output.tip_bonds), column by column ahead of the initial tip, the load
(over LEFM's p_c) at which each column's first bond, shortest bond and last bond broke and at
which its broken share reached the crack observer's threshold (when it counts as cracked).
If the growth load were the measure's, the next column's shortest bond would break near p_c
and the column would count only later; if it is the lattice's, the shortest bond waits too.

    python scripts/griffith_tip_bonds.py [-o pdflow-out/griffith-tip-bonds] [--ranks 2]
        [--cases 0.01:2 0.005:2 0.0025:2 0.006666666666666667:3]

Writes OUTDIR/tip_bonds.md (and prints it); finished runs are read again.
"""

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pdflow.scene import load_scene  # noqa: E402
from pdflow.verification import fracture  # noqa: E402
from pdflow.verification.runs import finished_run, run_pdflow  # noqa: E402

SCENE = "griffith-tension"
COLUMNS = 6
DEFAULT_CASES = ("0.01:2", "0.005:2", "0.0025:2", "0.006666666666666667:3")


def overrides_of(dx, m_r):
    return [f"grid.dx={dx}", f"grid.m_r={m_r}", f"output.tip_bonds={COLUMNS}"]


def run_case(outdir, dx, m_r, ranks):
    overrides = overrides_of(dx, m_r)
    scene = load_scene(SCENE, overrides)
    out = outdir / f"dx{dx:.4g}-m{m_r:g}"
    run = finished_run(out, scene) or run_pdflow(out, SCENE, overrides, timeout=24 * 3600,
                                                 ranks=ranks)
    if run.returncode != 0:
        raise SystemExit(f"{out}: {run.exit_text()}")
    return run, scene


def table(results):
    lines = ["| dx [m] | m_r | column ahead | bonds | first / shortest / cracked / last "
             "bond at load / p_c |", "|---|---|---|---|---|"]
    for (dx, m_r), rows in results:
        for r in rows:
            loads = " / ".join(f"{r[key]:.3f}" for key in ("first", "shortest", "cracked",
                                                           "last"))
            lines.append(f"| {dx:.4g} | {m_r:g} | {r['column']} | {r['bonds']} | {loads} |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="pdflow-out/griffith-tip-bonds")
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--cases", nargs="*", default=list(DEFAULT_CASES),
                        metavar="DX:M_R")
    args = parser.parse_args()
    outdir = Path(args.output)
    outdir.mkdir(parents=True, exist_ok=True)
    results = []
    for case in args.cases:
        dx, m_r = (float(v) for v in case.split(":"))
        run, scene = run_case(outdir, dx, m_r, args.ranks)
        results.append(((dx, m_r), fracture.tip_column_loads(run, scene)))
    text = table(results)
    (outdir / "tip_bonds.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
