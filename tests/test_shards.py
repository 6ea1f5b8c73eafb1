"""scripts/run_tests.py's serial part: pytest processes that share out the test modules
(tests/shards.py) run each module once, in one process, and all of them."""

import subprocess
import sys
import textwrap
from pathlib import Path
from types import SimpleNamespace

import shards

TESTS = Path(__file__).resolve().parent

CONFTEST = f"""
import sys
sys.path.insert(0, {str(TESTS)!r})
from shards import pytest_addoption, pytest_runtestloop
"""


def write_modules(folder, log, n_modules, tests_each):
    (folder / "conftest.py").write_text(CONFTEST)
    for m in range(n_modules):
        tests = "".join(textwrap.dedent(f"""
            def test_{t}(record):
                record("m{m}.{t}")
            """) for t in range(tests_each))
        (folder / f"test_m{m}.py").write_text(textwrap.dedent(f"""
            import os, pytest, time

            @pytest.fixture(scope="module")
            def record():
                with open({str(log)!r}, "a") as f:
                    f.write("fixture m{m} %d\\n" % os.getpid())
                def write(name):
                    time.sleep(0.02)
                    with open({str(log)!r}, "a") as f:
                        f.write(name + " %d\\n" % os.getpid())
                return write
            """) + tests)


def test_processes_sharing_the_modules_run_each_test_once_and_each_module_in_one(tmp_path):
    folder, claims, log = tmp_path / "suite", tmp_path / "claims", tmp_path / "log.txt"
    folder.mkdir()
    claims.mkdir()
    write_modules(folder, log, n_modules=6, tests_each=3)
    processes = [subprocess.Popen([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                                   f"--claim-dir={claims}", f"--basetemp={tmp_path / f'b{k}'}",
                                   str(folder)], stdout=subprocess.PIPE, text=True)
                 for k in range(2)]
    outputs = [p.communicate(timeout=120)[0] for p in processes]
    assert [p.returncode for p in processes] == [0, 0], outputs
    lines = [line.split() for line in log.read_text().splitlines()]
    tests = sorted(words[0] for words in lines if words[0] != "fixture")
    assert tests == sorted(f"m{m}.{t}" for m in range(6) for t in range(3))
    fixtures = [words[1] for words in lines if words[0] == "fixture"]
    assert sorted(fixtures) == [f"m{m}" for m in range(6)]      # one fixture a module
    pid_of = {}
    for words in lines:
        module = words[1] if words[0] == "fixture" else words[0].split(".")[0]
        pid_of.setdefault(module, set()).add(words[-1])
    assert all(len(pids) == 1 for pids in pid_of.values())      # a module in one process
    # node ids are relative to the rootdir, here the folder itself
    assert sorted(p.name for p in claims.iterdir()) == [f"test_m{m}.py" for m in range(6)]


def test_a_module_is_claimed_once(tmp_path):
    assert shards.claim(tmp_path, "tests/test_a.py")
    assert not shards.claim(tmp_path, "tests/test_a.py")
    assert shards.claim(tmp_path, "tests/test_b.py")


def test_modules_with_more_slow_tests_are_offered_first():
    def item(module, slow):
        return SimpleNamespace(nodeid=f"{module}::t",
                               get_closest_marker=lambda name: object() if slow else None)
    items = [item("a.py", False), item("b.py", True), item("b.py", False), item("c.py", True),
             item("c.py", True), item("d.py", False)]
    order = [module for module, _ in shards.modules_slowest_first(items)]
    assert order == ["c.py", "b.py", "a.py", "d.py"]
