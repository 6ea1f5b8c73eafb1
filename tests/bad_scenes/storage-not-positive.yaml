# expect: flow.storage = biot gives S = -3.998e-07 1/Pa for biot = 0.1, porosity = 0.5: it must be positive
name: storage-not-positive
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
flow:
  biot: 0.1                             # below the porosity, with soft grains
  porosity: 0.5
  grain_bulk_modulus: 1.0e6
  fluid_bulk_modulus: 2.2e9
  storage: biot
  permeability: 1.0e-12
  viscosity: 1.0e-3
