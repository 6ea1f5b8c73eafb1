"""pdflow: hybrid FEM/peridynamic simulation of hydraulic fracture in porous solids.

The Python API (docs/api.md): ``load_scene`` (pdflow.scene), ``build`` (pdflow.build),
``Simulation.run`` and ``read_run`` (pdflow.io), handed on here when first used, so that
``import pdflow`` imports no PETSc before the command line has given it its options.
"""

import importlib

from pdflow.threads import limit_threads

# before anything imports numpy: one BLAS thread a rank (pdflow/threads.py)
limit_threads()

__version__ = "0.1.0"

#: name -> the module that defines it
API = {"load_scene": "pdflow.scene", "read_run": "pdflow.io"}


def __getattr__(name):
    if name == "build":     # the module is callable: pdflow.build(scene) is build.build
        return importlib.import_module("pdflow.build")
    if name in API:
        return getattr(importlib.import_module(API[name]), name)
    raise AttributeError(f"module 'pdflow' has no attribute {name!r}")
