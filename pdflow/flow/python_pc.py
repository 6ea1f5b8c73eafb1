"""pdflow's preconditioners as petsc4py Python PCs (the fused V-cycle, the compiled block
IC): one way to install one on a KSP's PC and to take it off again.

A Python PC's context is held by weak reference (petsc4py 3.18 keeps a Python PC's context
alive past the PC's destruction, so the object and its PETSc objects go with the solver that
owns it), and every installed PC is held here until released, so that none is dropped into
petsc4py's garbage: a dropped parallel object is freed by PetscFinalize, after the
interpreter's end, and a Python PC freed then calls into it and crashes the exit.
"""

import atexit
import weakref

from petsc4py import PETSc

_HELD = {}


def install(pc, preconditioner, prefix):
    """Make ``pc`` run ``preconditioner`` (its ``setUp(pc)`` and ``apply(pc, b, y)``), under
    an options prefix of its own, so that the KSP's setFromOptions does not make it the
    options' ``pc_type`` again."""
    pc.setOptionsPrefix(prefix)
    pc.setType(PETSc.PC.Type.PYTHON)
    pc.setPythonContext(_Context(preconditioner))
    _HELD[id(preconditioner)] = pc            # (a wrapper holds a reference of its own)


def release(preconditioner):
    """Detach and destroy the PC that runs ``preconditioner`` (if still installed)."""
    held = _HELD.pop(id(preconditioner), None)
    if held is not None:
        _detach(held)
        held.destroy()


@atexit.register           # before PetscFinalize (registered at PETSc's import, run after)
def _detach_held():
    """Detach the PCs still held while Python runs: nothing calls back later."""
    if PETSc.Sys.isInitialized() and not PETSc.Sys.isFinalized():
        for pc in _HELD.values():
            _detach(pc)


def _detach(pc):
    """Make pc a plain PC without operators (they may be Python shells), so that a wrapper
    of it kept elsewhere and freed at PetscFinalize calls no Python."""
    pc.setType(PETSc.PC.Type.NONE)
    pc.reset()


class _Context:
    """What the PC holds: a weak reference to the preconditioner."""

    def __init__(self, preconditioner):
        self.preconditioner = weakref.ref(preconditioner)

    def setUp(self, pc):
        self.preconditioner().setUp(pc)

    def apply(self, pc, b, y):
        self.preconditioner().apply(pc, b, y)
