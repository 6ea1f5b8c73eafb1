"""The patch test (study: patch-test): homogeneous strains imposed on the grid, and at the
interior points the dilatation against tr(eps) and the energy density against the classical
plane-strain value."""

import os
import time

import numpy as np

from pdflow import parallel
from pdflow.errors import SceneError
from pdflow.io.history import write_summary
from pdflow.peridynamics import osb
from pdflow.simulation import base_summary, make_outdir, write_scene_copy


class PatchTest:
    def __init__(self, scene, comm, grid, family, solid):
        self.scene, self.comm = scene, comm
        self.grid, self.family, self.solid = grid, family, solid

    def interior_mask(self):
        """Owned points whose whole family lies inside the body."""
        x, y = self.grid.owned_coordinates()
        d = self.family.horizon
        dom = self.scene["domain"]
        return (x > d) & (x < dom["width"] - d) & (y > d) & (y < dom["height"] - d)

    def evaluate(self, strain):
        exx, eyy, exy = strain
        grid, solid = self.grid, self.solid
        u = grid.da_vector.createGlobalVec()
        x, y = grid.owned_coordinates()
        view = grid.vector_array(u)
        view[..., 0] = exx * x + exy * y
        view[..., 1] = exy * x + eyy * y
        theta = solid.dilatation(solid.ghosted_displacement(u))
        W = solid.strain_energy_density(u)
        u.destroy()
        mask = self.interior_mask()
        trace = exx + eyy
        W_exact = osb.classical_energy_density(solid.material, exx, eyy, exy)
        theta_scale = abs(trace) if trace != 0.0 else max(abs(exx), abs(eyy), abs(exy))
        theta_err = np.abs(theta[mask] - trace).max(initial=0.0) / theta_scale
        W_err = np.abs(W[mask] / W_exact - 1.0).max(initial=0.0)
        return {"strain": list(strain),
                "dilatation_exact": trace,
                "energy_density_exact": W_exact,
                "dilatation_max_relative_error": parallel.largest(self.comm, theta_err),
                "energy_density_max_relative_error": parallel.largest(self.comm, W_err),
                "interior_points": parallel.total(self.comm, int(mask.sum()))}

    def run(self, outdir, restart=False):
        if restart:
            raise SceneError("--restart: a patch test has no steps to continue; run it again")
        wall = time.perf_counter()
        make_outdir(self.comm, outdir)
        write_scene_copy(self.comm, outdir, self.scene)
        results = {name: self.evaluate(strain)
                   for name, strain in self.scene["patch_test"]["strains"].items()}
        summary = base_summary(self.scene, self.comm, self.grid, self.family)
        summary.update({"status": "done", "steps": 0, "wall_time": time.perf_counter() - wall,
                        "results": {"patch_test": results}})
        write_summary(self.comm, os.path.join(outdir, "summary.json"), summary)
        if parallel.on_root(self.comm):
            for name, r in results.items():
                print(f"{name:>10s}: dilatation error {r['dilatation_max_relative_error']:.2e}, "
                      f"energy density error {r['energy_density_max_relative_error']:.2e} "
                      f"({r['interior_points']} interior points)")
        return summary
