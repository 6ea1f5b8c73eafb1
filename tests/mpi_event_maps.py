"""Event maps under a decomposition; run under mpirun by test_event_maps.py.

usage: mpi_event_maps.py OUT_DIR

A small forerunning-dry grid, a fake crack record that reports two events, snapshots whose
damage is a known function of the point's (i, j): rank 0 must hold the whole field, and
damage_event_maps.npz must be the same whatever the number of ranks.
"""

import sys

import numpy as np


def known_damage(i, j, t):
    """Distinct at every point and time, so a misplaced block cannot go unnoticed."""
    return (i + 1000.0 * j) * 1e-6 + t


class Record:
    def __init__(self):
        self.found = []

    def events(self):
        return [dict(e) for e in self.found]


class Crack:
    def __init__(self):
        self.tracker = Record()


class Snapshot:
    def __init__(self, grid, t):
        self.t = t
        i = np.arange(grid.xs, grid.xe)[None, :]
        j = np.arange(grid.ys, grid.ye)[:, None]
        self.damage = known_damage(i, j, t)

    def field(self, name):
        assert name == "damage"
        return self.damage


def main(argv):
    from mpi4py import MPI

    from pdflow.build import build_solid
    from pdflow.observers.event_maps import EventMaps
    from pdflow.scene import load_scene

    comm = MPI.COMM_WORLD
    scene = load_scene("forerunning-dry", ["grid.dx=0.01", "domain.width=0.5"])
    grid, _, _ = build_solid(scene, comm)
    crack = Crack()
    maps = EventMaps(comm, grid, crack, 0.2)
    event = {"tip": 0.2, "zone_start": 0.25, "zone_end": 0.27, "joined_at": None}
    maps.sample(Snapshot(grid, 1e-4))                         # no event yet
    crack.tracker.found.append(dict(event, time=2e-4, distance_ahead=0.05))
    maps.sample(Snapshot(grid, 2e-4))
    crack.tracker.found.append(dict(event, time=3e-4, distance_ahead=0.1, zone_start=0.3))
    maps.sample(Snapshot(grid, 3e-4))
    if comm.rank == 0:
        maps.plot(argv[1], None)


if __name__ == "__main__":
    main(sys.argv)
