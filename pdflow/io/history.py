"""history.csv (time plus the scene's probes, written by rank 0) and summary.json.

Both are written by rank 0 only; other ranks hold no file handles. summary.json is written
to a temporary name and renamed, so a reader never sees half of it.
"""

import csv
import json
import math
import os


class History:
    """Rows of (time, probe values...) kept in memory and appended to history.csv.

    ``rows`` continues a run from its checkpoint: the file is rewritten with the rows the
    checkpoint holds, so rows a killed run wrote after it are dropped and rows it had not
    yet flushed are back, and the run appends from there.
    """

    def __init__(self, comm, path, columns, flush_every=200, rows=()):
        self.is_writer = comm.rank == 0
        self.columns = ["time"] + list(columns)
        self.rows = []
        self.flush_every = flush_every
        self._pending = 0
        self._file = None
        if self.is_writer:
            self._file = open(path, "w", newline="", encoding="utf-8")
            self._csv = csv.writer(self._file)
            self._csv.writerow(self.columns)
        for row in rows:
            self.add([float(v) for v in row])

    def record(self, time, values):
        self.add([time] + [float(v) for v in values])

    def add(self, row):
        self.rows.append(row)
        if self.is_writer:
            self._csv.writerow([f"{v:.12g}" for v in row])
            self._pending += 1
            if self._pending >= self.flush_every:
                self._file.flush()
                self._pending = 0

    def column(self, name):
        k = self.columns.index(name)
        return [row[k] for row in self.rows]

    def close(self):
        if self._file is not None:
            self._file.close()
            self._file = None


def json_safe(value):
    """Replace infinities and NaN (not JSON) by strings, recursively."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def write_summary(comm, path, summary):
    """Write summary.json atomically from rank 0."""
    if comm.rank != 0:
        return
    temporary = f"{path}.tmp"
    with open(temporary, "w", encoding="utf-8") as f:
        json.dump(json_safe(summary), f, indent=2)
        f.write("\n")
    os.replace(temporary, path)
