# expect: flow: S = 1e-30 1/Pa stiffens the solid by biot^2 / S = 9.604e+29 Pa, above 1e+15 Pa
name: storage-far-too-small
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
flow:
  biot: 0.98
  porosity: 0.48
  grain_bulk_modulus: 11.0e9
  fluid_bulk_modulus: 3.3e9
  storage: given
  storage_value: 1.0e-30                # meant 1.0e-10
  permeability: 3.55e-12
  viscosity: 1.0e-3
