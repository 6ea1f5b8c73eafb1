"""pdflow: hybrid FEM/peridynamic simulation of dynamic hydraulic fracture (PETSc/MPI).

PETSc, petsc4py, mpi4py and h5py are deliberately not in install_requires: they must match
the MPI and PETSc of the machine (Debian packages, cluster modules, or pip wheels chosen by
the user), and pip must not try to build its own. ``python -m pdflow doctor`` checks them.
"""

from setuptools import find_packages, setup

setup(
    name="pdflow",
    version="0.1.0",
    description="Hybrid FEM/peridynamic model of dynamic fracture in saturated porous solids",
    packages=find_packages(include=["pdflow", "pdflow.*"]),
    package_data={"pdflow.scene": ["builtin/*.yaml"]},
    python_requires=">=3.9",
    install_requires=["numpy", "pyyaml", "matplotlib"],
    extras_require={"test": ["pytest", "meshio"]},
    entry_points={"console_scripts": ["pdflow = pdflow.cli:guarded_main"]},
)
