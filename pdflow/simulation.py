"""Build a runnable simulation from a resolved scene: ``build(scene, comm)``.

Building validates what can only be checked once the discretisation exists (the stable time
step), allocates the pieces the scene needs and nothing else, and does no I/O: a scene that
fails here leaves no output behind. ``run(outdir)`` then steps it and writes the results.
"""

import json
import os
import time

import numpy as np
from mpi4py import MPI

from pdflow import __version__
from pdflow.analysis import consolidation, plots, wave
from pdflow.coupling import StaggeredPoroelastic
from pdflow.errors import SceneError
from pdflow.explicit import CentralDifference
from pdflow.flow.problem import FlowProblem
from pdflow.flow.properties import poro_properties
from pdflow.grid import Grid
from pdflow.analysis import fracture_plots
from pdflow.io import checkpoint
from pdflow.io.fields import FieldWriter, read_field
from pdflow.io.history import History, write_summary
from pdflow.loads import Loads
from pdflow.analysis.cracks import CrackTracker
from pdflow.coupling import DamageToFlow
from pdflow.flow.domains import FractureFlow
from pdflow.peridynamics import fracture, kernels, osb
from pdflow.peridynamics.family import make_family
from pdflow.peridynamics.solid import Solid
from pdflow.probes import Probes
from pdflow.profiling import Stages
from pdflow.scene import dump_scene
from pdflow.scene.definition import DT_AUTO_FRACTION
from pdflow.stability import stable_step, surface_factor, undrained_stable_step
from pdflow.stepper import GrowthDetector, HealthCheck, Interrupted, Stepper

#: below this fraction of a full family (by weighted volume) a point gets a warning
SPARSE_FAMILY_FRACTION = 0.2


# |p| beyond this many times the scene's largest modulus or prescribed pressure is a blow-up
# (DynamicRun.health, pressure_scale)
PRESSURE_LIMIT_FACTOR = 1.0e3


def material_of(scene):
    m = scene["material"]
    return osb.PlaneStrainMaterial(E=m["E"], nu=m["nu"], rho=m["rho"])


def build_solid(scene, comm):
    """Family, grid and PD solid of a scene; bond state only if the scene has fracture."""
    g = scene["grid"]
    family = make_family(g["dx"], g["m_r"], g["quadrature"])
    grid = Grid.from_scene(comm, scene["domain"], g["dx"], family.ghost_width)
    material = material_of(scene)
    bonds = None
    if scene["fracture"] is not None:
        s_c = fracture.critical_stretch(scene["fracture"]["G_c"], material, family.horizon,
                                        scene["fracture"]["critical_stretch"])
        bonds = fracture.make_bond_state(grid, family, scene["fracture"], s_c)
    solid = Solid(grid, family, material, scene["boundaries"], bonds)
    return grid, family, solid


def crack_line(fracture_scene):
    """The line along which the crack is measured (the crack path, else the initial crack)."""
    part = fracture_scene["crack_path"] or fracture_scene["initial_crack"]
    return part["y"]


def build(scene, comm):
    """The runnable object for the scene's study."""
    if scene["study"] == "patch-test":
        return PatchTestRun(scene, comm)
    return DynamicRun(scene, comm)


def base_summary(scene, comm, grid, family):
    from petsc4py import PETSc
    return {
        "scene": scene["name"],
        "pdflow_version": __version__,
        "petsc_version": ".".join(str(v) for v in PETSc.Sys.getVersion()),
        "mpi_size": comm.size,
        "grid": {"nx": grid.nx, "ny": grid.ny, "points": grid.points, "dx": grid.dx,
                 "horizon": family.horizon, "neighbours": family.size,
                 "ghost_width": grid.ghost, "quadrature": family.quadrature},
        "pd_kernel": "compiled" if kernels.available() else "numpy reference",
        "parameters": scene,
    }


def write_scene_copy(comm, outdir, scene):
    if comm.rank == 0:
        with open(os.path.join(outdir, "scene.yaml"), "w", encoding="utf-8") as f:
            f.write(dump_scene(scene))


class DynamicRun:
    """A solid stepped explicitly, dry or saturated (staggered with the flow), with probes
    and outputs. A dry scene builds no flow problem at all."""

    def __init__(self, scene, comm):
        self.scene, self.comm = scene, comm
        self.grid, self.family, self.solid = build_solid(scene, comm)
        self.material = self.solid.material
        self.poro = poro_properties(scene["flow"]) if scene["flow"] else None
        self.bound = self.stable_step()
        self.dt = self.time_step(scene["time"]["dt"])
        self.stages = Stages()
        self.loads = Loads(self.grid, self.family, scene["loads"])
        if self.poro is None:
            self.model = CentralDifference(self.grid, self.solid, self.loads, self.dt,
                                           self.stages)
        else:
            self.flow = FlowProblem(self.grid, self.poro, scene["flow"], scene["boundaries"],
                                    self.dt, fractured=scene["fracture"] is not None)
            self.model = StaggeredPoroelastic(self.grid, self.solid, self.loads, self.dt,
                                              self.stages, self.flow, self.damage_to_flow())
        self.probes = Probes(comm, self.grid, scene["probes"])
        self.crack = CrackGauge(self) if scene["fracture"] is not None else None
        self.exact_curves = None
        self.restarted_from = None

    def damage_to_flow(self):
        """The damage-dependent flow of a saturated scene with fracture, else None."""
        frac, flow = self.scene["fracture"], self.scene["flow"]
        if frac is None:
            return None
        props = FractureFlow(c1=frac["c1"], c2=frac["c2"],
                             permeability_law=frac["permeability_law"],
                             reservoir_permeability=flow["permeability"],
                             reservoir_biot=flow["biot"], reservoir_storage=self.poro.storage,
                             fluid_storage=1.0 / flow["fluid_bulk_modulus"],
                             viscosity=flow["viscosity"], dx=self.grid.dx)
        return DamageToFlow(self.grid, self.solid, self.flow, props, crack_line(frac),
                            frac["flow_update_every"])

    def stable_step(self):
        """The bound for the stiffness the explicit step faces: undrained if saturated, and
        lowered by the surface modes of the scene's sides (stability.surface_factor)."""
        surface = surface_factor(self.family, self.material, self.scene["boundaries"])
        if self.poro is None:
            return stable_step(self.family, self.material, surface)
        return undrained_stable_step(self.family, self.material, self.poro.biot,
                                     self.poro.storage, self.poro.coupling, surface=surface)

    def time_step(self, requested):
        """The scene's dt, refused above the stable bound; ``auto``: a safe fraction of it."""
        if self.bound.unconditionally_unstable:
            raise SceneError(
                f"flow.coupling = {self.poro.coupling} makes the staggered step unstable for any "
                f"dt here: the undrained lattice has modes of negative stiffness (softest/"
                f"stiffest eigenvalue {self.bound.softest:.3g}), the clash of a non-local "
                f"momentum coupling with the local flow row (paper Remark 1); use "
                f"flow.coupling = fe")
        if requested == "auto":
            return DT_AUTO_FRACTION * self.bound.dt_critical
        if requested > self.bound.dt_critical:
            raise SceneError(
                f"time.dt = {requested:.4g} s is above the stable limit "
                f"{self.bound.dt_critical:.4g} s (2/omega_max of the {self.bound.stiffness} "
                f"lattice; the paper's delta/c' is {self.bound.paper_bound:.4g} s): choose dt "
                f"in (0, {self.bound.dt_critical:.4g}] s, or time.dt = auto")
        return requested

    def initial_velocity(self):
        spec = self.scene["initial"]["velocity"]
        if spec is None:
            return None
        x, y = self.grid.owned_coordinates()
        r2 = (x - spec["center"][0]) ** 2 + (y - spec["center"][1]) ** 2
        profile = np.exp(-r2 / spec["width"] ** 2)
        return profile[..., None] * np.asarray(spec["amplitude"])

    def health(self):
        """The health check of the run: field limits, the fields in the order a step makes
        them (the pressure first in a staggered step), and the growth detector.

        The limits only name a blow-up; they lie far beyond anything the scene can do: |u|
        the domain's diagonal, |v| the P-wave speed (a particle faster than the waves that
        carry its motion), |p| PRESSURE_LIMIT_FACTOR (1e3) times the largest of the scene's
        moduli and prescribed pressures (``pressure_scale``). The growth detector catches an
        unstable run long before any of them (stepper.GrowthDetector)."""
        dom = self.scene["domain"]
        limits = {"displacement": float(np.hypot(dom["width"], dom["height"])),
                  "velocity": self.material.p_wave_speed}
        if self.poro is not None:
            limits["pressure"] = PRESSURE_LIMIT_FACTOR * self.pressure_scale()
        growth = GrowthDetector(onsets=self.onset_steps())
        return HealthCheck(self.comm, self.grid, limits, self.health_fields, growth)

    def health_fields(self, model):
        fields = {"pressure": self.flow.pressure()} if self.poro is not None else {}
        fields.update(velocity=model.v_half, displacement=model.displacement())
        return fields

    def pressure_scale(self):
        """The largest pressure the scene sets or implies: the skeleton's E and the fluid's
        K_w (a pore pressure far beyond them means strains or fluid volume changes far
        beyond 1), the tractions and crack pressures, a body force over the domain's size,
        and the drained pressure."""
        scene, flow = self.scene, self.scene["flow"]
        size = max(scene["domain"]["width"], scene["domain"]["height"])
        values = [self.material.E, flow["fluid_bulk_modulus"], abs(flow["drained_pressure"])]
        for load in scene["loads"]:
            value = float(np.max(np.abs(load["value"])))
            values.append(value * size if load["type"] == "body-force" else value)
        return max(values)

    def onset_steps(self):
        """Steps at which a load or a source switches on: motion may start from rest there,
        growing like a power law (``GrowthDetector``)."""
        starts = [load["start"] for load in self.scene["loads"]]
        if self.scene["flow"] is not None:
            starts += [source["start"] for source in self.scene["flow"]["sources"]]
        return [int(np.ceil(s / self.dt - 1e-9)) for s in starts]

    def say(self, text):
        if self.comm.rank == 0:
            print(text, flush=True)

    def family_coverage(self):
        """How much of a full family the worst-off points have: {threshold, count, min_fraction,
        at}. The fraction is m_i / m of a full family (Eq. 2.11 with the body's volumes): a
        point at a corner of two free sides keeps about 0.3 of its family at m_r = 2, and the
        corner of a strip two rows thin 0.275; below a fifth the point sits at the end of a
        sliver of material, where the dilatation rests on a bond or two (and a point with
        none would divide by m = 0)."""
        solid, grid = self.solid, self.grid
        family = solid.family
        full = float(np.sum(family.factors * family.lengths ** 2)) * grid.dx * grid.dx
        fraction = solid.m_owned / full
        sparse = fraction < SPARSE_FAMILY_FRACTION
        count = self.comm.allreduce(int(sparse.sum()))
        local = (float(fraction.min()), self.comm.rank) if fraction.size else (np.inf, -1)
        worst, owner = self.comm.allreduce(local, op=MPI.MIN)
        at = None
        if self.comm.rank == owner:
            j, i = np.unravel_index(np.argmin(fraction), fraction.shape)
            x, y = grid.owned_coordinates()
            at = [float(x[j, i]), float(y[j, i])]
        at = self.comm.bcast(at, root=owner)
        return {"threshold": SPARSE_FAMILY_FRACTION, "count": count, "min_fraction": worst,
                "at": at}

    def warn_sparse_families(self):
        coverage = self.coverage = self.family_coverage()
        if coverage["count"]:
            self.say(f"warning: {coverage['count']} point(s) have less than "
                     f"{coverage['threshold']:.0%} of a full family (fewest "
                     f"{coverage['min_fraction']:.1%} at x = {coverage['at'][0]:.6g} m, "
                     f"y = {coverage['at'][1]:.6g} m): their dilatation rests on few bonds; "
                     f"a body thinner than the horizon wants a finer grid (grid.dx)")

    def run(self, outdir, restart=False):
        """Step the scene and write its outputs to ``outdir``; ``restart``: continue from
        ``outdir``'s checkpoint, appending to its outputs."""
        scene, comm = self.scene, self.comm
        resumed = self.restore(outdir) if restart else None
        self.warn_sparse_families()
        self.say(self.bound.describe(self.dt)
                 + (f" (time.dt = auto: {DT_AUTO_FRACTION} of dt_crit)"
                    if scene["time"]["dt"] == "auto" else ""))
        out = self.scene["output"]
        stepper = Stepper(comm, self.model, scene["time"]["t_end"], out["times"],
                          out["history_every"], out["check_every"], out["progress_every"],
                          self.health(), out["checkpoint_every"])
        write_scene_copy(comm, outdir, scene)
        sink = OutputSink(self, outdir, resumed)
        wall = time.perf_counter()
        status = "unstable"
        try:
            steps = stepper.run(sink, lambda: self.write_checkpoint(outdir, sink),
                                self.initial_velocity())
            status = "done"
        except Interrupted:
            status = "interrupted"
            raise
        finally:
            wall = time.perf_counter() - wall
            sink.close()
            summary = self.summary(sink, stepper, wall, status)
            write_summary(comm, os.path.join(outdir, "summary.json"), summary)
        if comm.rank == 0:
            self.plot(outdir, sink.history)
        self.say(f"{steps} steps in {wall:.2f} s; results in {outdir}")
        for line in describe_results(summary["results"]):
            self.say(line)
        return summary

    def write_checkpoint(self, outdir, sink):
        """The state at the end of the current step, with the outputs so far (collective)."""
        path = os.path.join(outdir, checkpoint.FILE_NAME)
        model = self.model
        attrs = {"step": model.step_index, "time": model.t, "outputs": sink.outputs,
                 "broken_bonds": self.comm.allreduce(self.solid.broken_total)}
        if self.crack is not None:
            attrs["crack_tracker"] = json.dumps(self.crack.tracker.to_dict())
        with self.stages("Checkpoint"):
            checkpoint.write(self.comm, path, self.scene, self.grid, model.state(),
                             sink.history.columns, sink.history.rows, **attrs)
        return path

    def restore(self, outdir):
        """Read ``outdir``'s checkpoint into the freshly built run (SceneError, exit 2, if
        it is of another scene); what the outputs need to continue from it."""
        path = os.path.join(outdir, checkpoint.FILE_NAME)
        state = self.model.state()
        attrs, history = checkpoint.read(self.comm, path, self.scene, self.grid, state)
        self.model.resume(int(attrs["step"]))
        # a count reduced over ranks wherever it is used: rank 0 carries it all
        self.solid.broken_total = int(attrs["broken_bonds"]) if self.comm.rank == 0 else 0
        if self.crack is not None:
            self.crack.tracker = CrackTracker.from_dict(json.loads(attrs["crack_tracker"]))
        self.restarted_from = {"step": self.model.step_index, "time": self.model.t,
                               "mpi_size": int(attrs["mpi_size"])}
        self.say(f"continuing from {path}: step {self.model.step_index}, "
                 f"t = {self.model.t:.6e} s (written on {int(attrs['mpi_size'])} ranks)")
        return {"outputs": int(attrs["outputs"]), "history": history}

    def summary(self, sink, stepper, wall, status):
        summary = base_summary(self.scene, self.comm, self.grid, self.family)
        summary.update({
            "status": status,
            "steps": self.model.step_index,
            "time_reached": self.model.t,
            "restarted_from": self.restarted_from,
            "dt": self.dt,
            "family_coverage": self.coverage,
            "stable_step": {"dt_critical": self.bound.dt_critical,
                            "paper_delta_over_c": self.bound.paper_bound,
                            "stiffness": self.bound.stiffness,
                            "dt_over_dt_critical": self.dt / self.bound.dt_critical},
            "wall_time": wall,
            "time_per_stage": self.stages.slowest_rank_totals(self.comm),
            "memory": memory_use(self.comm, self.grid.points),
            "health": stepper.health.summary(),
            "flow_solver": self.flow.solver.statistics() if self.poro is not None else None,
            "results": self.results(sink.history) if status == "done" else {},
        })
        return summary

    def results(self, history):
        results = {}
        times = history.column("time")
        probe_at = {p["name"]: p["at"] for p in self.scene["probes"]}
        for spec in self.scene["results"]:
            if spec["type"] == "wave-speed":
                near, far = spec["probes"][:2]
                distance = float(np.hypot(*(np.subtract(probe_at[far], probe_at[near]))))
                c, t_near, t_far = wave.wave_speed(times, history.column(near),
                                                   history.column(far), distance)
                expected = self.material.p_wave_speed
                results["wave_speed"] = {"measured": c, "expected": expected,
                                         "relative_error": c / expected - 1.0,
                                         "arrival_times": {near: t_near, far: t_far}}
            elif spec["type"] == "consolidation-error":
                results["error"] = self.consolidation_errors(spec, history)
        if self.crack is not None:
            results.update(self.crack.tracker.summary())
            results["critical_stretch"] = {
                "used": self.solid.bonds.critical_stretch,
                "formula": self.scene["fracture"]["critical_stretch"],
                "consistent": fracture.critical_stretch(self.scene["fracture"]["G_c"],
                                                        self.material, self.family.horizon),
                "printed": fracture.critical_stretch(self.scene["fracture"]["G_c"],
                                                     self.material, self.family.horizon,
                                                     "printed")}
        if self.scene["output"]["energy"]:
            results["energy"] = self.energy_result(history)
        return results

    def energy_measure(self):
        """What the energy result can measure here: ("drift", note) when nothing drives the
        run; ("balance", note) when loads drive it and their work is known in closed form;
        (None, reason) otherwise. The scheme conserves E = K + U up to round-off for a linear
        free body, and E(t) - E(0) = W_ext(t) exactly for constant loads, with
        W_ext = sum_i V b_i . u_i when every load acts from t = 0 (u(0) = 0)."""
        scene = self.scene
        flow = scene["flow"]
        sources = bool(flow and (flow["sources"] or flow["drained_pressure"] != 0.0))
        if not scene["loads"] and not sources:
            note = "no load or source: E = kinetic + strain energy is conserved; " \
                   "max_relative_drift = max |E - E(0)| / max |E|"
            if flow:
                note += " (saturated: the solid also exchanges energy with the pore fluid " \
                        "and Darcy flow dissipates it, so the drift is not the scheme's alone)"
            return "drift", note
        if sources:
            return None, ("driven by the pore fluid (sources or drained pressure): the work done "
                          "on the solid is the pressure's, which is not tracked")
        if flow:
            return None, ("saturated: the pore pressure works on the solid and Darcy flow "
                          "dissipates, so the solid's energy is not balanced by the loads' work "
                          "alone (external_work_final is the loads' work)")
        if not self.tracks_external_work():
            return None, ("a load switches on after t = 0: its work would need u at that time, "
                          "which is not kept")
        note = ("loaded: the energy grows by the loads' work; max_relative_imbalance = "
                "max |E - E(0) - W_ext| / max |E|, W_ext = sum V b . u")
        if self.crack is not None:
            note += " (bond breaking dissipates energy, which the imbalance includes)"
        return "balance", note

    def tracks_external_work(self):
        """The history has an external_work column: loads, all acting from t = 0."""
        loads = self.scene["loads"]
        return bool(self.scene["output"]["energy"] and loads and
                    all(load["start"] <= 0.0 for load in loads))

    def energy_result(self, history):
        total = np.add(history.column("kinetic_energy"), history.column("strain_energy"))
        scale = float(np.abs(total).max())
        measure, note = self.energy_measure()
        result = {"measure": measure, "initial": total[0], "final": total[-1],
                  "max_relative_drift": None, "reason": note}
        if measure == "drift":
            result["max_relative_drift"] = float(np.abs(total - total[0]).max() / scale) \
                if scale else 0.0
        if "external_work" in history.columns:
            work = np.asarray(history.column("external_work"))
            result["external_work_final"] = float(work[-1])
            if measure == "balance":
                imbalance = np.abs(total - total[0] - work).max()
                result["max_relative_imbalance"] = float(imbalance / scale) if scale else 0.0
        return result

    def exact_column(self):
        """The u-p column of the scene's parameters (a dry scene: alpha = 0)."""
        top = next(load for load in self.scene["loads"] if load["side"] == "top")
        poro = self.poro
        alpha, S, mobility = (0.0, 1.0, 0.0) if poro is None else \
            (poro.biot, poro.storage, poro.mobility)
        return consolidation.Column(L=self.scene["domain"]["height"],
                                    E_c=self.material.constrained_modulus, alpha=alpha, S=S,
                                    rho=self.material.rho, mobility=mobility,
                                    P_s=-top["value"][1])

    def probe_height(self, name):
        """y of the material point a probe reads (the exact solution is taken there)."""
        y = next(p["at"][1] for p in self.scene["probes"] if p["name"] == name)
        j = min(max(int(np.floor(y / self.grid.dx)), 0), self.grid.ny - 1)
        return (j + 0.5) * self.grid.dx

    def consolidation_errors(self, spec, history):
        """Relative L2 and max errors of u_top and p_bottom over the run (t > 0), keeping
        the exact curves for the figure."""
        column = self.exact_column()
        times = np.asarray(history.column("time"))
        later = times > 0.0
        self.exact_curves = (times[later], {})
        errors = {}
        for key, name, solution in (("u_top", spec["displacement_probe"], column.u),
                                    ("p_bottom", spec["pressure_probe"], column.p)):
            height = self.probe_height(name)
            reference = solution(height, times[later], method=spec["inversion"])
            self.exact_curves[1][name] = reference
            difference = np.asarray(history.column(name))[later] - reference
            errors[key] = {"probe": name, "height": height,
                           "abs_l2": float(np.linalg.norm(difference) / np.sqrt(difference.size)),
                           "abs_max": float(np.abs(difference).max())}
            if np.abs(reference).max() > 0.0:  # an uncoupled column has p = 0: no relative error
                errors[key]["rel_l2"] = float(np.linalg.norm(difference) / np.linalg.norm(reference))
                errors[key]["rel_max"] = float(np.abs(difference).max() / np.abs(reference).max())
        return errors

    def plot(self, outdir, history):
        probes = self.scene["probes"]
        times = history.column("time")
        if probes:
            series = {p["name"]: history.column(p["name"]) for p in probes}
            plots.plot_probes(os.path.join(outdir, "probes.png"), times, probes, series,
                              f"{self.scene['name']}: probes")
        if self.exact_curves is not None:
            exact_times, exact = self.exact_curves
            plots.plot_against_exact(os.path.join(outdir, "consolidation.png"), times,
                                     {name: history.column(name) for name in exact},
                                     exact_times, exact, self.scene["name"])
        if self.crack is not None:
            self.plot_fracture(outdir, history)
        if self.scene["output"]["energy"]:
            plots.plot_energy(os.path.join(outdir, "energy.png"), times,
                              history.column("kinetic_energy"), history.column("strain_energy"))


    def plot_fracture(self, outdir, history):
        """Damage and pressure maps at the output times (Figs. 6.1-6.5) and the crack length
        against time with the forerunning events (Fig. 6.6, one case)."""
        tracker = self.crack.tracker
        times, lengths = tracker.lengths()
        fracture_plots.plot_crack_lengths(
            os.path.join(outdir, "crack_length.png"),
            [{"label": self.scene["name"], "times": times, "lengths": lengths,
              "events": tracker.events(), "marks": self.scene["output"]["times"]}])
        h5 = os.path.join(outdir, "fields.h5")
        if not self.scene["output"]["times"]:
            return
        x = (np.arange(self.grid.nx) + 0.5) * self.grid.dx
        y = (np.arange(self.grid.ny) + 0.5) * self.grid.dx
        output_times = list(read_times(h5))
        out = self.scene["output"]
        for name, label, cmap, limits in (("damage", "damage", "viridis", (0.0, 1.0)),
                                          ("pressure", "pore pressure [Pa]", "coolwarm",
                                           (None, None))):
            wanted = out[f"{name}_map_times"] or output_times
            if name in out["fields"]:
                # outputs fall on whole steps: take the written time nearest each wanted one
                nearest = sorted({int(np.argmin(np.abs(np.subtract(output_times, w))))
                                  for w in wanted})
                maps = {output_times[k]: read_field(h5, name, k) for k in nearest}
                fracture_plots.plot_field_maps(os.path.join(outdir, f"{name}_maps.png"), x, y,
                                               maps, label, cmap, *limits)


def memory_use(comm, points):
    """Peak resident memory summed over ranks, and per material point."""
    import resource
    peak = comm.allreduce(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)
    return {"peak_rss_bytes": peak, "bytes_per_point": peak / points}


def read_times(path):
    import h5py
    with h5py.File(path, "r") as f:
        return f["times"][()]


def describe_results(results):
    """One line per scene-defined result, for the end of a run."""
    lines = []
    if "wave_speed" in results:
        w = results["wave_speed"]
        lines.append(f"wave speed {w['measured']:.6g} m/s, expected {w['expected']:.6g} m/s "
                     f"({100 * w['relative_error']:+.2f} %)")
    for key, e in results.get("error", {}).items():
        if "rel_l2" in e:
            lines.append(f"error of {key} against the exact solution: relative L2 "
                         f"{e['rel_l2']:.3e}, relative max {e['rel_max']:.3e}")
        else:
            lines.append(f"error of {key} against the exact solution (which is 0): RMS "
                         f"{e['abs_l2']:.3e}, max {e['abs_max']:.3e}")
    if "crack_length_final" in results:
        events = results["forerunning_events"]
        lines.append(f"crack length {results['crack_length_final']:.4g} m (half model), "
                     f"{len(events)} forerunning event(s)"
                     + "".join(f"; at {e['time']:.4g} s, {e['distance_ahead']:.4g} m ahead"
                               for e in events))
    if "energy" in results:
        e = results["energy"]
        if e["measure"] == "drift":
            lines.append(f"energy: max relative drift {e['max_relative_drift']:.3e}")
        elif e["measure"] == "balance":
            lines.append(f"energy balance: max |E - E(0) - W_ext| / max |E| = "
                         f"{e['max_relative_imbalance']:.3e} (W_ext = "
                         f"{e['external_work_final']:.4g} J/m at the end)")
        else:
            lines.append(f"energy: no drift or balance ({e['reason']})")
    return lines


class CrackGauge:
    """The crack along its line: per-column broken share of the bonds across it (reduced
    over ranks), fed to a CrackTracker that finds the tip and forerunning events."""

    def __init__(self, run):
        self.run = run
        grid, family = run.grid, run.family
        frac = run.scene["fracture"]
        self.crossing, midpoint = fracture.crossing_masks(grid, family, crack_line(frac))
        self.columns = np.clip(np.floor(midpoint / grid.dx).astype(int), 0, grid.nx - 1)
        self.tracker = CrackTracker(grid.dx, threshold=frac["crack_threshold"])

    def broken_fraction(self):
        run = self.run
        broken, total = fracture.broken_fraction_by_column(
            run.solid.vol, run.family, run.grid.owned, run.solid.intact, self.crossing,
            self.columns, run.grid.nx)
        broken, total = run.comm.allreduce(broken), run.comm.allreduce(total)
        return np.divide(broken, total, out=np.zeros_like(total), where=total > 0)

    def measure(self, t):
        """[crack length, bonds broken so far] at time t, after updating the tracker."""
        self.tracker.update(t, self.broken_fraction())
        times, lengths = self.tracker.lengths()
        broken = self.run.comm.allreduce(self.run.solid.broken_total)
        return [lengths[-1], broken]


class OutputSink:
    """What an observation does: a history row (probes, energies) and field output."""

    def __init__(self, run, outdir, resumed=None):
        """``resumed``: continue the history and field files of a restarted run."""
        self.run = run
        comm, grid = run.comm, run.grid
        columns = list(run.probes.names)
        self.energy = run.scene["output"]["energy"]
        if self.energy:
            columns += ["kinetic_energy", "strain_energy"]
        self.external_work = run.tracks_external_work()
        if self.external_work:
            columns += ["external_work"]
        if run.crack is not None:
            columns += ["crack_length", "broken_bonds"]
        self.flow_solver = run.flow.solver if run.poro is not None else None
        if self.flow_solver is not None:
            columns += ["flow_iterations"]   # KSP iterations of the step before the row
        self.history = History(comm, os.path.join(outdir, "history.csv"), columns,
                               rows=resumed["history"] if resumed else ())
        self.field_names = run.scene["output"]["fields"]
        self.writer = None
        if run.scene["output"]["times"]:
            self.writer = FieldWriter(comm, os.path.join(outdir, "fields.h5"), grid.nx,
                                      grid.ny, grid.dx, (0.0, 0.0), grid.ownership,
                                      keep_outputs=resumed["outputs"] if resumed else None)

    def local_external_work(self, snapshot):
        """This rank's work of the loads up to t_n, J/m: sum V b . u^n (every load acts from
        t = 0 and u^0 = 0; with b constant in time the scheme's energy obeys
        E^n - E^0 = this exactly for a linear body)."""
        run = self.run
        b = run.loads.body_force(snapshot.t)
        u = snapshot.field("displacement")
        return float(np.vdot(b, u)) * run.grid.dx * run.grid.dx

    @property
    def outputs(self):
        """Field outputs written so far."""
        return 0 if self.writer is None else self.writer.outputs

    def observe(self, snapshot, kinds):
        run = self.run
        if "history" in kinds:
            with run.stages("History"):
                values = list(run.probes.sample(snapshot))
                if self.energy:
                    local = list(snapshot.local_energies())
                    if self.external_work:
                        local.append(self.local_external_work(snapshot))
                    values += list(run.comm.allreduce(np.array(local)))
                if run.crack is not None:
                    values += run.crack.measure(snapshot.t)
                if self.flow_solver is not None:
                    values.append(self.flow_solver.iterations)
                self.history.record(snapshot.t, values)
        if "fields" in kinds and self.writer is not None:
            with run.stages("Output"):
                self.writer.write(snapshot.t, snapshot.fields(self.field_names))

    def close(self):
        self.history.close()
        if self.writer is not None:
            self.writer.close()


class PatchTestRun:
    """Homogeneous strains imposed on the grid: dilatation and energy density at interior
    points against tr(eps) and the classical plane-strain energy density."""

    def __init__(self, scene, comm):
        self.scene, self.comm = scene, comm
        self.grid, self.family, self.solid = build_solid(scene, comm)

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
                "dilatation_max_relative_error": self.comm.allreduce(theta_err, op=MPI.MAX),
                "energy_density_max_relative_error": self.comm.allreduce(W_err, op=MPI.MAX),
                "interior_points": self.comm.allreduce(int(mask.sum()))}

    def run(self, outdir, restart=False):
        if restart:
            raise SceneError("--restart: a patch test has no steps to continue; run it again")
        wall = time.perf_counter()
        write_scene_copy(self.comm, outdir, self.scene)
        results = {name: self.evaluate(strain)
                   for name, strain in self.scene["patch_test"]["strains"].items()}
        summary = base_summary(self.scene, self.comm, self.grid, self.family)
        summary.update({"status": "done", "steps": 0, "wall_time": time.perf_counter() - wall,
                        "results": {"patch_test": results}})
        write_summary(self.comm, os.path.join(outdir, "summary.json"), summary)
        if self.comm.rank == 0:
            for name, r in results.items():
                print(f"{name:>10s}: dilatation error {r['dilatation_max_relative_error']:.2e}, "
                      f"energy density error {r['energy_density_max_relative_error']:.2e} "
                      f"({r['interior_points']} interior points)")
        return summary
