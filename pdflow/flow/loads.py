"""The flow loads: nodal source vectors of a side's inflow flux and of a point source on the
Q1 flow grid (the q^w of Eq. 3.1.1)."""

import numpy as np
from petsc4py import PETSc

from . import q1
from .assembly import CORNERS, _side, global_indices


def add_side_flux(q, da, dx, side, flux):
    """Add the consistent nodal loads, integral of N q_n ds, of an inflow normal flux q_n
    [m/s] (volume per unit area and time, positive into the domain) on one side of the node
    grid to the nodal source vector q [m^2/s, i.e. m^3/s per unit thickness].

    ``flux`` is a scalar or one value per element edge of the side, in the order of
    increasing coordinate along it.  This is the boundary term of the weak form of Eq.
    (2.2.1) that enters q^w of Eq. (3.1.1).  Collective.
    """
    axis, index = _side(da, side)
    along = 1 - axis
    ranges = da.getRanges()
    n_along = da.getSizes()[along]
    # the edge from node k to k + 1 along the side belongs to the owner of node k
    edges = np.arange(ranges[along][0], min(ranges[along][1], n_along - 1))
    if ranges[axis][0] <= index < ranges[axis][1] and edges.size:
        flux_e = np.broadcast_to(np.asarray(flux, dtype=float), (n_along - 1,))[edges]
        loads = np.outer(flux_e, q1.edge_load_vector(dx))
        nodes = [None, None]
        nodes[along] = np.stack([edges, edges + 1], axis=1)
        nodes[axis] = np.full_like(nodes[along], index)
        q.setValues(global_indices(da, *nodes).ravel(), loads.ravel(),
                    addv=PETSc.InsertMode.ADD_VALUES)
    q.assemble()


def add_point_source(q, da, dx, origin, point, rate, distribution="nearest"):
    """Add a point source of volume rate ``rate`` [m^2/s, i.e. m^3/s per unit thickness]
    at ``point`` to the nodal source vector q: integral of N rate delta(x - point).

    distribution "nearest" puts it all on the node nearest to the point; "bilinear" gives
    node a of the element containing the point rate * N_a(point).  The Q1 elements span
    node to node, half a cell inside the material's edge, so a point outside the node
    domain (a source on the symmetry line, say) is moved onto its boundary.  Collective.
    """
    nx, ny = da.getSizes()
    upper = np.array([nx - 1, ny - 1])
    # position in node-grid units: node (i, j) sits at (i, j)
    s = (np.asarray(point, dtype=float) - np.asarray(origin, dtype=float)) / dx - 0.5
    if distribution == "nearest":
        nodes = np.clip(np.floor(s + 0.5).astype(int), 0, upper)[None, :]
        weights = np.ones(1)
    elif distribution == "bilinear":
        s = np.clip(s, 0.0, upper)
        element = np.minimum(np.floor(s).astype(int), upper - 1)
        xi, eta = 2.0 * (s - element) - 1.0
        nodes = element + CORNERS
        weights = q1.shape_functions(xi, eta)
    else:
        raise ValueError(f"distribution must be 'nearest' or 'bilinear', not {distribution!r}")
    (xs, xe), (ys, ye) = da.getRanges()
    if xs <= nodes[0, 0] < xe and ys <= nodes[0, 1] < ye:
        q.setValues(global_indices(da, nodes[:, 0], nodes[:, 1]), rate * weights,
                    addv=PETSc.InsertMode.ADD_VALUES)
    q.assemble()
