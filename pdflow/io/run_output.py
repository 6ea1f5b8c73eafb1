"""A run's output folder read back: the resolved scene (scene.yaml), summary.json,
history.csv and the fields of fields.h5, for a notebook, the ``plot`` and ``compare``
commands and the study scripts.

``read_run(outdir)`` checks that the folder holds a pdflow run and returns a ``RunOutput``;
the history is {column: array} in the file's column order, the fields are (ny, nx) or
(ny, nx, 2) arrays in the grid's natural [j, i] order. A folder without a summary.json is
no run: a ``RunOutputError`` (exit 2 on the command line) says so.
"""

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pdflow.errors import RunOutputError
from pdflow.scene import load_scene

SUMMARY, HISTORY, SCENE, FIELDS = "summary.json", "history.csv", "scene.yaml", "fields.h5"


def run_folder(outdir):
    """``outdir`` as a Path, if it holds a run (its summary.json)."""
    path = Path(outdir)
    if not path.is_dir():
        raise RunOutputError(f"{outdir}: no such run folder")
    if not (path / SUMMARY).is_file():
        raise RunOutputError(f"{outdir}: not a pdflow run folder (no {SUMMARY}; a run writes "
                             f"it when it ends, also when it stops)")
    return path


def read_summary(outdir):
    """summary.json as a dict (infinities and NaN as the strings 'inf', 'nan')."""
    path = run_folder(outdir) / SUMMARY
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except ValueError as err:
        raise RunOutputError(f"{path}: not readable as JSON ({err})") from None


class HistoryTable(dict):
    """{column: array} with the reading side of ``pdflow.io.history.History`` (``columns``,
    ``column``), so that an observer's results and figures take a history read back."""

    @property
    def columns(self):
        return list(self)

    def column(self, name):
        return self[name]


def read_history(outdir):
    """history.csv as {column: float array} (a ``HistoryTable``), in the file's order;
    empty for a run without one (the patch test)."""
    path = run_folder(outdir) / HISTORY
    return history_table(path) if path.is_file() else HistoryTable()


def history_table(path):
    """The HistoryTable of a history.csv file (of a run that may have written no summary)."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        return HistoryTable()
    try:
        values = np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
    except ValueError as err:
        raise RunOutputError(f"{path}: not a table of numbers ({err})") from None
    return HistoryTable((name, values[:, k]) for k, name in enumerate(rows[0]))


def read_fields(path_h5):
    """{name: [array per output]} of every field of a fields.h5 ({} without one)."""
    from pdflow.io.fields import read_field
    if not Path(path_h5).is_file():
        return {}
    import h5py
    with h5py.File(path_h5, "r") as f:
        if "fields" not in f or "times" not in f:
            return {}
        names, count = list(f["fields"].keys()), len(f["times"][()])
    return {name: [read_field(path_h5, name, k) for k in range(count)] for name in names}


def read_scene(outdir):
    """The resolved scene the run ran (its scene.yaml, loaded and checked again)."""
    path = run_folder(outdir) / SCENE
    if not path.is_file():
        raise RunOutputError(f"{outdir}: no {SCENE} in the run folder")
    return load_scene(str(path))


@dataclass
class RunOutput:
    """A run's folder read back: ``scene`` (resolved, SI), ``summary``, ``history``
    ({column: array}); the fields on demand."""

    path: Path
    scene: dict
    summary: dict
    history: dict

    @property
    def fields_path(self):
        return self.path / FIELDS

    def output_times(self):
        """The times of the written field outputs (none without fields.h5)."""
        if not self.fields_path.is_file():
            return np.array([])
        import h5py
        with h5py.File(self.fields_path, "r") as f:
            return f["times"][()]

    def field_names(self):
        """The fields written at output times."""
        if not self.fields_path.is_file():
            return []
        import h5py
        with h5py.File(self.fields_path, "r") as f:
            return list(f["fields"].keys()) if "fields" in f else []

    def field(self, name, index):
        """Output ``index`` of field ``name`` (an index of ``output_times``), (ny, nx[, c])."""
        from pdflow.io.fields import read_field
        if name not in self.field_names():
            raise RunOutputError(f"{self.path}: no field {name!r} written (fields: "
                                 f"{', '.join(self.field_names()) or 'none'})")
        return read_field(self.fields_path, name, index)

    def fields(self):
        """{name: [array per output]} of every written field."""
        return read_fields(self.fields_path)


def read_run(outdir):
    """The run in ``outdir``: its scene, summary and history (``RunOutput``)."""
    path = run_folder(outdir)
    return RunOutput(path, read_scene(path), read_summary(path), read_history(path))
