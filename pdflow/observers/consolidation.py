"""Errors of the column's probes against the exact u-p solution (the paper's section 4):
``results.error`` and consolidation.png (the form of Figs. 5.1 and 5.2)."""

import os

import numpy as np

from pdflow.analysis import plots
from pdflow.observers.base import Observer


FIGURE = "consolidation.png"


class ConsolidationError(Observer):
    """``column``: the exact solution (``analysis.consolidation.Column``); ``probes``:
    {"u_top": (probe name, height), "p_bottom": (probe name, height)}, heights of the
    material points the probes read; ``inversion``: the Laplace inversion."""

    name = "consolidation_error"

    def __init__(self, column, probes, inversion, title):
        self.column, self.probes, self.inversion, self.title = column, probes, inversion, title
        self.exact_curves = None

    def results(self, history):
        """Relative L2 and max errors of u_top and p_bottom over the run (t > 0), keeping
        the exact curves for the figure."""
        times = np.asarray(history.column("time"))
        later = times > 0.0
        self.exact_curves = (times[later], {})
        errors = {}
        for key, solution in (("u_top", self.column.u), ("p_bottom", self.column.p)):
            name, height = self.probes[key]
            reference = solution(height, times[later], method=self.inversion)
            self.exact_curves[1][name] = reference
            difference = np.asarray(history.column(name))[later] - reference
            errors[key] = {"probe": name, "height": height,
                           "abs_l2": float(np.linalg.norm(difference) / np.sqrt(difference.size)),
                           "abs_max": float(np.abs(difference).max())}
            if np.abs(reference).max() > 0.0:  # an uncoupled column has p = 0: no relative error
                errors[key]["rel_l2"] = float(np.linalg.norm(difference) / np.linalg.norm(reference))
                errors[key]["rel_max"] = float(np.abs(difference).max() / np.abs(reference).max())
        return {"error": errors}

    def describe(self, results):
        lines = []
        for key, e in results["error"].items():
            if "rel_l2" in e:
                lines.append(f"error of {key} against the exact solution: relative L2 "
                             f"{e['rel_l2']:.3e}, relative max {e['rel_max']:.3e}")
            else:
                lines.append(f"error of {key} against the exact solution (which is 0): RMS "
                             f"{e['abs_l2']:.3e}, max {e['abs_max']:.3e}")
        return lines

    def plot(self, outdir, history):
        if self.exact_curves is None:       # a run that did not finish has no errors
            return
        exact_times, exact = self.exact_curves
        plots.plot_against_exact(os.path.join(outdir, FIGURE),
                                 history.column("time"),
                                 {name: history.column(name) for name in exact},
                                 exact_times, exact, self.title)
