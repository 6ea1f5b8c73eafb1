"""The TS-style loop: advance the model, observe it at history and output steps, check it
for NaN/Inf and blow-up, write checkpoints, stop cleanly on a signal, and report progress.

The stepper owns the schedule, not the physics: any model with ``start``, ``advance``,
``observe_now`` and a ``t`` / ``step_index`` can be stepped. What an observation does
(probes, history row, field output) is the sink's business, and what a checkpoint holds the
``checkpoint`` callable's.
"""

import bisect
import math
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


class GrowthDetector:
    """Blow-up by exponential growth: fires long before |u| or |v| reach their limits.

    What it looks for. An explicit central-difference step above the stable bound
    (omega_max dt > 2) makes the stiffest modes grow with an amplification factor that is
    real and below -1 (lambda + 1/lambda = 2 - (omega dt)^2: lambda = -1.33 at
    omega dt = 2.02, -1.09 at 2.002). Such a mode flips sign every step and grows
    geometrically from round-off. The detector watches the velocity change of each step,
    dv^n = v^{n+1/2} - v^{n-1/2} = dt a^n, through two sums over the nodes,
    g_n = sum |dv^n|^2 and c_n = sum dv^n . dv^{n-1}, and fires when over the last
    ``window`` steps

    - every step flipped the sign: c_n <= ``alternation`` sqrt(g_n g_{n-1});
    - every step grew g by at least (1 + ``growth``) (k / (k - 1))^``power``, k the steps
      since the last onset (step 0, or a load or source switching on): faster than a power
      law t^p, p <= ``power``, started at the onset, which is how a run starting from rest
      legitimately grows (a kick or a force ramp gives g ~ t^2);
    - the growth did not slow down: the mean of ln(g_n / g_{n-1}) over the second half of
      the window is at least that over the first half. A sum of growing exponentials is
      log-convex, so it passes; a power law, a zero crossing or the rise of a beat between
      two near-Nyquist modes is log-concave (its rate ~ p / k falls), so it does not.

    A fast blow-up (g x ``fast`` or more) is called after half the window.

    Why dv: resolved motion has |dv| ~ omega dt |v| << |v|, the unstable mode
    |dv| = (1 + |lambda|) |v|, so the mode stands out in g long before it shows in v or u.
    Why not an energy balance: the energy central differences conserve,
    E = 1/2 v^{n-1/2} M v^{n+1/2} + U(u^n), obeys E^n - E^0 = W_ext^n exactly for a linear
    body at any dt, above the bound too (the unstable mode's time-centred kinetic energy is
    negative and cancels its growing strain energy), and a positive-definite energy needs
    the strain energy, a second bond pass a step. Nor max|v| against a physical scale: that
    scale (load, kick, injection, fracture) is the scene's and not known in general. All
    three tests are ratios, so the thresholds are scene-relative by construction. Measured
    (README, tests/test_health.py): no step of the built-in scenes, of a free body or of the
    saturated column at 0.99-1.0 dt_crit passes even the first two tests; at 1.01 dt_crit the
    elastic wave stops at step 150 (|v| passes c_p at step 250), the saturated column at
    1.1 dt_crit at step 880 (|v| passes its limit at 1517).

    Cost: three dot products over the owned velocities a step (no array written, no copy),
    their sums carried by the one reduction the stepper makes every step anyway (for the
    stop signals). The decision, taken on the reduced sums, is carried to every rank by the
    next step's reduction, so all ranks stop together, one step after it.
    """

    def __init__(self, window=12, growth=0.01, power=4, alternation=-0.5, fast=1.0e3,
                 onsets=()):
        if window < 4 or window % 4:
            raise ValueError("window: a multiple of 4 steps")
        self.window, self.growth, self.power, self.fast = window, growth, power, fast
        self.span = window
        self.alternation = alternation
        self.onsets = sorted({0, *(int(s) for s in onsets)})
        self.previous = None
        self.rates = []             # ln(g_n / g_{n-1}) of the steps that passed, in a row
        self.longest = 0

    def last_onset(self, step):
        return self.onsets[bisect.bisect_right(self.onsets, step) - 1]

    def forget(self):
        """No velocity change before the next one (start, restart)."""
        self.previous = None
        self.rates = []

    def update(self, step, g, c):
        """Feed the reduced sums of step ``step``; True when the growth is exponential."""
        previous, self.previous = self.previous, g
        k = step - self.last_onset(step)
        if previous is None or not (previous > 0.0 and g > 0.0) or k < 2:
            self.rates = []
            return False
        rate = math.log(g / previous)
        needed = math.log1p(self.growth) + self.power * math.log(k / (k - 1.0))
        if rate >= needed and c <= self.alternation * math.sqrt(g * previous):
            self.rates.append(rate)
            self.longest = max(self.longest, len(self.rates))
        else:
            self.rates = []
            return False
        n = min(len(self.rates), self.window) // 2 * 2
        recent = self.rates[-n:]
        if n < self.window and not (n >= self.window // 2 and
                                    math.fsum(recent) >= math.log(self.fast)):
            return False
        self.span = n
        return math.fsum(recent[n // 2:]) >= math.fsum(recent[:n // 2])

    def describe(self):
        """What grew, for the diagnosis."""
        n = self.span
        total = math.fsum(self.rates[-n:])
        return (f"growing exponentially (growth detector: the velocity change of a step, dt a, "
                f"flipped sign at each of the last {n} steps while its sum of squares grew "
                f"x{math.exp(total):.3g}, x{math.exp(total / n):.3g} a step, without slowing "
                f"down: the mark of a time step above the stable bound)")

    def summary(self):
        return {"window": self.window, "growth_per_step": self.growth, "power": self.power,
                "alternation": self.alternation, "fast_growth": self.fast,
                "longest_run_of_growing_steps": self.longest}


# sum |dv|^2 below this fraction of sum |v|^2 is round-off of the dot products (or a
# steady motion): no growth is read from it
GROWTH_FLOOR = 1.0e-10


def default_fields(model):
    """The fields of a solid model, in the order a step makes them."""
    return {"velocity": model.v_half, "displacement": model.displacement()}


class HealthCheck:
    """NaN/Inf and blow-up detection with a diagnosis: step, time, field, worst node.

    Every step (``step_sums``, reduced by the stepper along with its stop-signal reduction,
    then ``after_step``): the ``GrowthDetector``'s sums of the velocity change, which are
    not finite as soon as the velocity is not; since a staggered step feeds the pressure it
    solves into the same step's force, a NaN/Inf in the pressure, the velocity or the force
    is caught at the step it appears, and the full check then says where. Every
    ``check_every`` steps, at outputs, checkpoints and the end (``check``): every field
    node by node against its limit, one reduction for all fields. ``fields(model)`` gives
    the fields in the order a step computes them (the pressure first in a staggered step)
    and the diagnosis names the first bad one and lists the others, so NaN injected in the
    pressure is reported as pressure, not as the velocity it then spoils.
    """

    def __init__(self, comm, grid, limits, fields=default_fields, growth=None):
        self.comm, self.grid, self.limits = comm, grid, limits
        self.fields = fields
        self.growth = growth
        self.copy_velocity = False  # keep copies of v, not references (in-place models)
        self.pending = 0.0          # the growth detector fired here last step
        self.v1 = self.v2 = None

    def summary(self):
        """The limits and the growth detector's settings and closest approach."""
        return {"limits": dict(self.limits),
                "growth_detector": None if self.growth is None else self.growth.summary()}

    # -- every step ----------------------------------------------------------------------

    def begin(self, model):
        """Start (or restart) watching ``model`` at its current step."""
        self.v1, self.v2 = self.keep(self.fields(model)["velocity"]), None
        self.s11 = float(np.vdot(self.v1, self.v1))
        self.s12 = 0.0
        self.pending = 0.0
        if self.growth is not None:
            self.growth.forget()

    def keep(self, v):
        """The model makes a new velocity array each step (explicit.CentralDifference
        .advance), so holding the last two costs no copy; a model that updates it in place
        is noticed (the arrays overlap) and copies are kept from then on."""
        return np.array(v, copy=True) if self.copy_velocity else v

    def step_sums(self, model):
        """This rank's part of [g, c, |v|^2, fired]: with dv = v^{n+1/2} - v^{n-1/2},
        g = sum |dv|^2 and c = sum dv . dv_previous (0 without a previous one), the sum of
        |v|^2, and whether the growth detector fired last step; the stepper adds them over
        ranks. From dot products of the last three velocities (three passes over v, no
        array written): g and c are then accurate to ~1e-15 sum |v|^2, and ``after_step``
        ignores a g below GROWTH_FLOOR sum |v|^2."""
        v = self.fields(model)["velocity"]
        if any(w is not None and np.may_share_memory(v, w) for w in (self.v1, self.v2)):
            self.copy_velocity = True
            pending = self.pending
            self.begin(model)
            self.pending = pending
            return np.array([0.0, 0.0, self.s11, pending])
        s00 = float(np.vdot(v, v))
        s01 = float(np.vdot(v, self.v1))
        g = s00 - 2.0 * s01 + self.s11
        c = 0.0
        if self.v2 is not None:
            c = s01 - float(np.vdot(v, self.v2)) - self.s11 + self.s12
        self.v1, self.v2 = self.keep(v), self.v1
        self.s11, self.s12 = s00, s01
        return np.array([g, c, s00, self.pending])

    def after_step(self, step, t, totals, model):
        """Act on the reduced ``step_sums`` (every rank gets the same totals)."""
        g, c, vv, pending = totals
        if not (math.isfinite(g) and math.isfinite(c) and math.isfinite(vv)):
            self.check(step, t, self.fields(model))
            raise InstabilityError(         # every value finite, their sum of squares not
                f"numerical instability at step {step}, t = {t:.6e} s: velocity: its sum of "
                f"squares is not finite")
        if pending > 0.0:
            self.growth_diagnosis(step, t, model)
        if self.growth is not None and self.v2 is not None:
            self.pending = float(self.growth.update(step, g if g > GROWTH_FLOOR * vv else 0.0,
                                                    c))

    def finish(self, step, t, model):
        """A growth detection on the last step, which no later step reduction carries."""
        if self.comm.allreduce(self.pending, op=MPI.MAX) > 0.0:
            self.growth_diagnosis(step, t, model)

    def growth_diagnosis(self, step, t, model):
        dv = self.v1 - self.v2
        worst, gi, gj = self.worst_node(np.linalg.norm(dv, axis=-1))
        vmax = self.comm.allreduce(float(np.linalg.norm(self.v1, axis=-1).max(initial=0.0)),
                                   op=MPI.MAX)
        raise InstabilityError(
            f"numerical instability at step {step}, t = {t:.6e} s: velocity is "
            f"{self.growth.describe()} at node {self.where(gi, gj)}; max |v| = {vmax:.3e} m/s "
            f"(limit {self.limits.get('velocity', np.inf):.3e} m/s)")

    # -- every check_every steps ---------------------------------------------------------

    def check(self, step, t, fields):
        """Every field node by node: NaN/Inf, or beyond its limit; the first bad field (in
        the order of ``fields``) is diagnosed at its worst node, the others are named."""
        bad = [not self.within(values, self.limits.get(name, np.inf))
               for name, values in fields.items()]
        local = np.array(bad, dtype=np.int32)
        anywhere = np.empty_like(local)
        self.comm.Allreduce(local, anywhere, op=MPI.MAX)
        if not anywhere.any():
            return
        names = [name for name, b in zip(fields, anywhere) if b]
        name = names[0]
        values, limit = fields[name], self.limits.get(name, np.inf)
        magnitude = np.abs(values) if values.ndim == 2 else np.linalg.norm(values, axis=-1)
        worst, gi, gj = self.worst_node(np.where(np.isfinite(magnitude), magnitude, np.inf))
        what = "not finite" if not np.isfinite(worst) else \
            f"{worst:.3e} beyond the limit {limit:.3e}"
        also = f"; also bad: {', '.join(names[1:])}" if len(names) > 1 else ""
        raise InstabilityError(
            f"numerical instability at step {step}, t = {t:.6e} s: {name} is {what} at node "
            f"{self.where(gi, gj)}{also}")

    @staticmethod
    def within(values, limit):
        """Whether every value is finite with magnitude <= limit. From the largest square
        (vector fields, [j, i, c]) or the largest and smallest value (scalar fields): one
        array of 8 bytes a point at most, not the magnitudes (NaN fails every comparison,
        so it is never within)."""
        if values.size == 0:
            return True
        if values.ndim == 2:
            return bool(max(values.max(), -values.min()) <= limit)
        return bool(np.einsum("...c,...c->...", values, values).max() <= limit * limit)

    def worst_node(self, score):
        """(value, i, j) of the largest score over all ranks (collective)."""
        if score.size:
            k = int(np.argmax(score))
            j, i = np.unravel_index(k, score.shape)
            local = (float(score.flat[k]), self.grid.xs + int(i), self.grid.ys + int(j))
        else:
            local = (-np.inf, -1, -1)
        return max(self.comm.allgather(local))

    def where(self, gi, gj):
        x, y = (gi + 0.5) * self.grid.dx, (gj + 0.5) * self.grid.dx
        return f"(i={gi}, j={gj}), x = {x:.6g} m, y = {y:.6g} m"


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
        self.health.begin(model)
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
        self.health.finish(model.step_index, model.t, model)
        final = self.kinds_at(self.n_steps)
        model.observe_now(lambda snap: sink.observe(snap, final))
        self.progress.update(model.step_index, model.t, force=True)
        return self.n_steps

    def end_step(self, stop, checkpoint):
        """One reduction a step: whether any rank got a stop signal, with the health sums
        (``HealthCheck.step_sums``) riding along. Then the health verdict on them, and a
        checkpoint when due or on a signal, after which the signal stops the run."""
        model = self.model
        flags = [float(stop.signal == s) for s in STOP_SIGNALS]
        local = np.concatenate((flags, self.health.step_sums(model)))
        total = np.empty_like(local)
        self.comm.Allreduce(local, total, op=MPI.SUM)
        # the largest signal number any rank got, as a MAX reduction of stop.signal would give
        signum = max((s for s, n in zip(STOP_SIGNALS, total) if n > 0), default=0)
        step = model.step_index
        self.health.after_step(step, model.t, total[len(flags):], model)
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
        self.health.check(model.step_index, model.t, self.health.fields(model))
