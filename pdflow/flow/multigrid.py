"""Geometric multigrid for the flow system on the flow DMDA, for grids of any size.

PETSc's DMDA coarsening needs (n - 1) divisible by 2 on every level; pdflow's grids (cell
centres of a width / dx grid) rarely are. Here a coarse level keeps every other node of the
finer one, and the last node too when n - 1 is odd (its last coarse cell is then one fine
cell wide), so every fine node lies on a coarse node or between two: interpolation is
bilinear, weighted by position, the tensor product of the 1D rule. Coarse operators are the
Galerkin products P^T A P of the assembled matrix, computed here (``FlowMultigrid.update``),
so the boundary conditions, the mirror elements and the fractured elements' coefficients
reach every level without a rediscretisation.

Each coarse level is a DMDA whose ownership follows the fine one (a rank owns the coarse
nodes lying on its fine nodes), so interpolation couples a rank only to the first coarse
node of its neighbour, which is in the coarse DMDA's ghost layer.

Why multigrid here: the block-Jacobi/ICC preconditioner cuts the flow coupling at rank
boundaries, and its CG iteration count grows with the number of ranks. With damped
point-Jacobi smoothing every level's operation is independent of the partition, and so is
the iteration count.
"""

import numpy as np
from petsc4py import PETSc

from .assembly import global_indices
from .operator import LIBRARY, ElementBlocks, StencilOperator

# An axis stops coarsening when it would have fewer nodes than MIN_NODES, or a rank would
# own fewer than MIN_OWNED of them (a DMDA needs at least one a rank).
MIN_NODES = 8
MIN_OWNED = 2
# The hierarchy of a solver stops at the first level of at most this many nodes, which is
# then factored: below it a level costs halo exchanges (latency) and saves no iteration
# (docs/performance.md, "The coarsest level").
COARSE_MAX_NODES = 2000


def coarse_points(n):
    """Fine indices of the coarse nodes of a 1D grid of n nodes: 0, 2, 4, ... and n - 1."""
    points = np.arange(0, n, 2)
    if (n - 1) % 2:
        points = np.append(points, n - 1)
    return points


def coarse_ranges(ranges, points):
    """Per-rank coarse node counts along one axis, from the fine ownership counts."""
    ends = np.cumsum(ranges)
    starts = ends - np.asarray(ranges)
    return [int(np.count_nonzero((points >= s) & (points < e))) for s, e in zip(starts, ends)]


def interpolation_1d(positions, points):
    """(left coarse index, right coarse index, right weight) of each fine node at
    ``positions``, for coarse nodes at the fine indices ``points``: linear interpolation in
    position, so that a last coarse cell one fine cell wide is weighted right on every
    level below it."""
    coarse_of = np.full(positions.size, -1)
    coarse_of[points] = np.arange(points.size)
    left = np.maximum.accumulate(coarse_of)      # the coarse node at or before each node
    on = coarse_of >= 0
    right = np.where(on, left, left + 1)
    x_left, x_right = positions[points[left]], positions[points[np.minimum(right, points.size - 1)]]
    weight = np.where(on, 0.0, (positions - x_left) / np.where(on, 1.0, x_right - x_left))
    return left, right, weight


def coarse_axes(da):
    """(fine indices of the coarse nodes along x and y, per-rank coarse node counts along
    each), or None if neither axis can be coarsened. An axis is coarsened if it keeps at
    least MIN_NODES nodes and every rank at least MIN_OWNED of them; otherwise it keeps all
    its nodes (semi-coarsening: a thin column coarsens along its length only)."""
    axes, ranges, coarsened = [], [], False
    for n, owned in zip(da.getSizes(), da.getOwnershipRanges()):
        points = coarse_points(n)
        counts = coarse_ranges(owned, points)
        if points.size >= MIN_NODES and min(counts) >= MIN_OWNED:
            coarsened = True
        else:
            points, counts = np.arange(n), [int(c) for c in owned]
        axes.append(points)
        ranges.append(counts)
    return (axes, ranges) if coarsened else None


def coarsen(da):
    """(coarse DMDA of ``da`` with ownership following it, its coarse axes), or None."""
    found = coarse_axes(da)
    if found is None:
        return None
    axes, ranges = found
    coarse = PETSc.DMDA().create(dim=2, sizes=(axes[0].size, axes[1].size), dof=1,
                                 stencil_width=1, stencil_type="box",
                                 ownership_ranges=ranges, comm=da.getComm())
    return coarse, axes


def interpolation(fine, coarse, rules):
    """The bilinear interpolation matrix from ``coarse`` to ``fine`` of the 1D ``rules``
    along x and y (``interpolation_1d`` of the fine nodes); rows: fine nodes, columns:
    coarse nodes, PETSc orderings."""
    (xs, xe), (ys, ye) = fine.getRanges()
    nx, ny = fine.getSizes()
    lx, rx, wx = (a[xs:xe] for a in rules[0])
    ly, ry, wy = (a[ys:ye] for a in rules[1])
    # [j, i] arrays of the owned fine nodes: four (column pair, weight) terms each
    terms = []
    for cx, fx in ((lx, 1.0 - wx), (rx, wx)):
        for cy, fy in ((ly, 1.0 - wy), (ry, wy)):
            ci, cj = np.meshgrid(cx, cy)
            terms.append((global_indices(coarse, ci, cj), np.outer(fy, fx)))
    columns = np.stack([t[0].ravel() for t in terms], axis=1)
    weights = np.stack([t[1].ravel() for t in terms], axis=1)
    # A fine node on a coarse node (weight 0 to the right or above) has fewer than four
    # terms; without the zero weights the columns of a row are distinct. CSR wants them
    # sorted.
    order = np.argsort(np.where(weights != 0.0, columns, np.iinfo(columns.dtype).max), axis=1)
    columns = np.take_along_axis(columns, order, axis=1)
    weights = np.take_along_axis(weights, order, axis=1)
    keep = weights != 0.0
    indptr = np.concatenate([[0], np.cumsum(keep.sum(axis=1))]).astype(PETSc.IntType)
    (cxs, cxe), (cys, cye) = coarse.getRanges()
    mat = PETSc.Mat().createAIJ(
        size=(((xe - xs) * (ye - ys), nx * ny),
              ((cxe - cxs) * (cye - cys), int(np.prod(coarse.getSizes())))),
        csr=(indptr, columns[keep].astype(PETSc.IntType), weights[keep]),
        comm=fine.getComm())
    return mat


def hierarchy(da, coarse_max_nodes=0):
    """(DMDAs from coarsest to finest, interpolations P_l from level l - 1 to l, node
    positions along x and y of each level in fine-grid cells, and the 1D rules of each P_l
    along x and y (``interpolation_1d`` of its finer level's nodes), coarsest first). The
    coarsening stops at the first level below the finest with at most ``coarse_max_nodes``
    nodes (0: where the axes can be coarsened no more)."""
    levels, operators, rules = [da], [], []
    positions = [[np.arange(n, dtype=float) for n in da.getSizes()]]
    while len(levels) == 1 or np.prod(levels[-1].getSizes()) > coarse_max_nodes:
        step = coarsen(levels[-1])
        if step is None:
            break
        coarse, axes = step
        rules.append([interpolation_1d(x, points) for x, points in zip(positions[-1], axes)])
        operators.append(interpolation(levels[-1], coarse, rules[-1]))
        positions.append([x[points] for x, points in zip(positions[-1], axes)])
        levels.append(coarse)
    return levels[::-1], operators[::-1], positions[::-1], rules[::-1]


# the corners of a cell, counter-clockwise from the lower left (as the flow's elements)
CELL_CORNERS = np.array([[0, 0], [1, 0], [1, 1], [0, 1]])


def _cell_weights(rule, nodes, n_coarse):
    """(the coarse cell of each block along one axis, (m, 4, 2) weights of the block's
    nodes on the cell's two ends). Every node of a block lies in one coarse cell (the
    elements of a level join neighbours, the coarse nodes are every other node)."""
    left, right, weight = rule
    cell = np.minimum(left[nodes.min(axis=1)], n_coarse - 2)[:, None]
    low = np.where(left[nodes] == cell, 1.0 - weight[nodes], 0.0)
    high = np.where(left[nodes] == cell + 1, 1.0,
                    np.where(right[nodes] == cell + 1, weight[nodes], 0.0))
    return cell[:, 0], np.stack([low, high], axis=-1)


def project(blocks, rules, coarse_sizes):
    """P^T B P of a change given as ElementBlocks on a finer level: ElementBlocks of the
    coarse cells, one a cell (the Galerkin product of an element sum is the sum of its
    elements' products, each on the coarse cell holding the element)."""
    (cx, wx), (cy, wy) = (_cell_weights(rule, nodes, n) for rule, nodes, n in
                          zip(rules, (blocks.i, blocks.j), coarse_sizes))
    # W[m, a, c]: node a's weight on cell corner c
    W = wx[:, :, CELL_CORNERS[:, 0]] * wy[:, :, CELL_CORNERS[:, 1]]
    values = np.matmul(W.transpose(0, 2, 1), np.matmul(blocks.values, W))
    # one block a cell: the blocks sorted by cell (stably: every rank sums alike), summed
    keys = cx + coarse_sizes[0] * cy
    order = np.argsort(keys, kind="stable")
    keys = keys[order]
    starts = np.flatnonzero(np.concatenate([[True], keys[1:] != keys[:-1]]))
    summed = np.add.reduceat(values[order], starts, axis=0) if keys.size else values
    cells = keys[starts]
    ci, cj = cells % coarse_sizes[0], cells // coarse_sizes[0]
    return ElementBlocks(ci[:, None] + CELL_CORNERS[:, 0], cj[:, None] + CELL_CORNERS[:, 1],
                         summed)


def add_blocks(mat, da, blocks):
    """ADD a change given as ElementBlocks of every rank into an assembled matrix on da's
    nodes: each block by the rank that owns its first node (the cell's lower-left)."""
    (xs, xe), (ys, ye) = da.getRanges()
    mine = (blocks.i[:, 0] >= xs) & (blocks.i[:, 0] < xe) & \
        (blocks.j[:, 0] >= ys) & (blocks.j[:, 0] < ye)
    blocks = ElementBlocks(blocks.i[mine], blocks.j[mine], blocks.values[mine])
    ao = da.getAO()
    nx = da.getSizes()[0]
    nodes = ao.app2petsc((blocks.i + nx * blocks.j).astype(PETSc.IntType).ravel())
    nodes = nodes.reshape(blocks.i.shape)
    if len(nodes):       # (petsc4py divides by the number of rows)
        mat.setValuesRCV(nodes, nodes, blocks.values.reshape(len(nodes), 16),
                         addv=PETSc.InsertMode.ADD_VALUES)
    mat.assemble()


# A coarse level's stencil shell costs a Python call and a halo exchange a product, a fixed
# price that only a level with many nodes a rank earns back against the AIJ product; the
# bound comes from benchmarks (docs/performance.md).
STENCIL_MIN_NODES = 10000


class FlowMultigrid:
    """PCMG on the flow DMDA's hierarchy, with Galerkin coarse operators P^T A P computed
    here rather than by PCMG: the solver's operator on the finest level may be a shell (the
    stencil product, pdflow/flow/operator.py), which PCMG's own Galerkin option would have to
    multiply; the products are of the assembled matrix A, which ``update`` takes again after
    every rebuild (a fractured scene's coefficients change)."""

    def __init__(self, da, stencil_min_nodes=STENCIL_MIN_NODES, coarse_max_nodes=0,
                 regular_runs=True):
        self.levels, self.interpolations, _, self.rules = hierarchy(da, coarse_max_nodes)
        self.coarse_operators = [None] * (len(self.levels) - 1)
        # The coarse levels above the coarsest smooth with the stencil of their operator
        # (P^T A P of 9-point A and bilinear P is 9-point again), if compiled and with at
        # least stencil_min_nodes nodes a rank to pay for the shell's Python call; the
        # coarsest is factored and needs only the AIJ matrix.
        self.stencils = [StencilOperator(level, regular_runs=regular_runs)
                         if LIBRARY is not None and l > 0
                         and self._large(level, stencil_min_nodes)
                         else None for l, level in enumerate(self.levels[:-1])]
        self.pc, self.pc_levels = None, len(self.levels)

    @staticmethod
    def _large(da, min_nodes):
        """Whether a level has min_nodes nodes a rank on average (the same answer on every
        rank: the levels' operators must be of one kind everywhere)."""
        return np.prod(da.getSizes()) >= min_nodes * da.getComm().getSize()

    def configure(self, pc, top=None):
        """Make ``pc`` this multigrid (before its setFromOptions, which reads the levels'
        smoother options: pdflow's defaults are in flow/solver_options.py), or its ``top``
        coarsest levels only (the inner cycle of vcycle.FusedVCycle, whose finest operator
        is then that of level top - 1)."""
        self.pc_levels = len(self.levels) if top is None else top
        pc.setType("mg")
        pc.setMGLevels(self.pc_levels)
        for level, P in enumerate(self.interpolations[:self.pc_levels - 1], start=1):
            pc.setMGInterpolation(level, P)
        self.pc = pc
        for level in range(min(self.pc_levels, len(self.coarse_operators))):
            if self.coarse_operators[level] is not None:      # configured after an update
                self._set_level_operators(level)

    def update(self, A):
        """Coarse operators P_l^T A_l P_l from the finest assembled A down (reusing their
        storage after the first call) and their stencils, set on each coarse level's
        smoother once ``configure`` has given the PC."""
        fine = A
        for level in range(len(self.levels) - 2, -1, -1):
            P = self.interpolations[level]
            self.coarse_operators[level] = fine.PtAP(P, result=self.coarse_operators[level])
            fine = self.coarse_operators[level]
            stencil = self.stencils[level]
            if stencil is not None:
                stencil.read(fine)
            self._set_level_operators(level)

    def forget_operators(self):
        """Drop the coarse operators, so that the next ``update`` forms them for a finest
        matrix of another nonzero pattern."""
        for level, operator in enumerate(self.coarse_operators):
            if operator is not None:
                operator.destroy()
            self.coarse_operators[level] = None

    def _set_level_operators(self, level):
        """Give the PC's smoother of ``level`` its operator (the stencil shell where there is
        one) and matrix, and the PC itself if that is its finest level."""
        if self.pc is None or level >= self.pc_levels:
            return
        fine, stencil = self.coarse_operators[level], self.stencils[level]
        operator = fine if stencil is None else stencil.as_matrix()
        self.pc.getMGSmoother(level).setOperators(operator, fine)
        if level == self.pc_levels - 1:
            self.pc.setOperators(operator, fine)

    def add(self, blocks):
        """Add a change of the finest assembled A, given as ElementBlocks of every rank, to
        every coarse operator and its stencil: P^T dA P level by level, where the change
        lies (the same operators as ``update`` to rounding). Every rank projects them all,
        so that each finds the changes of its nodes and ghosts without communication."""
        for level in range(len(self.levels) - 2, -1, -1):
            blocks = project(blocks, self.rules[level], self.levels[level].getSizes())
            add_blocks(self.coarse_operators[level], self.levels[level], blocks)
            if self.stencils[level] is not None:
                self.stencils[level].add(blocks)

    def sizes(self):
        """Node counts of the levels, finest first, as 'NXxNY' strings."""
        return ["x".join(map(str, da.getSizes())) for da in self.levels[::-1]]

    def destroy(self):
        for stencil in self.stencils:
            if stencil is not None:
                stencil.destroy()
        for obj in self.levels[:-1] + self.interpolations + self.coarse_operators:
            if obj is not None:
                obj.destroy()
