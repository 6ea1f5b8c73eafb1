"""pdflow: hybrid FEM/peridynamic simulation of dynamic hydraulic fracture (PETSc/MPI).

PETSc, petsc4py, mpi4py and h5py are deliberately not in install_requires: they must match
the MPI and PETSc of the machine (Debian packages, cluster modules, or pip wheels chosen by
the user), and pip must not try to build its own. ``python -m pdflow doctor`` checks them.

The compiled OSB kernel (pdflow/peridynamics/kernels/osb_kernel.c) is plain C loaded with
ctypes: it needs a C compiler but neither Python's nor numpy's headers, and it is optional:
if it does not build, pdflow installs anyway and runs the numpy reference kernel.
``-fno-math-errno`` lets sqrt vectorise; -ffast-math is avoided on purpose (its finite-math
assumption would break NaN checks). The default build is portable and still uses the
instruction sets of the CPU that runs it: on x86-64 the kernel's entry points are compiled for
SSE2, AVX2 and AVX-512F, and the best clone the CPU has is chosen at load time (osb_kernel.c;
``doctor`` names it). PDFLOW_KERNEL_CFLAGS adds flags, e.g. "-march=native" (the build CPU's
tuning as well: docs/performance.md compares the builds) when the build runs on the node type
that will run it: a library built for a login node's CPU may not run on the compute nodes.
"""

import hashlib
import json
import os
import platform
import shlex

from setuptools import Extension, find_packages, setup
from setuptools.command.build_ext import build_ext

# -ffp-contract=off: no fused multiply-add (the default on aarch64, and on x86 with
# -march=native), so that the kernel rounds as the numpy reference does on every machine and
# in every clone, and a bond's two ends, which may fall in the vector body and the scalar
# remainder of a row loop, round alike (their break decisions must agree).
KERNEL_CFLAGS = ["-O3", "-fno-math-errno", "-ffp-contract=off"]
USER_CFLAGS = shlex.split(os.environ.get("PDFLOW_KERNEL_CFLAGS", ""))
# x86-64: 128-bit vectors in the OSB kernel's AVX2 and AVX-512F clones too: 256-bit ones pay
# lane-crossing shuffles to split the interleaved (u_x, u_y), and ran slower than the SSE2
# baseline on the project's machine (docs/performance.md). A -mprefer-vector-width in
# PDFLOW_KERNEL_CFLAGS wins (it comes later).
OSB_X86_CFLAGS = (["-mprefer-vector-width=128"]
                  if platform.machine().lower() in ("x86_64", "amd64") else [])


def kernel(name, source, prefix, flags):
    """An optional ctypes kernel: plain C compiled with ``flags``, its source hash and the
    flags compiled in as <PREFIX>_SOURCE_SHA256 and <PREFIX>_BUILD_FLAGS, read back at run
    time to refuse a stale library and to report the flags."""
    with open(source, "rb") as text:
        digest = hashlib.sha256(text.read()).hexdigest()
    macros = [(f"{prefix}_SOURCE_SHA256", json.dumps(digest)),
              (f"{prefix}_BUILD_FLAGS", json.dumps(" ".join(flags)))]
    return Extension(name, sources=[source], extra_compile_args=flags,
                     define_macros=macros, optional=True)


OSB_KERNEL = kernel("pdflow.peridynamics.kernels._osb_kernel",
                    "pdflow/peridynamics/kernels/osb_kernel.c", "PD",
                    KERNEL_CFLAGS + OSB_X86_CFLAGS + USER_CFLAGS)
# The matrix-free Q1 coupling of flow and solid (pdflow/flow/q1_kernel.c); without it
# pdflow.flow.stencil runs its numpy version.
Q1_KERNEL = kernel("pdflow.flow._q1_kernel", "pdflow/flow/q1_kernel.c", "Q1",
                   KERNEL_CFLAGS + USER_CFLAGS)
# The multigrid V-cycle's fused level work (pdflow/flow/mg_kernel.c); without it the flow
# solver's multigrid runs as PETSc's PCMG throughout.
MG_KERNEL = kernel("pdflow.flow._mg_kernel", "pdflow/flow/mg_kernel.c", "MG",
                   KERNEL_CFLAGS + USER_CFLAGS)

# Block Jacobi's ICC(0) blocks (pdflow/flow/ic_kernel.c); without it PETSc's factor them.
IC_KERNEL = kernel("pdflow.flow._ic_kernel", "pdflow/flow/ic_kernel.c", "IC",
                   KERNEL_CFLAGS + USER_CFLAGS)


class build_ext_always(build_ext):
    """Rebuild the kernel on every install: a change of PDFLOW_KERNEL_CFLAGS does not show in
    the timestamps that build_ext goes by, and the kernels compile in seconds."""

    def initialize_options(self):
        super().initialize_options()
        self.force = True

setup(
    name="pdflow",
    version="0.1.0",
    description="Hybrid FEM/peridynamic model of dynamic fracture in saturated porous solids",
    packages=find_packages(include=["pdflow", "pdflow.*"]),
    package_data={"pdflow.scene": ["builtin/*.yaml"]},
    ext_modules=[OSB_KERNEL, Q1_KERNEL, MG_KERNEL, IC_KERNEL],
    cmdclass={"build_ext": build_ext_always},
    python_requires=">=3.9",
    install_requires=["numpy", "pyyaml", "matplotlib"],
    extras_require={"test": ["pytest", "meshio"]},
    entry_points={"console_scripts": ["pdflow = pdflow.cli:guarded_main"]},
)
