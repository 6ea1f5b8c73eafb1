"""The flow multigrid's V-cycle with its stencil levels fused: a petsc4py Python PC.

PCMG runs a level of the V-cycle as PETSc objects: a Richardson/Jacobi smoother before and
after, a residual, a restriction and an interpolation through AIJ matrices, about ten passes
over the level's vectors and two over its operator. On the levels whose operator pdflow
holds as a 9-point stencil (the finest, and the coarse levels large enough to have one,
multigrid.py) this PC does the same arithmetic in four compiled loops (mg_kernel.c): the
pre-smoothing from zero fused with the residual, the restriction and the interpolation as
tensor products of the 1D rules of multigrid.py, the post-smoothing. Below the stencil
levels, an inner PCMG on the rest of FlowMultigrid's hierarchy (the coarse operators it
keeps, the same options) does the coarse correction. The preconditioner is PCMG's V(1,1)
cycle with damped Jacobi, to rounding (tests/test_vcycle.py). With ``mg_fused_single`` the
fused levels keep their weights and vectors in float and run the loops' single-precision
forms: half the bytes a pass, a preconditioner within float's rounding of the same cycle;
CG, its products and its vectors stay double.

Each vector of a level lives on the level stencil's ghosted patch (owned nodes and one
ring); a halo exchange of the ring alone (operator.RingExchange) fills it before a loop
reads it: b, the residual, the coarse correction and the corrected x, four a level and a
cycle.
"""

import numpy as np
from petsc4py import PETSc

from pdflow.native import address as _address

from . import python_pc
from .operator import LIBRARY, RingExchange, ghosted_layout
from .solver_options import DEFAULTS, PREFIX, option

# The level options under which the fused cycle is PCMG's (solver_options.DEFAULTS); any
# other smoother or cycle is left to PCMG.
FUSABLE = {"mg_levels_ksp_type": "richardson", "mg_levels_pc_type": "jacobi",
           "mg_levels_ksp_max_it": "1", "pc_mg_type": "multiplicative",
           "pc_mg_cycle_type": "v", "pc_mg_multiplicative_cycles": "1",
           "pc_mg_smoothup": "1", "pc_mg_smoothdown": "1"}


def fusable(multigrid, fine):
    """Whether the fused cycle can run: compiled, ``mg_fused`` on, the finest level's stencil
    ``fine`` at hand, three levels at least (one fused, two for the inner PCMG), and the
    options asking for the cycle it computes."""
    if LIBRARY is None or fine is None or len(multigrid.levels) < 3 \
            or not option("mg_fused", DEFAULTS["mg_fused"]):
        return False
    database = PETSc.Options(PREFIX)
    return all(not database.hasName(key) or database.getString(key).lower() == value
               for key, value in FUSABLE.items())


def damping():
    """The Richardson scale of the level smoothers (omega of x += omega D^-1 r)."""
    return float(option("mg_levels_ksp_richardson_scale", "1.0"))


class _Patch:
    """A level's vectors on its ghosted patch (flat numpy arrays) and the exchange that
    fills their ring (operator.RingExchange)."""

    def __init__(self, ring, names, dtype=float):
        self.ring = ring
        self.nyo, self.nxo = ring.shape[0] - 2, ring.shape[1] - 2
        self.s = self.nxo + 2
        self.arrays = {name: np.zeros(ring.shape, dtype=dtype).ravel() for name in names}
        # taken once: the arrays are only written in place
        self._addresses = {name: _address(a) for name, a in self.arrays.items()}
        self._interiors = {name: (_address(a, self.s + 1), self.s)
                           for name, a in self.arrays.items()}

    def exchange(self, name):
        """Fill the ring of vector ``name`` from the neighbours' owned nodes."""
        self.ring.fill(self.arrays[name])

    def load(self, name, vec):
        """Vector ``name`` = the global Vec ``vec``, ring included."""
        self.ring.load(vec.getArray(readonly=True), self.arrays[name])

    def interior(self, name):
        """(address of the first owned node of ``name``, row length)."""
        return self._interiors[name]

    def address(self, name):
        return self._addresses[name]


def single():
    """Whether the fused levels run in single precision (``mg_fused_single``)."""
    return bool(option("mg_fused_single", DEFAULTS["mg_fused_single"]))


def restriction_rule(rule, fine_start, coarse_range):
    """Per owned coarse node along one axis: its fine node on the fine patch (origin
    fine_start - 1) and the weights of that node's two neighbours in P^T."""
    left, right, weight = rule
    points = np.flatnonzero(left == right)              # the fine nodes of the coarse ones
    c = np.arange(*coarse_range)
    f = points[c]

    def weight_on(g, c):
        inside = (g >= 0) & (g < left.size)
        g = np.clip(g, 0, left.size - 1)
        value = (1.0 - weight[g]) * (left[g] == c) + weight[g] * (right[g] == c)
        return np.where(inside, value, 0.0)

    return (f - (fine_start - 1)).astype(np.intp), weight_on(f - 1, c), weight_on(f + 1, c)


def interpolation_rule(rule, fine_range, coarse_start):
    """Per owned fine node along one axis: its left and right coarse nodes on the coarse
    patch (origin coarse_start - 1) and the right one's weight."""
    left, right, weight = (a[fine_range[0]:fine_range[1]] for a in rule)
    origin = coarse_start - 1
    return ((left - origin).astype(np.intp), (right - origin).astype(np.intp),
            np.ascontiguousarray(weight, dtype=float))


class _Transfer:
    """The arrays of mg_restrict and mg_interpolate between a fine level and its coarse one."""

    def __init__(self, rules, fine, coarse, dtype=float):
        (xs, xe), (ys, ye) = fine.getRanges()
        (cxs, cxe), (cys, cye) = coarse.getRanges()
        self.nxc, self.nyc = cxe - cxs, cye - cys
        rx, ry = (_weights_as(restriction_rule(r, start, span), dtype) for r, start, span in
                  zip(rules, (xs, ys), ((cxs, cxe), (cys, cye))))
        ix, iy = (_weights_as(interpolation_rule(r, span, start), dtype) for r, span, start
                  in zip(rules, ((xs, xe), (ys, ye)), (cxs, cys)))
        self.keep = rx + ry + ix + iy                     # the arrays the pointers point into
        self.restrict_args = [_address(a) for a in rx + ry]
        self.interpolate_args = [_address(a) for a in ix + iy]


def _weights_as(arrays, dtype):
    """A rule's arrays with its weights (the float arrays) in ``dtype``."""
    return tuple(np.ascontiguousarray(a, dtype=dtype) if a.dtype.kind == "f" else a
                 for a in arrays)


class _SingleWeights:
    """A stencil's weights in float for the single-precision loops, copied again whenever
    the operator changed (``refresh``, at the PC's set-up)."""

    def __init__(self, stencil):
        self.stencil = stencil
        self.diag = np.zeros(stencil.diag.shape, dtype=np.float32)
        self.forward = np.zeros(stencil.forward.shape, dtype=np.float32)
        self.common = np.zeros(stencil.common.shape, dtype=np.float32)
        self._args = None

    def refresh(self, rows):
        """Copy the weights of ghosted rows ``rows`` (a slice)."""
        owned = slice(max(rows.start - 1, 0), max(rows.stop - 1, 0))
        for mine, its in ((self.diag[owned], self.stencil.diag[owned]),
                          (self.forward[:, rows], self.stencil.forward[:, rows]),
                          (self.common, self.stencil.common)):
            np.copyto(mine, its, casting="same_kind")

    def weight_args(self):
        """The loops' leading arguments, as StencilOperator.weight_args gives them."""
        if self._args is None:
            nxo, nyo, *_, runs, k = self.stencil.weight_args()
            self._args = (nxo, nyo, self.diag.ctypes.data,
                          *(plane.ctypes.data for plane in self.forward),
                          self.common.ctypes.data, runs, k)
        return self._args


def install(pc, multigrid, fine):
    """Make ``pc`` the fused cycle (python_pc.install); returns its context, which the caller
    releases."""
    cycle = FusedVCycle(multigrid, fine)
    python_pc.install(pc, cycle, PREFIX + "fused_")
    return cycle


class FusedVCycle:
    """The Python-PC context: ``apply`` runs one V-cycle. ``multigrid`` is the FlowMultigrid
    (its hierarchy, rules, stencils and coarse operators), ``fine`` the finest level's
    StencilOperator; the fused levels are the finest and the coarse levels below it that
    have a stencil; ``inner`` is the PCMG on the levels below those."""

    def __init__(self, multigrid, fine, omega=None, in_single=None):
        self.omega = damping() if omega is None else float(omega)
        self.in_single = single() if in_single is None else bool(in_single)
        dtype = np.float32 if self.in_single else float
        levels = multigrid.levels                        # coarsest first
        finest = len(levels) - 1
        stencils = {finest: fine, **{l: s for l, s in enumerate(multigrid.stencils)
                                     if s is not None}}
        fused = [finest]
        # the inner PCMG keeps two levels at least (PCMG of one smooths where it should solve)
        while fused[-1] - 1 in stencils and fused[-1] - 1 > 1:
            fused.append(fused[-1] - 1)
        self.stencils = [stencils[l] for l in fused]
        self.weights = [_SingleWeights(s) if self.in_single else s for s in self.stencils]
        self.patches = [_Patch(s.ring, ("b", "x", "r", "w"), dtype) for s in self.stencils]
        self.transfers = [_Transfer(multigrid.rules[l - 1], levels[l], levels[l - 1], dtype)
                          for l in fused]
        suffix = "_single" if self.in_single else ""
        self.down, self.post, self.restrict, self.interpolate = (
            getattr(LIBRARY, name + suffix)
            for name in ("mg_down", "mg_post", "mg_restrict", "mg_interpolate"))
        self.post_out = LIBRARY.mg_post_single_out if self.in_single else LIBRARY.mg_post
        self.top = fused[-1] - 1                         # the inner PCMG's finest level
        layout = ghosted_layout(levels[self.top])
        self.inner_ring = RingExchange(layout)
        layout.destroy()
        self.inner_patch = _Patch(self.inner_ring, ("x",), dtype)
        self.inner_b = levels[self.top].createGlobalVec()
        # the last fused level's restriction, before it goes into the inner PCMG's vector
        self.inner_b_fused = np.zeros(self.inner_b.getLocalSize(), dtype=dtype)
        self.inner_x = self.inner_b.duplicate()
        self.inner = PETSc.PC().create(comm=levels[0].getComm())
        self.inner.setOptionsPrefix(PREFIX)
        multigrid.configure(self.inner, top=self.top + 1)
        # the levels read their options (mg_levels_*, mg_coarse_*); the PC itself does not,
        # so that PREFIX's pc_type cannot replace it (its cycle is FUSABLE's by construction)
        self.inner.getMGCoarseSolve().setFromOptions()
        for level in range(1, self.top + 1):
            self.inner.getMGSmoother(level).setFromOptions()
        self.multigrid = multigrid
        self._w_common = [0.0] * len(self.stencils)
        self._set_up_omega = None

    def levels(self):
        """How many levels are fused (the rest are the inner PCMG's)."""
        return len(self.stencils)

    # ---- petsc4py's Python-PC interface --------------------------------------------------

    def setUp(self, pc):
        """After the operator changed: the smoothers' omega / diag where the weights changed
        (everywhere after a read of the operator or a change of omega), the inner PCMG."""
        everywhere, self._set_up_omega = self.omega != self._set_up_omega, self.omega
        for level, (stencil, patch) in enumerate(zip(self.stencils, self.patches)):
            changed = stencil.take_changed_rows()
            rows = slice(0, patch.nyo + 2) if changed is None or everywhere else \
                slice(*changed)
            if self.in_single:
                self.weights[level].refresh(rows)
            owned = slice(max(rows.start - 1, 0), min(max(rows.stop - 1, 0), patch.nyo))
            w = patch.arrays["w"].reshape(patch.nyo + 2, patch.s)
            w[owned.start + 1:owned.stop + 1, 1:-1] = self.omega * (1.0 / stencil.diag[owned])
            patch.exchange("w")
            # the regular nodes' w, by the same operations as theirs (the same bits)
            self._w_common[level] = float((self.omega * (1.0 / stencil.common[:1]))[0])
        self.inner.setUp()

    def apply(self, pc, b, y):
        """y = one V-cycle applied to b (collective)."""
        patch = self.patches[0]
        patch.load("b", b)
        with y as out:
            self._cycle(0, _address(out), patch.nxo, self.post_out)

    # ---- the cycle ---------------------------------------------------------------------

    def _cycle(self, level, out, out_stride, post):
        """The V-cycle from ``level`` (0: the finest) down, its b in the patch: x left at
        ``out`` (row length ``out_stride``) by the loop ``post``."""
        patch, transfer = self.patches[level], self.transfers[level]
        weights, w_common = self.weights[level].weight_args(), self._w_common[level]
        self.down(*weights, w_common, patch.address("w"), patch.address("b"),
                  patch.address("x"), patch.address("r"))
        patch.exchange("r")
        coarse = self._coarse_correction(level, transfer, patch)
        self.interpolate(patch.nxo, patch.nyo, *transfer.interpolate_args, *coarse,
                         *patch.interior("x"))
        patch.exchange("x")
        post(*weights, w_common, patch.address("w"), patch.address("b"), patch.address("x"),
             out, out_stride)

    def _coarse_correction(self, level, transfer, patch):
        """Restrict the level's residual, cycle on the coarse level (fused or the inner
        PCMG): (address, row length) of the coarse correction's patch, its ring filled."""
        if level + 1 < len(self.patches):
            coarse = self.patches[level + 1]
            self.restrict(transfer.nxc, transfer.nyc, *transfer.restrict_args,
                          patch.address("r"), patch.s, *coarse.interior("b"))
            coarse.exchange("b")
            self._cycle(level + 1, *coarse.interior("r"), self.post)
            coarse.exchange("r")
            return coarse.address("r"), coarse.s
        with self.inner_b as values:
            into = values if not self.in_single else self.inner_b_fused
            self.restrict(transfer.nxc, transfer.nyc, *transfer.restrict_args,
                          patch.address("r"), patch.s, _address(into), transfer.nxc)
            if self.in_single:
                values[:] = into
        self.inner.apply(self.inner_b, self.inner_x)
        self.inner_patch.load("x", self.inner_x)
        return self.inner_patch.address("x"), self.inner_patch.s

    def release(self):
        """Destroy the PETSc objects (not named destroy: petsc4py would call that with the
        PC as it destroys it)."""
        python_pc.release(self)
        self.inner.destroy()
        self.inner_ring.destroy()
        for obj in (self.inner_b, self.inner_x):
            obj.destroy()
