"""Test modules shared out among pytest processes that run at once (``scripts/run_tests.py``):
a plugin whose hooks tests/conftest.py takes.

Each process collects the whole selection, then runs, a module at a time, the modules it
claims first (an exclusive create of a file named after the module in ``--claim-dir``). So a
module's fixtures are made in one process only, and the processes stay busy until the last
module is claimed, whatever the modules cost. Modules with more tests marked slow are
offered first, so that the last to be claimed are short.
"""

import os
from itertools import groupby


def pytest_addoption(parser):
    parser.addoption("--claim-dir", default=None, metavar="DIR",
                     help="run only the test modules this process claims first in DIR, "
                          "shared with the other processes of scripts/run_tests.py")


def pytest_runtestloop(session):
    """With --claim-dir, only the modules this process claims; else pytest's own loop."""
    directory = session.config.getoption("claim_dir")
    return None if directory is None else run_claimed_modules(session, directory)


def module_of(item):
    return item.nodeid.split("::", 1)[0]


def modules_slowest_first(items):
    """[(module, its items)] in collection order within a module, modules with more slow
    tests first (ties by name)."""
    modules = [(module, list(group)) for module, group in groupby(items, key=module_of)]
    return sorted(modules, key=lambda m: (-sum(i.get_closest_marker("slow") is not None
                                               for i in m[1]), m[0]))


def claim(directory, module):
    """Whether this process is the first to claim ``module`` in ``directory``."""
    path = os.path.join(directory, module.replace("/", "__"))
    try:
        os.close(os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    return True


def run_claimed_modules(session, directory):
    """pytest's run loop (_pytest.main.pytest_runtestloop) over the claimed modules; each
    module's last test is followed by none, so that its fixtures are torn down before the
    next claim."""
    if session.testsfailed and not session.config.option.continue_on_collection_errors:
        raise session.Interrupted(f"{session.testsfailed} error(s) during collection")
    if session.config.option.collectonly:
        return True
    for module, items in modules_slowest_first(session.items):
        if not claim(directory, module):
            continue
        for item, nextitem in zip(items, items[1:] + [None]):
            item.config.hook.pytest_runtest_protocol(item=item, nextitem=nextitem)
            if session.shouldfail:
                raise session.Failed(session.shouldfail)
            if session.shouldstop:
                raise session.Interrupted(session.shouldstop)
    return True
