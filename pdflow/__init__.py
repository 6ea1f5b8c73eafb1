"""pdflow: hybrid FEM/peridynamic simulation of hydraulic fracture in porous solids."""

from pdflow.threads import limit_threads

# before anything imports numpy: one BLAS thread a rank (pdflow/threads.py)
limit_threads()

__version__ = "0.1.0"
