"""The one door for the flow solver's options (prefix ``flow_``).

Three sources, the later winning: pdflow's defaults (``DEFAULTS``, the only table of them),
the scene (``flow.solver``, a mapping of PETSc option names without the prefix, and its
short form ``flow.preconditioner``), and the command line (``-flow_pc_type mg``). The
defaults and the scene's options are written into PETSc's options database, except where
the command line set an option, and the solver reads them all with ``setFromOptions``, so
what a run used is what ``-options_view`` shows. Nine options are pdflow's own rather than
PETSc's: ``mg_fused`` (the multigrid's stencil levels run as compiled loops,
pdflow/flow/vcycle.py), ``mg_fused_single`` (those loops in single precision, CG around them
in double), ``stencil_operator`` (CG multiplies by the 9-point stencil read out of the
assembled matrix, pdflow/flow/operator.py), ``stencil_regular_runs`` (the stencil loops read
one set of weights over the intervals of nodes that share it, operator.py), ``incremental_update`` (a fractured run's
coefficient changes are applied to the system, its stencil and coarse operators where they
changed, instead of rebuilding them, pdflow/flow/theta.py), ``mg_stencil_min_nodes`` (a
multigrid level smooths with its stencil from this many nodes a rank on),
``mg_coarse_max_nodes`` (the multigrid's coarsest level is the first of at most this many
nodes, 0 for as coarse as the grid goes; both pdflow/flow/multigrid.py), ``pc_lag`` (the
solves a factorisation preconditioner serves before it is made again, pdflow/flow/theta.py)
and ``ic_compiled`` (block Jacobi's ICC(0) blocks factored and solved by compiled loops,
pdflow/flow/block_ic.py).
"""

from petsc4py import PETSc

from pdflow.errors import SceneError
from pdflow.flow.multigrid import COARSE_MAX_NODES, STENCIL_MIN_NODES

PREFIX = "flow_"

#: pdflow's defaults: CG on the symmetric system; block Jacobi with ICC(1) blocks; for
#: pc_type mg one sweep of damped point Jacobi before and after the coarse correction on
#: every level (the same sweep both ways keeps the V-cycle symmetric for CG, Jacobi is
#: independent of the partition, and 0.8 keeps it a contraction for lambda_max(D^-1 A) up to
#: 2.5); a tolerance tight enough that the consolidation errors do not depend on it. Why
#: these and not others: docs/performance.md.
DEFAULTS = {
    "ksp_type": "cg",
    "ksp_rtol": 1e-10,
    "ksp_max_it": 10000,
    "pc_type": "bjacobi",
    "sub_pc_type": "icc",
    "sub_pc_factor_levels": 1,
    "mg_levels_ksp_type": "richardson",
    "mg_levels_pc_type": "jacobi",
    "mg_levels_ksp_richardson_scale": 0.8,
    "mg_levels_ksp_max_it": 1,
    "stencil_operator": True,
    "stencil_regular_runs": True,
    "incremental_update": True,
    "mg_stencil_min_nodes": STENCIL_MIN_NODES,
    "mg_coarse_max_nodes": COARSE_MAX_NODES,
    "mg_fused": True,
    "mg_fused_single": False,
    "pc_lag": 1,
    "ic_compiled": True,
}

# The options this process wrote, so that a second build in the same process (tests) can
# tell its own earlier values from the command line's.
_written = {}


def flow_solver_options(flow):
    """The defaults overridden by the scene's flow section."""
    options = dict(DEFAULTS)
    solver = flow.get("solver") or {}
    short = flow.get("preconditioner")
    if short is not None:
        given = solver.get("pc_type", short)
        if given != short:
            raise SceneError(f"flow.preconditioner = {short} and flow.solver.pc_type = "
                             f"{given} disagree: give one of them")
        options["pc_type"] = short
    options.update(solver)
    return options


def option_text(value):
    """PETSc's spelling of a value (true/false for a flag)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def install_flow_options(flow):
    """Put the flow solver's options into PETSc's options database, leaving alone what the
    command line set."""
    database = PETSc.Options(PREFIX)
    for key in list(_written):
        if database.hasName(key) and database.getString(key) == _written[key]:
            database.delValue(key)
        del _written[key]
    for key, value in flow_solver_options(flow).items():
        if database.hasName(key):
            continue                          # the command line's choice
        database[key] = option_text(value)
        _written[key] = option_text(value)


def option(name, default):
    """A pdflow option of the flow solver as the options database holds it."""
    database = PETSc.Options(PREFIX)
    if isinstance(default, bool):
        return database.getBool(name, default)
    if isinstance(default, int):
        return database.getInt(name, default)
    return database.getString(name, default)
