"""The theta step for flow whose coefficients never change (no fracture): built once, then
only what a step needs is kept."""

from pdflow.flow.operator import StencilOperator
from pdflow.flow.theta import ThetaStep


class FrozenThetaStep(ThetaStep):
    """The theta step for coefficients that never change (flow without fracture): the
    system is built once and then only what a step needs is kept. S goes once A is built
    (the right-hand side needs A and H only); with the compiled stencil H is kept as its
    stencil weights, and under multigrid A too (its coarse operators are built and the
    smoother needs only a diagonal), so the solver holds no AIJ matrix of the finest grid.
    A rebuild is then impossible, and refused."""

    def __init__(self, matrices, dt, theta=0.5, dirichlet_rows=(), dirichlet_values=0.0,
                 floor=None, cavitation_solve="split"):
        self._prepare(matrices, dt, theta, dirichlet_rows, dirichlet_values, floor,
                      cavitation_solve)
        self._assemble_system()
        self.ledger.read(matrices.S, matrices.H)
        self.matrices.release_storage()      # before the read-outs: at most two AIJ matrices
        self._read_stencil()
        if self.stencil is not None:
            self.h_stencil = StencilOperator(matrices.da_p, share=self.stencil,
                                             regular_runs=self.stencil.regular_runs)
            self.h_stencil.read(matrices.H)
            self.matrices.release_mobility()
        self.ksp = self._create_ksp()
        if self.multigrid is not None and self.stencil is not None \
                and self.complementarity is None:          # (which solves with A)
            shell = self.stencil.as_matrix()
            self.ksp.setOperators(shell, shell)
            self.A.destroy()
            self.A = None

    def _build_system(self):
        raise RuntimeError("the flow system must be rebuilt, but its coefficients were "
                           "frozen (FrozenThetaStep): S and H are gone")

    def mobility_product(self, p, out):
        (self.matrices.H if self.h_stencil is None else self.h_stencil).mult(p, out)
