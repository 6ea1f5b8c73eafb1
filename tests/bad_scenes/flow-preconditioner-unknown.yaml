# expect: flow.preconditioner = 'gamg': must be one of bjacobi, mg
name: flow-preconditioner-unknown
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
flow:
  biot: 1.0
  porosity: 0.002
  grain_bulk_modulus: 1.0e30
  fluid_bulk_modulus: 2.2e9
  permeability: 1.0e-12
  viscosity: 1.0e-3
  preconditioner: gamg
