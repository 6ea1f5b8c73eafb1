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
    from pdflow import threads
    lines += threads.report()
    from pdflow.flow import block_ic, operator, stencil
    from pdflow.peridynamics.kernels import osb_fast
    # the clone of the PD kernel that this CPU runs is chosen at load time (osb_kernel.c)
    pd_path = f", {osb_fast.instruction_set()} code" if osb_fast.NATIVE.available else ""
    for label, module, path, fallback in (
            ("PD kernel", osb_fast, pd_path, "numpy reference (about 10x slower)"),
            ("Q1 coupling", stencil, "", "numpy (a few times slower)"),
            ("Stencil", operator, "", "the assembled matrix, PCMG's own levels (slower)"),
            ("Block IC", block_ic, "", "PETSc's block Jacobi / ICC (slower set-up)")):
        if module.NATIVE.available:
            lines.append(f"{label:<11} compiled ({module.__name__}{path})")
        else:
            lines.append(f"{label:<11} {fallback}")
            problems.append(module.NATIVE.reason)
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
