"""jobs/study_queue.sh works through its queue's lines in order, skips comments and blank
lines, reports each command's exit code and goes on after one fails."""

import os
import subprocess
import sys

from conftest import ROOT


def test_the_queue_runs_every_line_and_reports_each_exit_code(tmp_path):
    listed = "forerunning_study.py -o {out} --cases dry --only default --dx 0.005 --list"
    queue = tmp_path / "queue.txt"
    queue.write_text("\n".join([
        "# a comment", "", listed.format(out=tmp_path / "a"),
        'forerunning_study.py --only "no such variant" --list',
        listed.format(out=tmp_path / "b"), ""]))
    env = dict(os.environ, QUEUE=str(queue), PY=sys.executable)
    done = subprocess.run(["bash", str(ROOT / "jobs" / "study_queue.sh")], env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = [line for line in done.stdout.splitlines() if line.startswith("=== ")]
    codes = [line.rsplit("rc=", 1)[1] for line in lines if "rc=" in line]
    assert codes == ["0", "2", "0"], done.stdout
    assert lines[-1].endswith("queue done")
    assert "invalid choice: 'no such variant'" in done.stderr
