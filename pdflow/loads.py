"""External loads on the solid as body-force densities at the material points.

A traction t on a side is applied non-locally (paper section 6, after Ni et al. 2018) as a
body force over the layer of points within the horizon of the side: the n_layer point rows
nearest the side carry b = t / (n_layer dx) each, so the layer's resultant is exactly t per
unit length of the side.
"""

import numpy as np


def traction_layer_rows(family):
    """Point rows within delta of a side: centres at (k + 1/2) dx < delta."""
    return max(1, int(np.ceil(family.m_r - 0.5 - 1e-12)))


def traction_body_force(grid, family, load):
    """Owned body-force density (ny_l, nx_l, 2) of one traction load."""
    x, y = grid.owned_coordinates()
    rows = traction_layer_rows(family)
    depth = rows * grid.dx
    width, height = grid.nx * grid.dx, grid.ny * grid.dx
    side = load["side"]
    distance = {"left": x, "right": width - x, "bottom": y, "top": height - y}[side]
    along = y if side in ("left", "right") else x
    in_layer = (distance < depth) & (along >= load["from"]) & (along <= load["to"])
    b = np.zeros(x.shape + (2,))
    b[in_layer] = np.asarray(load["value"]) / depth
    return b


def crack_pressure_body_force(grid, family, load):
    """A pressure on both faces of a crack along y = load["y"]: the point rows within delta
    above the line are pushed up, those below pushed down, each layer's resultant equal to
    the pressure times the loaded length."""
    x, y = grid.owned_coordinates()
    depth = traction_layer_rows(family) * grid.dx
    along = (x >= load["from"]) & (x <= load["to"])
    above = along & (y > load["y"]) & (y - load["y"] < depth)
    below = along & (y < load["y"]) & (load["y"] - y < depth)
    b = np.zeros(x.shape + (2,))
    b[above, 1] = load["value"] / depth
    b[below, 1] = -load["value"] / depth
    return b


def uniform_body_force(grid, load):
    b = np.zeros((grid.ny_local, grid.nx_local, 2))
    b[...] = load["value"]
    return b


class Loads:
    """The scene's loads, each a step in time; ``body_force(t)`` sums the active ones."""

    def __init__(self, grid, family, scene_loads):
        self.shape = (grid.ny_local, grid.nx_local, 2)
        self.terms = []
        for load in scene_loads:
            if load["type"] == "traction":
                b = traction_body_force(grid, family, load)
            elif load["type"] == "crack-pressure":
                b = crack_pressure_body_force(grid, family, load)
            else:
                b = uniform_body_force(grid, load)
            self.terms.append((load["start"], b))
        self._active = None
        self._total = np.zeros(self.shape)

    def body_force(self, t):
        active = tuple(start <= t for start, _ in self.terms)
        if active != self._active:
            self._total = np.zeros(self.shape)
            for on, (_, b) in zip(active, self.terms):
                if on:
                    self._total += b
            self._active = active
        return self._total
