# expect: flow is missing the required keys biot, porosity, grain_bulk_modulus, fluid_bulk_modulus, permeability, viscosity: a flow section makes the scene saturated
name: injection-without-fluid
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
flow:                                   # only the injection: no fluid to inject into
  sources:
    - {at: [0.0, 0.025], rate: 0.5}
