"""The TS-style loop: advance the model, observe it at history and output steps, check it
for NaN/Inf and blow-up, write checkpoints, stop cleanly on a signal, and report progress.

The stepper owns the schedule, not the physics: any model with ``start``, ``advance``,
``observe_now`` and a ``t`` / ``step_index`` can be stepped. What an observation does
(probes, history row, field output) is the sink's business, and what a checkpoint holds the
``checkpoint`` callable's.
"""

import signal
import sys
import time

import numpy as np
from mpi4py import MPI

from pdflow.errors import InstabilityError, PdflowError

# SIGTERM and SIGINT stop a run (a batch system's srun or scancel sends them to every rank);
# SIGUSR1 too, for mpirun: Open MPI's mpirun forwards SIGUSR1 as it is and passes the exit
# code on, whereas on SIGTERM or SIGINT it sends the ranks SIGTERM, SIGKILL
# odls_base_sigkill_timeout (1 s) later, and exits 1 whatever they did.
STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGUSR1)


class Interrupted(PdflowError):
    """A stop signal ended the run at the end of a step, after writing a checkpoint."""

    exit_code = 4


class StopRequest:
    """While active, the stop signals only note that they came: the stepper acts on them at
    the end of a step, where the state is whole and all ranks can agree."""

    def __init__(self):
        self.signal = 0

    def __enter__(self):
        self.previous = {s: signal.signal(s, self.note) for s in STOP_SIGNALS}
        return self

    def note(self, signum, frame):
        self.signal = signum

    def __exit__(self, *exc_info):
        for s, handler in self.previous.items():
            signal.signal(s, handler)


def steps_for(t_end, dt):
    """Number of steps of size dt that reach t_end (to a relative 1e-9)."""
    return int(np.floor(t_end / dt * (1.0 + 1e-9)))


class ProgressLine:
    """'step n/N  t = ...  steps/s  ETA' on rank 0, every ``every`` seconds of wall time."""

    def __init__(self, comm, n_steps, every, first_step=0, stream=sys.stdout):
        self.enabled = comm.rank == 0
        self.n_steps, self.every, self.stream = n_steps, every, stream
        self.first_step = first_step
        self.start = self.last = time.perf_counter()

    def update(self, step, t, force=False):
        now = time.perf_counter()
        if not self.enabled or (now - self.last < self.every and not force):
            return
        self.last = now
        rate = (step - self.first_step) / max(now - self.start, 1e-12)
        eta = (self.n_steps - step) / rate if rate > 0 else float("inf")
        print(f"step {step:>8d}/{self.n_steps}  t = {t:.4e} s  {rate:8.1f} steps/s  "
              f"ETA {eta:7.1f} s", file=self.stream, flush=True)


class HealthCheck:
    """NaN/Inf and blow-up detection with a diagnosis: step, time, field, worst node."""

    def __init__(self, comm, grid, limits):
        self.comm, self.grid, self.limits = comm, grid, limits

    def check(self, step, t, fields):
        for name, values in fields.items():
            self.check_field(step, t, name, values, self.limits.get(name, np.inf))

    def check_field(self, step, t, name, values, limit):
        magnitude = np.abs(values) if values.ndim == 2 else np.linalg.norm(values, axis=-1)
        bad = ~np.isfinite(magnitude) | (magnitude > limit)
        if not self.comm.allreduce(bool(bad.any()), op=MPI.LOR):
            return
        score = np.where(np.isfinite(magnitude), magnitude, np.inf)
        k = int(np.argmax(score))
        j, i = np.unravel_index(k, score.shape)
        local = (float(score.flat[k]), self.grid.xs + int(i), self.grid.ys + int(j))
        worst, gi, gj = max(self.comm.allgather(local))
        what = "not finite" if not np.isfinite(worst) else f"{worst:.3e} beyond the limit {limit:.3e}"
        x, y = (gi + 0.5) * self.grid.dx, (gj + 0.5) * self.grid.dx
        raise InstabilityError(
            f"numerical instability at step {step}, t = {t:.6e} s: {name} is {what} at node "
            f"(i={gi}, j={gj}), x = {x:.6g} m, y = {y:.6g} m")


class Stepper:
    """Advance ``model`` to t_end, calling ``sink.observe(snapshot, kinds)`` on schedule and
    ``checkpoint()`` every ``checkpoint_every`` steps (0: never) and on a stop signal."""

    def __init__(self, comm, model, t_end, output_times, history_every, check_every,
                 progress_every, health, checkpoint_every=0):
        self.comm, self.model = comm, model
        self.n_steps = steps_for(t_end, model.dt)
        self.output_steps = {min(int(round(t / model.dt)), self.n_steps) for t in output_times}
        self.history_every, self.check_every = history_every, check_every
        self.checkpoint_every = checkpoint_every
        self.progress_every = progress_every
        self.health = health

    def kinds_at(self, step):
        kinds = set()
        if step % self.history_every == 0 or step == self.n_steps:
            kinds.add("history")
        if step in self.output_steps:
            kinds.add("fields")
        return kinds

    def run(self, sink, checkpoint, initial_velocity=None):
        """Step to the end; ``checkpoint()`` writes the state and returns where. A model
        restored from a checkpoint (step_index > 0: checkpoints follow a step) continues."""
        model = self.model
        if model.step_index == 0:
            model.start(initial_velocity)
        self.progress = ProgressLine(self.comm, self.n_steps, self.progress_every,
                                     first_step=model.step_index)
        with StopRequest() as stop:
            for step in range(model.step_index, self.n_steps):
                kinds = self.kinds_at(step)
                model.advance((lambda snap, k=kinds: sink.observe(snap, k)) if kinds else None)
                if model.step_index % self.check_every == 0 or "fields" in kinds:
                    self.check_health()
                self.progress.update(model.step_index, model.t)
                self.end_step(stop, checkpoint)
        self.check_health()
        final = self.kinds_at(self.n_steps)
        model.observe_now(lambda snap: sink.observe(snap, final))
        self.progress.update(model.step_index, model.t, force=True)
        return self.n_steps

    def end_step(self, stop, checkpoint):
        """Checkpoint when due or when any rank got a stop signal; then stop on the signal."""
        signum = self.comm.allreduce(stop.signal, op=MPI.MAX)
        step = self.model.step_index
        due = self.checkpoint_every > 0 and step % self.checkpoint_every == 0 and \
            step < self.n_steps
        if not (due or signum):
            return
        self.check_health()     # a checkpoint of a blown-up state would be no use
        path = checkpoint()
        if signum:
            raise Interrupted(f"interrupted by {signal.Signals(signum).name} at step {step}, "
                              f"t = {self.model.t:.6e} s; checkpoint written to {path}: "
                              f"continue with run --restart")

    def check_health(self):
        model = self.model
        self.health.check(model.step_index, model.t,
                          {"displacement": model.displacement(), "velocity": model.v_half})
