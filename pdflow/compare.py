"""``python -m pdflow compare RUN_A RUN_B``: what differs between two finished runs.

The report: each run in one line, the scenes' differences as dotted paths (the form
``--set`` takes), then per history column the largest absolute and relative difference over
the common times (``pdflow.analysis.histories``). The runs are equal when their histories
have the same columns and each is equal to the tolerance; the scenes may differ (a changed
progress interval computes the same run).
"""

import math

from pdflow.analysis.histories import compare_histories
from pdflow.errors import RunOutputError
from pdflow.scene.differences import scene_differences, value_text

#: the default tolerance: runs on other rank counts sum in another order
DEFAULT_RTOL, DEFAULT_ATOL = 1e-10, 0.0


def describe_run(letter, run):
    s = run.summary
    ranks = s.get("mpi_size")
    return (f"{letter}  {run.path}: {s.get('scene')}, {ranks} rank{'s' if ranks != 1 else ''}, "
            f"{s.get('status')}, {s.get('steps')} steps")


def scene_lines(a, b):
    found = scene_differences(a.scene, b.scene)
    if not found:
        return ["scenes: the same"]
    return [f"scenes differ at {len(found)} path{'s' if len(found) > 1 else ''} (A / B):"] + \
        [f"  {path} = {value_text(x)} / {value_text(y)}" for path, x, y in found]


def history_lines(comparison, a, b, rtol, atol):
    times, rows_a, rows_b = comparison.times, len(a["time"]), len(b["time"])
    if comparison.same_times:
        lines = [f"history: the same {times.size} times in both"]
    elif times.size:
        lines = [f"history: A's {times.size} of {rows_a} times within B's span "
                 f"[{times[0]:.6g}, {times[-1]:.6g}] s, B ({rows_b} rows) interpolated there"]
    else:
        lines = ["history: no common times (the runs' time spans do not overlap)"]
    if comparison.columns:
        width = max(len(c.name) for c in comparison.columns) + 2
        lines.append(f"  {'column':<{width}}{'max abs diff':>14}{'max rel diff':>14}")
        lines += [f"  {c.name:<{width}}{c.absolute:>14.4g}{c.relative:>14.4g}"
                  f"{'' if c.equal else '   differs'}" for c in comparison.columns]
    for letter, only in (("A", comparison.only_a), ("B", comparison.only_b)):
        if only:
            lines.append(f"columns of {letter} only: {', '.join(only)}")
    tolerance = f"rtol = {rtol:g}, atol = {atol:g}"
    if comparison.equal:
        lines.append(f"equal to {tolerance}")
    else:
        differing = comparison.differing() + comparison.only_a + comparison.only_b
        lines.append(f"not equal to {tolerance}" +
                     (f": {', '.join(differing)}" if differing else ""))
    return lines


def compare_runs(a, b, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL):
    """(report lines, equal) of two runs (``pdflow.io.RunOutput``)."""
    for name, value in (("--rtol", rtol), ("--atol", atol)):
        if not 0.0 <= value < math.inf:
            raise RunOutputError(f"{name} = {value:g}: must be a finite number >= 0")
    for run in (a, b):
        if not run.history:
            raise RunOutputError(f"{run.path}: no history.csv to compare (a patch test "
                                 f"writes none)")
    comparison = compare_histories(a.history, b.history, rtol, atol)
    lines = [describe_run("A", a), describe_run("B", b)] + scene_lines(a, b) + \
        history_lines(comparison, a.history, b.history, rtol, atol)
    return lines, comparison.equal
