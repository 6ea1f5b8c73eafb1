"""Running ``python -m pdflow run`` in a subprocess and reading what it wrote.

A verification suite judges pdflow as a user meets it: the command line, its exit code,
and the files of the output folder (summary.json, history.csv, fields.h5). A run that stops
unstable (exit 3) states its diagnosis in summary.json's ``failure``, so nothing here reads
the wording of a message.
"""

import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from pdflow.io.run_output import history_table, read_fields, read_summary

ROOT = Path(__file__).resolve().parents[2]
ERROR_PREFIX = "pdflow: error: "


def environment():
    env = dict(os.environ)
    env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               PYTHONPATH=str(ROOT),
               # numpy's BLAS threads only contend with the other runs on a small machine
               OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    return env


def launcher():
    """The MPI launcher before the rank count: ``PDFLOW_LAUNCH`` (a cluster's "srun -n"),
    else this machine's "mpirun --oversubscribe -n"."""
    return os.environ.get("PDFLOW_LAUNCH", "mpirun --oversubscribe -n").split()


@dataclass
class Run:
    """One ``python -m pdflow run`` and its output folder."""
    args: list
    out: Path
    returncode: int
    stdout: str
    stderr: str
    wall: float

    @property
    def command(self):
        return "python -m pdflow " + " ".join(quote(a) for a in self.args)

    def summary(self):
        """summary.json, or None if the run wrote none (a refused input writes nothing)."""
        return read_summary(self.out) if (self.out / "summary.json").exists() else None

    def failure(self):
        """summary.json's ``failure`` (kind, exit code, message, step, time, field, node...)
        of a run that stopped, or None."""
        summary = self.summary()
        return None if summary is None else summary.get("failure")

    def history(self):
        """history.csv as {column: array}, or {} if none was written."""
        path = self.out / "history.csv"
        history = history_table(path) if path.exists() else {}
        return history if history and len(history["time"]) else {}

    def fields(self):
        """{name: [array per output]} from fields.h5, or {} if none was written."""
        return read_fields(self.out / "fields.h5")

    def stderr_lines(self):
        return [line for line in self.stderr.strip().splitlines() if line.strip()]

    def error_line(self):
        """The line a refused or stopped run prints (the last "pdflow:" line: mpirun adds its
        own after it), else the last line of stderr, or ''."""
        lines = self.stderr_lines()
        ours = [line for line in lines if line.startswith("pdflow:")]
        return (ours or lines or [""])[-1]

    def exit_text(self):
        return "exit 0" if self.returncode == 0 else \
            f"exit {self.returncode}: {self.error_line()[:160]}"


def quote(text):
    text = str(text)
    return f"'{text}'" if any(c in text for c in " {}[],:") else text


def run_pdflow(out, scene, overrides=(), extra=(), timeout=900, ranks=1):
    """Run ``python -m pdflow run SCENE -o OUT --set ...`` in a subprocess (under
    ``mpirun -n ranks`` for more than one rank)."""
    out = Path(out).resolve()
    args = ["run", str(scene), "-o", str(out)]
    for text in overrides:
        args += ["--set", text]
    args += list(extra)
    command = [sys.executable, "-m", "pdflow", *args]
    if ranks > 1:
        command = [*launcher(), str(ranks), *command]
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, timeout=timeout,
                          env=environment(), cwd=ROOT)
    return Run(args, out, done.returncode, done.stdout, done.stderr,
               time.perf_counter() - start)


#: output fields that say only when an observer writes a map, a progress line or a
#: checkpoint, or checks health: a finished run that differs in them alone (and in output
#: times but for the last, which land on the nearest step and do not change it) holds the
#: same solution, history rows and last field output
OBSERVER_ONLY = ("damage_map_times", "pressure_map_times", "progress_every",
                 "checkpoint_every", "check_every")


#: a study's run writes a checkpoint this often (steps), so that a run killed with its
#: session or at a job's wall time continues where it was (``study_run``)
STUDY_CHECKPOINT_EVERY = 2000


def solution_hash(scene):
    """scene_hash of ``scene`` with its OBSERVER_ONLY outputs blanked and its output times
    cut to the last: equal for two scenes whose runs give the same history and last fields."""
    scene = _blanked(scene, OBSERVER_ONLY)
    scene["output"]["times"] = sorted(scene["output"]["times"])[-1:]
    return _hash(scene)


def outputs_hash(scene):
    """scene_hash of ``scene`` but for how often it checkpoints: equal for two scenes whose
    runs give the same outputs (a checkpoint is written beside the run, changing nothing)."""
    return _hash(_blanked(scene, ("checkpoint_every",)))


def _blanked(scene, names):
    import copy
    scene = copy.deepcopy(scene)
    for name in names:
        scene["output"][name] = None
    return scene


def _hash(scene):
    from pdflow.io import checkpoint
    return checkpoint.scene_hash(scene)


def finished_run(out, scene, observers_may_differ=False):
    """The Run of ``out`` if it holds a finished run of the resolved ``scene`` (summary.json
    says done, for the same scene hash, or its scene.yaml read today resolves to the same
    scene: a run written before a field with a default was added), else None: a long study
    reads it again instead of repeating it. With ``observers_may_differ`` a run whose scene
    differs in observer-only outputs (``solution_hash``) is taken too."""
    from pdflow.io import checkpoint
    path = Path(out) / "summary.json"
    if not path.exists():
        return None
    summary = json.loads(path.read_text())
    if summary.get("status") != "done":
        return None
    if summary.get("scene_sha256") != checkpoint.scene_hash(scene):
        today = scene_today(Path(out))
        if today is None:
            return None
        same = solution_hash if observers_may_differ else outputs_hash
        if same(today) != same(scene):
            return None
    return Run([], Path(out), 0, "", "", summary["wall_time"])


def study_run(out, name, overrides=(), ranks=1, observers_may_differ=False,
              timeout=24 * 3600):
    """A study's run of scene ``name`` under ``overrides`` in ``out``: read again if ``out``
    holds it finished (``finished_run``), continued with ``--restart`` if ``out`` holds a
    checkpoint of it (a run killed with its session, a job past its wall time), else made
    afresh; it checkpoints every STUDY_CHECKPOINT_EVERY steps."""
    from pdflow.scene import load_scene
    overrides = list(overrides) + [f"output.checkpoint_every={STUDY_CHECKPOINT_EVERY}"]
    scene = load_scene(name, overrides)
    found = finished_run(out, scene, observers_may_differ)
    if found is not None:
        return found
    resume = checkpoint_of(out) == _hash(scene)
    if not resume:
        (Path(out) / "checkpoint.h5").unlink(missing_ok=True)
    return run_pdflow(out, name, overrides, ["--restart"] if resume else [], timeout, ranks)


def checkpoint_of(out):
    """The scene hash of ``out``'s checkpoint, or None if it has none that reads."""
    import h5py
    try:
        with h5py.File(Path(out) / "checkpoint.h5", "r") as f:
            return str(f.attrs["scene_sha256"])
    except (OSError, KeyError):
        return None


def scene_today(out):
    """The run's scene.yaml loaded with today's fields and defaults (None if it is missing
    or no longer valid)."""
    from pdflow.errors import SceneError
    from pdflow.scene import load_scene
    written = out / "scene.yaml"
    if not written.is_file():
        return None
    try:
        return load_scene(str(written))
    except SceneError:
        return None


def first_run(out, scene, overrides=()):
    """summary.json of a first run of one or two steps (dt = auto, no outputs)."""
    probe = run_pdflow(out, scene, list(overrides) + ["time.t_end=1e-6", "output.times=[]",
                                                      "results=[]", "time.dt=auto"])
    summary = probe.summary()
    if probe.returncode != 0 or summary is None:
        raise RuntimeError(f"first run failed ({probe.returncode}): {probe.error_line()}\n"
                           f"{probe.command}")
    return summary


def stable_bound(out, scene, overrides=()):
    """dt_critical from a first run's summary.json, as a user finds it."""
    return first_run(out, scene, overrides)["stable_step"]["dt_critical"]
