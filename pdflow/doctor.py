"""``python -m pdflow doctor``: what the PETSc / MPI / HDF5 stack is, and what is wrong."""

import os
import platform
import sys


def versions_and_problems():
    """(lines to print, problems found) without raising on a missing package."""
    lines = [f"python      {platform.python_version()} ({sys.executable})"]
    problems = []
    try:
        import numpy
        lines.append(f"numpy       {numpy.__version__}")
    except ImportError:
        problems.append("numpy is not importable")
    try:
        from mpi4py import MPI
        import mpi4py
        comm = MPI.COMM_WORLD
        library = MPI.Get_library_version().splitlines()[0].strip()
        lines.append(f"mpi4py      {mpi4py.__version__} ({library})")
        lines.append(f"MPI size    {comm.size}")
    except ImportError:
        problems.append("mpi4py is not importable: install it against your MPI (pip install "
                        "mpi4py, or your cluster's module)")
    try:
        import petsc4py
        from petsc4py import PETSc
        petsc = ".".join(str(v) for v in PETSc.Sys.getVersion())
        lines.append(f"PETSc       {petsc} (PETSC_DIR={os.environ.get('PETSC_DIR', 'unset')})")
        lines.append(f"petsc4py    {petsc4py.__version__}")
        if petsc4py.__version__.split(".")[:2] != petsc.split(".")[:2]:
            problems.append(f"petsc4py {petsc4py.__version__} does not match PETSc {petsc}")
        import numpy
        if numpy.dtype(PETSc.ScalarType).kind == "c":
            problems.append("PETSc is built with complex scalars; pdflow needs real scalars")
    except ImportError:
        problems.append("petsc4py is not importable: install PETSc and a matching petsc4py "
                        "(see README, 'Installing')")
    try:
        from pdflow.io.fields import h5py_is_parallel
        import h5py
        parallel = h5py_is_parallel()
        lines.append(f"h5py        {h5py.__version__} (HDF5 {h5py.version.hdf5_version}), "
                     f"parallel: {'yes' if parallel else 'no'}")
        if not parallel:
            problems.append("h5py is serial: fields.h5 will be gathered to rank 0 (slow at "
                            "scale); install an MPI build of h5py for parallel output")
    except ImportError:
        problems.append("h5py is not importable")
    from pdflow.peridynamics import kernels
    if kernels.available():
        lines.append("PD kernel   compiled (pdflow.peridynamics.kernels)")
    else:
        lines.append("PD kernel   numpy reference (about 10x slower)")
        problems.append(f"the compiled PD kernel is not available: {kernels.unavailable_reason()}"
                        " (pip install -e . builds it; a C compiler is needed)")
    from pdflow.flow import stencil
    if stencil.LIBRARY is not None:
        lines.append("Q1 coupling compiled (pdflow.flow.stencil)")
    else:
        lines.append("Q1 coupling numpy (a few times slower)")
        problems.append("the compiled Q1 coupling is missing or stale (built from another "
                        "q1_kernel.c): pip install -e . builds it")
    return lines, problems


def doctor():
    from mpi4py import MPI
    lines, problems = versions_and_problems()
    if MPI.COMM_WORLD.rank == 0:
        print("\n".join(lines))
        if problems:
            print("problems:")
            for problem in problems:
                print(f"  - {problem}")
        else:
            print("all good")
    fatal = [p for p in problems if "not importable" in p or "does not match" in p]
    return 1 if fatal else 0
