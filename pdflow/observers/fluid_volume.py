"""The fluid volume balance of a saturated run: what was injected, stored by compression,
taken by the skeleton's volume change, and drained through the prescribed sides, as the
discrete flow rows account them (``flow.volume.VolumeLedger``); the crack's opening volume
``volume_crack``, measured from the displacement, is the crack_opening observer's column,
set against them in the results.

The balance's residual, injected (+ cavitated) - stored - skeleton - out, is that of the
flow rows the KSP solved: it checks the discretisation, to the solver's tolerance. What it leaves out is
said in ``results.fluid_volume.model``: under the paper's Eq. 2.2.3 the fracture elements
drop the volumetric term, so the opening of a fully fractured element is in no term, and
the crack may open without being filled (its volume is then not part of ``skeleton``, and
``crack_to_injected`` shows the gap); under ``conserved`` (the content form) ``skeleton`` is
1^T Q^T u and ``stored`` 1^T S p at every step, the crack's opening and the fluid's
compression.
"""

import numpy as np

from pdflow import parallel
from pdflow.flow.volume import TERMS
from pdflow.observers.base import Observer

#: what each model's balance holds, for the summary
MODELS = {
    "paper": "fracture elements (chi_f = 1) drop the volumetric term (Eq. 2.2.3) while the "
             "momentum row keeps alpha_f = 1: the crack's opening there enters no term of the "
             "balance, which holds without it",
    "conserved": "the flow row is the rate of each node's fluid content S p + Q^T u with "
                 "the momentum row's alpha, a change of domain paying the content it "
                 "changes: volume_skeleton is the crack's opening (and the rock's volume "
                 "change where alpha > 0), volume_stored the fluid's compression",
    "unfractured": "no fracture: the skeleton term is the whole volume change of the solid",
}


class FluidVolume(Observer):
    """``ledger``: the theta step's VolumeLedger; ``model``: a key of MODELS;
    ``cavitation``: the flow has a cavitation floor (a volume_cavitated column)."""

    name = "fluid_volume"
    reserved = tuple(f"volume_{term}" for term in TERMS) + ("volume_residual",)

    def __init__(self, comm, ledger, model, cavitation=False):
        self.comm, self.ledger, self.model = comm, ledger, model
        self.cavitation = cavitation

    @property
    def columns(self):
        terms = TERMS if self.cavitation else TERMS[:4]
        return [f"volume_{term}" for term in terms] + ["volume_residual"]

    def sample(self, snapshot):
        injected, stored, skeleton, out, cavitated = parallel.total(self.comm,
                                                                    self.ledger.local)
        residual = injected + cavitated - stored - skeleton - out
        return [injected, stored, skeleton, out] + \
            ([cavitated] if self.cavitation else []) + [residual]

    def results(self, history):
        names = self.columns + (["volume_crack"] if "volume_crack" in history.columns else [])
        final = {name: history.column(name)[-1] for name in names}
        result = {"final": final, "model": self.model, "balance": MODELS[self.model],
                  "residual_over_injected": None, "crack_to_injected": None}
        injected = final["volume_injected"]
        if injected:
            result["residual_over_injected"] = final["volume_residual"] / injected
            if "volume_crack" in final:
                result["crack_to_injected"] = final["volume_crack"] / injected
        return {"fluid_volume": result}

    def describe(self, results):
        r = results["fluid_volume"]
        f = r["final"]
        line = (f"fluid volume [m^2]: injected {f['volume_injected']:.4g}, stored "
                f"{f['volume_stored']:.4g}, skeleton {f['volume_skeleton']:.4g}, out "
                f"{f['volume_out']:.4g}, residual {f['volume_residual']:.3g}")
        if r["crack_to_injected"] is not None:
            line += f"; crack {f['volume_crack']:.4g} = {r['crack_to_injected']:.3g} x injected"
        return [line]

    def state(self):
        """Every rank's partial sums: a restart on as many ranks continues each (bit for
        bit), one on another number of ranks starts from their totals on rank 0."""
        return [[float(v) for v in local]
                for local in parallel.gathered(self.comm, self.ledger.local)]

    def restore(self, state):
        sums = np.array(state)
        if len(sums) == self.comm.size:
            self.ledger.local[:] = sums[self.comm.rank]
        else:
            self.ledger.local[:] = sums.sum(axis=0) if parallel.on_root(self.comm) else 0.0
