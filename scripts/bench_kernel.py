#!/usr/bin/env python3
"""Bond updates per second per core of the compiled OSB kernel, beside other builds of it, an
optimised C stencil and the numpy reference.

A step is what the solver does between halo exchanges: the dilatation pass, then the force
pass, on one rank's ghosted arrays (a free square body, intact bonds, no pore pressure). Each
pass visits the K bonds of every owned point (K = 12 at m_r = 2, 28 at m_r = 3), so a step is
2 K N bond updates for N points; the rate is 2 K N over the time of the two passes (halo
copies excluded). Five kernels run in the same process, one core, single-threaded:

- ``fast``: the library pdflow loads (the default build: portable flags, its AVX2/AVX-512
  clone chosen at load time);
- ``baseline``: osb_kernel.c built here with the same flags and ``-DPD_DISPATCH=0``: the
  baseline clone alone (SSE2 on x86-64), what the default build ran before the clones;
- ``native``: osb_kernel.c built here with the same flags and ``-march=native``, as
  ``PDFLOW_KERNEL_CFLAGS=-march=native`` would build it;
- ``stencil``: bench_kernel_stencil.c, plain C loops of the same step, built here with
  ``-O3 -march=native -fno-math-errno`` (FMA allowed): the optimised C stencil;
- ``reference``: pdflow.peridynamics.osb (numpy).

The three builds use the system C compiler ($CC, else Python's). Every kernel's answers are
checked against the reference before it is timed. Each pass is timed as the best of
--repeats runs, a run lasting at least 0.2 s, the kernels taking turns run by run (the
machine is noisy). Each kernel writes into preallocated arrays (``out``), as the solver has
it do.

    python scripts/bench_kernel.py [--quick] [--json] [--csv PATH] [--repeats N]
"""

import argparse
import ctypes
import csv
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pdflow import native
from pdflow.peridynamics import kernels, osb
from pdflow.peridynamics.family import make_family
from pdflow.peridynamics.kernels import osb_fast

MATERIAL = osb.PlaneStrainMaterial(E=10e9, nu=0.25, rho=1000.0)
SIDES = (100, 316, 1000, 2000)   # square blocks of 1e4, 1e5, 1e6 and 4e6 points
QUICK_SIDES = (1000,)
M_R = (2.0, 3.0)
MIN_RUN_SECONDS = 0.2
AGREEMENT = 1e-12


class Body:
    """Ghosted arrays of a free n x n body: material and 1/m in the owned block only."""

    def __init__(self, n, m_r, seed=0):
        dx = 0.01
        self.family = make_family(dx, m_r)
        g = self.family.ghost_width
        self.points = n * n
        self.owned = (slice(g, g + n), slice(g, g + n))
        shape = (n + 2 * g, n + 2 * g)
        self.vol = np.zeros(shape)
        self.vol[self.owned] = dx * dx
        self.u = np.random.default_rng(seed).normal(scale=1e-4 * dx, size=shape + (2,))
        self.u[self.vol == 0.0] = 0.0
        self.m = osb.weighted_volume(self.vol, self.family, self.owned)
        self.inv_m = np.zeros(shape)
        self.inv_m[self.owned] = 1.0 / self.m
        self.theta = np.zeros(shape)

    @property
    def bond_updates_per_step(self):
        return 2 * self.family.size * self.points


class OtherBuild:
    """osb_fast's functions on another build of osb_kernel.c (a native.NativeLibrary): they
    look osb_fast.LIBRARY up at each call."""

    def __init__(self, build):
        self.library = build.library

    def __getattr__(self, name):
        function = getattr(osb_fast, name)

        def on_this_build(*args, **kwargs):
            loaded, osb_fast.LIBRARY = osb_fast.LIBRARY, self.library
            try:
                return function(*args, **kwargs)
            finally:
                osb_fast.LIBRARY = loaded
        return on_this_build


class Stencil:
    """bench_kernel_stencil.c behind the two calls of the step, with osb's signatures."""

    def __init__(self, library):
        self.library = library
        geometry = [ctypes.c_ssize_t] * 6 + [ctypes.c_void_p] * 3 + [ctypes.c_double]
        library.stencil_dilatation.argtypes = geometry + [ctypes.c_void_p] * 4
        library.stencil_internal_force.argtypes = (geometry + [ctypes.c_void_p] * 4
                                                   + [ctypes.c_double] * 2 + [ctypes.c_void_p])

    @staticmethod
    def geometry(vol, family, owned):
        """The block and family arguments, and the family's arrays (to keep alive)."""
        block = osb_fast.block_of(vol.shape, owned, family)
        _, arrays = osb_fast.family_view(family)
        return arrays, [block.cols, block.j0, block.i0, block.ny, block.nx, family.size,
                        *(a.ctypes.data for a in arrays), family.dx]

    def dilatation(self, u, vol, m, family, owned, *, out):
        _keep, geometry = self.geometry(vol, family, owned)
        self.library.stencil_dilatation(*geometry, u.ctypes.data, vol.ctypes.data,
                                        m.ctypes.data, out.ctypes.data)
        return out

    def internal_force(self, u, vol, theta, inv_m, material, family, owned, *, out):
        _keep, geometry = self.geometry(vol, family, owned)
        self.library.stencil_internal_force(*geometry, u.ctypes.data, vol.ctypes.data,
                                            theta.ctypes.data, inv_m.ctypes.data,
                                            material.bulk, material.shear, out.ctypes.data)
        return out


class Builds:
    """The libraries built here, in a temporary directory, and their flags."""

    def __init__(self, directory):
        directory = Path(directory)
        self.flags = {"baseline": osb_fast.build_flags().split() + ["-DPD_DISPATCH=0"],
                      "native": osb_fast.build_flags().split() + ["-march=native"],
                      "stencil": ["-O3", "-march=native", "-fno-math-errno"]}
        sources = {"baseline": osb_fast.SOURCE_PATH, "native": osb_fast.SOURCE_PATH,
                   "stencil": Path(__file__).with_name("bench_kernel_stencil.c")}
        try:
            for name, source in sources.items():
                native.compile_library(source, directory / f"{name}.so", self.flags[name],
                                       "pd" if source == osb_fast.SOURCE_PATH else "stencil")
        except subprocess.CalledProcessError as error:
            sys.exit(f"bench_kernel: cannot build {error.cmd}:\n{error.stderr}")
        self.kernels = {"fast": osb_fast}
        for name in ("baseline", "native"):
            build = osb_fast.load(directory / f"{name}.so")
            if not build.available:
                sys.exit(f"bench_kernel: {build.reason}")
            self.kernels[name] = OtherBuild(build)
        self.kernels["stencil"] = Stencil(ctypes.CDLL(str(directory / "stencil.so")))


class Step:
    """A kernel (osb_fast, osb or a stand-in with their signatures) with its output arrays
    allocated once."""

    def __init__(self, kernel, body):
        self.kernel, self.body = kernel, body
        self.theta = np.empty(body.m.shape)
        self.force = np.empty(body.m.shape + (2,))

    def dilatation(self):
        b = self.body
        return self.kernel.dilatation(b.u, b.vol, b.m, b.family, b.owned, out=self.theta)

    def internal_force(self):
        b = self.body
        return self.kernel.internal_force(b.u, b.vol, b.theta, b.inv_m, MATERIAL, b.family,
                                          b.owned, out=self.force)


def calls_per_run(call):
    """Calls of ``call`` that last at least MIN_RUN_SECONDS (one call timed)."""
    start = time.perf_counter()
    call()
    return max(1, math.ceil(MIN_RUN_SECONDS / (time.perf_counter() - start)))


def seconds_per_call(call, calls):
    start = time.perf_counter()
    for _ in range(calls):
        call()
    return (time.perf_counter() - start) / calls


def check_agreement(kernel, name, got, reference):
    error = np.abs(got - reference).max() / np.abs(reference).max()
    if not error <= AGREEMENT:
        sys.exit(f"bench_kernel: {kernel} and reference {name} differ by {error:.1e} "
                 f"(relative)")


def measure(side, m_r, compiled, repeats):
    """Records of every kernel on one grid: each checked against the reference, then each
    pass timed, the kernels taking turns run by run. The force pass of every kernel takes
    the reference's theta, so that all of them see the same input."""
    body = Body(side, m_r)
    steps = {name: Step(kernel, body) for name, kernel in compiled.items()}
    steps["reference"] = Step(osb, body)
    body.theta[body.owned] = steps["reference"].dilatation()
    force = steps["reference"].internal_force().copy()
    for name, step in compiled.items():
        check_agreement(name, "dilatation", steps[name].dilatation(), body.theta[body.owned])
        check_agreement(name, "force", steps[name].internal_force(), force)
    passes = [(name, call) for name, step in steps.items()
              for call in (step.dilatation, step.internal_force)]
    calls = [calls_per_run(call) for _, call in passes]
    best = [math.inf] * len(passes)
    for _ in range(repeats):
        for n, ((_, call), count) in enumerate(zip(passes, calls)):
            best[n] = min(best[n], seconds_per_call(call, count))
    seconds = {name: 0.0 for name in steps}
    for (name, _), t in zip(passes, best):
        seconds[name] += t
    return [{"kernel": name, "m_r": m_r, "points": body.points,
             "bond_updates_per_s": body.bond_updates_per_step / seconds[name]}
            for name in steps]


def print_table(records, builds, repeats):
    print(f"fast: the loaded library, built with {osb_fast.build_flags()}; "
          f"runs its {osb_fast.instruction_set()} code")
    for name, source in (("baseline", "osb_kernel.c"), ("native", "osb_kernel.c"),
                         ("stencil", "bench_kernel_stencil.c")):
        print(f"{name}: {source} built here with {' '.join(builds.flags[name])}")
    print(f"bond updates per second per core; step = dilatation + force pass, 2 K bonds per "
          f"point; best of {repeats}")
    names = ("fast", "baseline", "native", "stencil", "reference")
    ratios = (("fast/sten", "fast", "stencil"), ("fast/nat", "fast", "native"),
              ("fast/base", "fast", "baseline"), ("nat/sten", "native", "stencil"),
              ("fast/ref", "fast", "reference"))
    print(f"{'m_r':>5} {'points':>9}" + "".join(f" {name:>9}" for name in names)
          + "".join(f" {label:>9}" for label, _, _ in ratios))
    rate = {(r["kernel"], r["m_r"], r["points"]): r["bond_updates_per_s"] for r in records}
    for m_r, points in sorted({(r["m_r"], r["points"]) for r in records}):
        print(f"{m_r:5.1f} {points:9d}"
              + "".join(f" {rate[name, m_r, points]:9.3g}" for name in names)
              + "".join(f" {rate[a, m_r, points] / rate[b, m_r, points]:9.2f}"
                        for _, a, b in ratios))


def write_csv(records, path):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(records[0]))
        writer.writeheader()
        writer.writerows(records)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one grid of 1e6 points only")
    parser.add_argument("--json", action="store_true", help="print JSON records, no table")
    parser.add_argument("--csv", metavar="PATH", help="also write the records as CSV")
    parser.add_argument("--repeats", type=int, default=3, help="runs per pass; the best counts")
    args = parser.parse_args(argv)
    if not kernels.available():
        sys.exit(f"bench_kernel: {kernels.unavailable_reason()}")
    sides = QUICK_SIDES if args.quick else SIDES
    with tempfile.TemporaryDirectory() as directory:
        builds = Builds(directory)
        records = [record for m_r in M_R for side in sides
                   for record in measure(side, m_r, builds.kernels, args.repeats)]
    if args.csv:
        write_csv(records, args.csv)
    if args.json:
        print(json.dumps(records, indent=1))
    else:
        print_table(records, builds, args.repeats)


if __name__ == "__main__":
    main()
