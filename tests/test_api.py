"""The Python API of docs/api.md: its worked example runs as written (in a fresh
interpreter, as a notebook would), and what it prints and writes agrees with the runs'
files; pdflow.build is callable however it was imported."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT, mpi_env
from pdflow.errors import RunOutputError
from pdflow.io import read_run

API_PAGE = ROOT / "docs" / "api.md"


def python_blocks(path):
    return re.findall(r"^```python\n(.*?)^```", Path(path).read_text(), re.S | re.M)


def test_the_api_pages_example_runs_and_reads_back_what_it_ran(tmp_path):
    blocks = python_blocks(API_PAGE)
    assert len(blocks) == 1
    result = subprocess.run([sys.executable, "-c", blocks[0]], cwd=tmp_path, env=mpi_env(),
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    out = result.stdout.splitlines()
    for dx in ("0.01", "0.02"):
        run = read_run(tmp_path / "runs" / f"dry-{dx}")
        summary = run.summary
        printed = next(line for line in out if line.startswith(f"{dx} done "))
        steps, final = printed.split()[2:]
        assert int(steps) == summary["steps"] > 0
        assert float(final) == summary["results"]["crack_length_final"] == \
            run.history["crack_length"][-1]
        assert run.scene["grid"]["dx"] == float(dx)
    assert "  grid.dx = 0.01 / 0.02" in out
    assert "['crack_length.png', 'crack_opening.png']" in out
    assert (tmp_path / "runs" / "figures" / "crack_length.png").is_file()
    fine = read_run(tmp_path / "runs" / "dry-0.01")
    assert f"{fine.field('damage', 0).shape} {float(fine.field('damage', 0).max())}" in out
    with pytest.raises(RunOutputError, match=r"no field 'pressure' written \(fields: "
                                             r"displacement, damage\)"):
        fine.field("pressure", 0)


def test_build_is_callable_as_pdflow_build_after_any_import():
    import pdflow
    from pdflow.build import build
    assert callable(pdflow.build) and pdflow.build.build is build
    assert pdflow.load_scene is pdflow.scene.load_scene
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        pdflow.nothing
