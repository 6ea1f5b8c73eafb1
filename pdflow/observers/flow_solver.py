"""The flow KSP's iterations: a history column (the iterations of the step before the row)
and the solver's statistics in summary.json (``flow_solver``)."""

from petsc4py import PETSc

from pdflow.flow.solver_options import PREFIX
from pdflow.observers.base import Observer


class FlowSolver(Observer):
    name = "flow_solver"
    reserved = ("flow_iterations",)

    def __init__(self, solver):
        self.solver = solver

    @property
    def columns(self):
        return ["flow_iterations"]

    def sample(self, snapshot):
        return [self.solver.iterations]

    def entries(self):
        return {"flow_solver": solver_statistics(self.solver)}


def solver_statistics(step):
    """A ThetaStep's solver and its iteration counts so far, for a run's summary
    (collective-free: every rank holds the same counts)."""
    pc = step.ksp.getPC()
    sub = None
    if step.pc_name() == "bjacobi":
        # as the blocks read it from the options database (petsc4py 3.18 has no
        # PCBJacobiGetSubKSP)
        options = PETSc.Options(f"{PREFIX}sub_")
        sub = options.getString("pc_type", "ilu")
        if sub in ("icc", "ilu"):
            sub += f"({options.getInt('pc_factor_levels', 0)})"
        if step.block_ic is not None:
            sub += f", compiled, {step.block_ic.shifts} shifted"
    elif step.vcycle is not None:
        sub = (f"{len(step.multigrid.levels)} levels ({step.vcycle.levels()} fused), "
               + " > ".join(step.multigrid.sizes()))
    elif pc.getType() == "mg" and step.multigrid is not None:
        sub = f"{pc.getMGLevels()} levels, " + " > ".join(step.multigrid.sizes())
    coupling = step.matrices.coupling
    return {"ksp_type": step.ksp.getType(),
            "pc_type": step.pc_name(), "sub_pc": sub,
            "operator": "assembled" if step.stencil is None else "stencil",
            "coupling": "assembled" if coupling is None else
                        ("compiled" if coupling.library is not None else "numpy"),
            "rtol": step.ksp.getTolerances()[0], "solves": step.solves,
            "iterations_total": step.total_iterations,
            "iterations_mean": step.total_iterations / max(step.solves, 1),
            "iterations_max": step.max_iterations, **step.lag.statistics(),
            **({} if step.complementarity is None else step.complementarity.statistics())}
