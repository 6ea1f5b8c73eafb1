# expect: flow.porosity = 0: allowed range is (0, 1]
name: porosity-zero
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
flow:
  biot: 0.98
  porosity: 0
  grain_bulk_modulus: 11.0e9
  fluid_bulk_modulus: 3.3e9
  permeability: 3.55e-12
  viscosity: 1.0e-3
