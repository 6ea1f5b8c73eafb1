"""A built dynamic run (``pdflow.build``) and how it runs: continue from a checkpoint if
asked, step to the end with its observers recording, write the summary and the figures.

``Simulation.run(outdir)`` reads top to bottom: restore, start, step, summarise, plot.
"""

import json
import os
import resource
import time

from pdflow import __version__, parallel
from pdflow.errors import PdflowError
from pdflow.io import checkpoint
from pdflow.io.history import write_summary
from pdflow.observers import Recorder
from pdflow.peridynamics import kernels
from pdflow.scene import dump_scene
from pdflow.scene.definition import DT_AUTO_FRACTION
from pdflow.stepper import Interrupted, Stepper

SUMMARY = "summary.json"


class Simulation:
    """The parts ``build`` made for a dynamic scene; ``run`` steps them and writes the
    results. ``fields``: the fields written at output times (none: no fields.h5)."""

    def __init__(self, scene, comm, grid, family, model, dt, bound, health, observers,
                 fields, stages, initial_velocity=None):
        self.scene, self.comm, self.grid, self.family = scene, comm, grid, family
        self.model, self.dt, self.bound, self.health = model, dt, bound, health
        self.observers, self.fields, self.stages = observers, fields, stages
        self.initial_velocity = initial_velocity
        self.restarted_from = None

    def say(self, text):
        if parallel.on_root(self.comm):
            print(text, flush=True)

    def run(self, outdir, restart=False):
        """Step the scene and write its outputs to ``outdir``; ``restart``: continue from
        ``outdir``'s checkpoint, appending to its outputs (a finished run is left as it is)."""
        if restart and self.finished(outdir):
            self.say(f"{outdir}: this run has finished (summary.json, status done): nothing "
                     f"to continue")
            return read_summary(outdir)
        if not restart:
            make_outdir(self.comm, outdir)
        resumed = self.restore(outdir) if restart else None
        for observer in self.observers:
            observer.start(self.say)
        self.say(self.bound.describe(self.dt)
                 + (f" (time.dt = auto: {DT_AUTO_FRACTION} of dt_crit)"
                    if self.scene["time"]["dt"] == "auto" else ""))
        out = self.scene["output"]
        stepper = Stepper(self.comm, self.model, self.scene["time"]["t_end"], out["times"],
                          out["history_every"], out["check_every"], out["progress_every"],
                          self.health, out["checkpoint_every"])
        write_scene_copy(self.comm, outdir, self.scene)
        recorder = Recorder(self.comm, self.grid, outdir, self.observers, self.fields,
                            self.stages, resumed)
        wall, status, failure = time.perf_counter(), "error", None
        try:
            steps = stepper.run(recorder, lambda: self.write_checkpoint(outdir, recorder),
                                self.initial_velocity)
            status = "done"
        except PdflowError as err:
            status = "interrupted" if isinstance(err, Interrupted) else "unstable"
            failure = err.failure()
            raise
        finally:
            wall = time.perf_counter() - wall
            recorder.close()
            summary = self.summary(recorder.history, status, wall, failure)
            write_summary(self.comm, os.path.join(outdir, SUMMARY), summary)
        if parallel.on_root(self.comm):
            for observer in self.observers:
                observer.plot(outdir, recorder.history)
            remove_checkpoint(outdir)       # it belongs to a run that is now complete
        self.say(f"{steps} steps in {wall:.2f} s; results in {outdir}")
        for observer in self.observers:
            for line in observer.describe(summary["results"]):
                self.say(line)
        for line in summary["warnings"]:
            self.say(f"warning: {line}")
        return summary

    # -- summary ---------------------------------------------------------------------------

    def summary(self, history, status, wall, failure):
        summary = base_summary(self.scene, self.comm, self.grid, self.family)
        summary.update({
            "status": status,
            "steps": self.model.step_index,
            "time_reached": self.model.t,
            "restarted_from": self.restarted_from,
            "dt": self.dt,
            "stable_step": {"dt_critical": self.bound.dt_critical,
                            "paper_delta_over_c": self.bound.paper_bound,
                            "stiffness": self.bound.stiffness,
                            "dt_over_dt_critical": self.dt / self.bound.dt_critical},
            "wall_time": wall,
            "time_per_stage": self.stages.slowest_rank_totals(self.comm),
            "memory": memory_use(self.comm, self.grid.points),
            "health": self.health.summary(),
        })
        for observer in self.observers:
            summary.update(observer.entries())
        results = {}
        if status == "done":
            for observer in self.observers:
                results.update(observer.results(history))
        summary["results"] = results
        summary["warnings"] = [line for observer in self.observers
                               for line in (observer.warnings(results) if results else [])]
        if failure is not None:
            summary["failure"] = failure
        return summary

    def finished(self, outdir):
        """Whether ``outdir`` holds this scene's run, finished."""
        path = os.path.join(outdir, SUMMARY)
        done = False
        if parallel.on_root(self.comm) and os.path.exists(path):
            summary = read_summary(outdir)
            done = summary.get("status") == "done" and \
                summary.get("scene_sha256") == checkpoint.scene_hash(self.scene)
        return parallel.from_rank(self.comm, done, 0)

    # -- checkpoints -----------------------------------------------------------------------

    def checkpoint_state(self):
        """The model's arrays and the health check's, by checkpoint group and name."""
        state = self.model.state()
        arrays, _ = self.health.state(self.model)
        state["nodes"].update(arrays)
        return state

    def write_checkpoint(self, outdir, recorder):
        """The state at the end of the current step, with the outputs so far (collective)."""
        path = os.path.join(outdir, checkpoint.FILE_NAME)
        model = self.model
        _, health_scalars = self.health.state(model)
        states = {o.name: o.state() for o in self.observers}      # collective
        observer_states = {name: state for name, state in states.items() if state is not None}
        attrs = {"step": model.step_index, "time": model.t, "outputs": recorder.outputs,
                 "broken_bonds": parallel.total(self.comm, model.solid.broken_total),
                 "health": json.dumps(health_scalars), "observers": json.dumps(observer_states)}
        with self.stages("Checkpoint"):
            checkpoint.write(self.comm, path, self.scene, self.grid, self.checkpoint_state(),
                             recorder.history.columns, recorder.history.rows, **attrs)
        model.checkpointed()
        return path

    def restore(self, outdir):
        """Read ``outdir``'s checkpoint into the freshly built run (SceneError, exit 2, if
        it is of another scene); what the outputs need to continue from it."""
        path = os.path.join(outdir, checkpoint.FILE_NAME)
        state = self.checkpoint_state()
        attrs, history = checkpoint.read(self.comm, path, self.scene, self.grid, state)
        model = self.model
        model.resume(int(attrs["step"]))
        # a count reduced over ranks wherever it is used: rank 0 carries it all
        model.solid.broken_total = int(attrs["broken_bonds"]) if self.comm.rank == 0 else 0
        states = json.loads(attrs["observers"])
        for observer in self.observers:
            if observer.name in states:
                observer.restore(states[observer.name])
        self.health.resume(model, state["nodes"], json.loads(attrs["health"]))
        self.restarted_from = {"step": model.step_index, "time": model.t,
                               "mpi_size": int(attrs["mpi_size"])}
        self.say(f"continuing from {path}: step {model.step_index}, "
                 f"t = {model.t:.6e} s (written on {int(attrs['mpi_size'])} ranks)")
        return {"outputs": int(attrs["outputs"]), "history": history}


def base_summary(scene, comm, grid, family):
    from petsc4py import PETSc
    return {
        "scene": scene["name"],
        "scene_sha256": checkpoint.scene_hash(scene),
        "pdflow_version": __version__,
        "petsc_version": ".".join(str(v) for v in PETSc.Sys.getVersion()),
        "mpi_size": comm.size,
        "grid": {"nx": grid.nx, "ny": grid.ny, "points": grid.points, "dx": grid.dx,
                 "horizon": family.horizon, "neighbours": family.size,
                 "ghost_width": grid.ghost, "quadrature": family.quadrature,
                 "process_grid": list(grid.da_vector.getProcSizes())},
        "pd_kernel": (f"compiled ({kernels.osb_fast.instruction_set()} code)"
                      if kernels.available() else "numpy reference"),
        "parameters": scene,
    }


def make_outdir(comm, outdir):
    """The output folder, made by rank 0 before any rank writes into it."""
    if parallel.on_root(comm):
        os.makedirs(outdir, exist_ok=True)
    comm.Barrier()


def write_scene_copy(comm, outdir, scene):
    """The resolved scene as run (scene.yaml), which ``run`` takes as it is."""
    if parallel.on_root(comm):
        with open(os.path.join(outdir, "scene.yaml"), "w", encoding="utf-8") as f:
            f.write(dump_scene(scene))


def memory_use(comm, points):
    """Peak resident memory summed over ranks, and per material point."""
    peak = parallel.total(comm, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)
    return {"peak_rss_bytes": peak, "bytes_per_point": peak / points}


def read_summary(outdir):
    with open(os.path.join(outdir, SUMMARY), encoding="utf-8") as f:
        return json.load(f)


def remove_checkpoint(outdir):
    path = os.path.join(outdir, checkpoint.FILE_NAME)
    if os.path.exists(path):
        os.remove(path)
