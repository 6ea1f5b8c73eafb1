"""The explicit central-difference update of the solid (paper Eq. 3.11).

v^{n+1/2} = v^{n-1/2} + dt a^n,   u^{n+1} = u^n + dt v^{n+1/2},   a^n = (f_int(u^n) + b(t_n)) / rho

With mass-proportional damping c (a scene's dynamic relaxation to a static answer) the
velocity update takes v^n = (v^{n-1/2} + v^{n+1/2}) / 2 in rho a = f + b - rho c v:
v^{n+1/2} = ((1 - c dt/2) v^{n-1/2} + dt a^n) / (1 + c dt/2), second order and no less
stable than the undamped step.

Velocities live at half steps (the paper's v^{n+1} read at n + 1/2). The start
v^{-1/2} = v^0 - dt/2 a^0 makes the scheme second order from the first step. The energy this
scheme conserves for a linear system is E^n = 1/2 v^{n-1/2} M v^{n+1/2} + U(u^n): that
time-centred kinetic energy is what ``energies`` reports.
"""

import numpy as np

#: the solid's power terms, summed over the steps (``SolidPower``)
SOLID_POWER_TERMS = ("load_work", "pressure_work", "damping_dissipation")


class SolidPower:
    """The work done on the solid and what damping takes, step by step, on this rank
    [J per unit thickness]. Multiplying the momentum row by v^n = (v^{n-1/2} + v^{n+1/2}) / 2
    = (u^{n+1} - u^{n-1}) / (2 dt) gives, for the energy the scheme conserves,

        E^{n+1} - E^n = dt V v^n . (b^n + f_p^n) - dt V rho c |v^n|^2  (+ what breaking takes),

    f_p^n the pressure's force density of the step (the coupling's, with p^{n+1}): so the
    loads' work, the pressure's work and the damping's dissipation are these sums, and
    E - E(0) - their balance is what bonds took as they broke."""

    def __init__(self, rho, damping, point_volume):
        self.rho, self.damping, self.V = rho, damping, point_volume
        self.local = np.zeros(len(SOLID_POWER_TERMS))

    def record(self, dt, v_minus, v_plus, body_force, pressure_force):
        v = 0.5 * (v_minus + v_plus)
        self.local[0] += dt * self.V * float(np.vdot(v, body_force))
        if pressure_force is not None:
            self.local[1] += dt * self.V * float(np.vdot(v, pressure_force))
        if self.damping:
            self.local[2] += dt * self.V * self.rho * self.damping * float(np.vdot(v, v))


class CentralDifference:
    """State (u as a global Vec, v at the half step) and one explicit step of the solid."""

    def __init__(self, grid, solid, loads, dt, stages, damping=0.0):
        self.grid, self.solid, self.loads, self.dt = grid, solid, loads, dt
        self.damping = float(damping)
        self.stages = stages
        self.u = grid.da_vector.createGlobalVec()
        self.u.set(0.0)
        self.v_half = np.zeros((grid.ny_local, grid.nx_local, 2))
        self.t = 0.0
        self.step_index = 0
        self.rho = solid.material.rho
        self.power = None            # SolidPower, once ``track_power`` is called

    def displacement(self):
        """Owned displacement as a [j, i, c] view (writable: it is the Vec's array)."""
        return self.grid.vector_array(self.u)

    def health_fields(self):
        """The fields a health check watches, in the order a step makes them."""
        return {"velocity": self.v_half, "displacement": self.displacement()}

    def internal_force(self):
        """Force density of the solid on itself at u^n (what a coupled model extends)."""
        return self.solid.force(self.u)

    def complete_force(self, f):
        """Add to the force density what a coupled model solves for after the solid's force
        (nothing here; the implicit coupling's pressure)."""

    def track_power(self):
        """Sum the loads' and the pressure's work and the damping's dissipation from now on
        (output.energy): a copy of v and one field-sized product a step."""
        self.power = SolidPower(self.rho, self.damping, self.grid.dx * self.grid.dx)

    def pressure_force_density(self):
        """The pore pressure's force density of the last force pass (None: a dry solid)."""
        return None

    def acceleration(self):
        """a^n = (f + b) / rho, computed in the force's own array (the kernel's output
        buffer, which the next force call overwrites): a step allocates no field-sized
        temporary, each of which would be 16 bytes a point on the memory peak."""
        with self.stages("PD force"):
            f = self.internal_force()
        self.complete_force(f)
        b = self.loads.body_force(self.t)
        if self.power is not None:
            self._body_force = b          # the loads' own array: unchanged until the next t
        np.add(f, b, out=f)
        return np.divide(f, self.rho, out=f)

    def snapshot(self, v_minus, v_plus):
        return Snapshot(self, v_minus, v_plus)

    def start(self, initial_velocity=None):
        """Set v^{-1/2} from v^0 so that v^{1/2} = v^0 + dt/2 a^0."""
        v0 = np.zeros_like(self.v_half) if initial_velocity is None else initial_velocity
        self.v_half = v0 - 0.5 * self.dt * self.acceleration()

    def advance(self, observe=None):
        """One step from t_n to t_{n+1}; ``observe(snapshot)`` sees the state at t_n."""
        a = self.acceleration()
        dv = np.multiply(a, self.dt, out=a)
        # an observed step needs v^{n-1/2} beside v^{n+1/2}: the only copy, and not every step
        v_minus = None if observe is None and self.power is None else self.v_half.copy()
        self.add_velocity_change(self.v_half, dv)
        if self.power is not None:
            self.power.record(self.dt, v_minus, self.v_half, self._body_force,
                              self.pressure_force_density())
        if observe is not None:
            observe(self.snapshot(v_minus, self.v_half))
        with self.stages("Update"):
            du = np.multiply(self.v_half, self.dt, out=dv)  # dv is spent: reuse its array
            self.displacement()[...] += du
        self.step_index += 1
        self.t = self.step_index * self.dt

    def add_velocity_change(self, v, dv):
        """v^{n-1/2} -> v^{n+1/2} in place, with the step's dt a^n."""
        if self.damping == 0.0:
            v += dv                                        # v^{n+1/2} = v^{n-1/2} + dt a^n
            return
        half = 0.5 * self.damping * self.dt
        v *= 1.0 - half
        v += dv
        v /= 1.0 + half

    def state(self):
        """What a step reads, as owned arrays by checkpoint group ("nodes": [j, i(, c)],
        "elements", "matrices") and name: views of the model's own arrays, so that a restart
        reads into them. The time is ``step_index``."""
        nodes = {"u": self.displacement(), "v_half": self.v_half}
        if self.solid.bonds is not None:
            # [j, i, k]: node first, like every field of a checkpoint
            nodes["bond_intact"] = np.moveaxis(self.solid.bonds.intact, 0, -1)
        return {"nodes": nodes, "elements": {}, "matrices": {}}

    def resume(self, step_index):
        """Continue at ``step_index`` once ``state()`` has been read back from a checkpoint
        (instead of ``start``)."""
        self.step_index = step_index
        self.t = self.step_index * self.dt

    def checkpointed(self):
        """Called once a checkpoint of the current step is written: a run restarted from it
        and this one must take the same path from here on."""

    def observe_now(self, observe):
        """Show the state at the current t_n without advancing (one force evaluation)."""
        a = self.acceleration()
        dv = np.multiply(a, self.dt, out=a)               # in the force's array, as ``advance``
        v_plus = self.v_half.copy()
        self.add_velocity_change(v_plus, dv)
        observe(self.snapshot(self.v_half, v_plus))

    def destroy(self):
        self.u.destroy()


class Snapshot:
    """The solid at t_n, seen between the half-step velocities v^{n-1/2} and v^{n+1/2}."""

    def __init__(self, model, v_minus, v_plus):
        self.model, self.v_minus, self.v_plus = model, v_minus, v_plus
        self.t, self.step_index = model.t, model.step_index
        self._cache = {}

    def field(self, name):
        """An owned field at t_n, computed on first request (damage costs a bond pass)."""
        if name not in self._cache:
            self._cache[name] = self.compute(name)
        return self._cache[name]

    def ghosted_displacement(self):
        """u^n with its halo ([j, i, c] over the ghosted block): the solid's local vector as
        the step's force pass left it."""
        model = self.model
        return model.grid.vector_array(model.solid.u_local)

    def fields(self, names):
        return {name: self.field(name) for name in names}

    def compute(self, name):
        model = self.model
        if name == "displacement":
            return model.displacement()
        if name == "velocity":
            return 0.5 * (self.v_minus + self.v_plus)
        if name == "dilatation":
            return model.solid.theta[model.grid.owned]
        if name == "damage":
            return model.solid.damage()
        raise KeyError(f"no field {name!r} in this model")

    def local_energies(self):
        """This rank's (kinetic, strain) energy per unit thickness at t_n, J/m; the strain
        energy includes the fixed layer of clamped sides, whose bonds to the body store
        energy too (without it the conserved sum would not be conserved)."""
        model = self.model
        V = model.grid.dx * model.grid.dx
        # vdot of the flat views: no temporary of 16 bytes a point at the memory peak
        kinetic = 0.5 * model.rho * V * float(np.vdot(np.ravel(self.v_minus),
                                                      np.ravel(self.v_plus)))
        with model.stages("Energy"):
            W = model.solid.strain_energy_density_of_last_force()
            layer = model.solid.layer_strain_energy_of_last_force()
        return kinetic, float(np.sum(W)) * V + layer
