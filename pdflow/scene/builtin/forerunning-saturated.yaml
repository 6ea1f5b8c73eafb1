name: forerunning-saturated
description: >-
  Case 2 of the paper (section 6): saturated specimen with a central crack opened by 15 MPa on its
  faces near the centre; crack growth along the centreline with forerunning.
units: SI
# Right half of the specimen (symmetry at x = 0). W x H = 4.0 x 0.4 m, 2 a0 = 0.1 m and the
# loaded length are reconstructions (paper-notes rows 1-3); the crack runs on y = H/2 only.
domain: {width: 2.0, height: 0.4}           # m (half of W = 4 m: a tip at c_R stays inside to 1 ms)
grid: {dx: 0.0025, m_r: 2.0}                # delta = 5 mm (stated)
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}   # Table 2
boundaries: {left: symmetry, right: free, bottom: clamped, top: clamped}   # outer: reconstruction
flow:                                       # Table 2
  biot: 1.0
  porosity: 0.002
  grain_bulk_modulus: 1.0e30                # alpha = 1: incompressible grains, S = n / K_w
  fluid_bulk_modulus: 2.2e9
  storage: paper
  permeability: 1.0e-12                     # m^2
  viscosity: 1.0e-3                         # Pa s
  theta: 0.5                                # stated
  coupling: fe
  solver: {pc_type: mg,   # faster than block Jacobi here, same crack history (docs/performance.md)
           ksp_rtol: 1.0e-7}  # the loosest that keeps the crack history (scripts/rtol_study.py)
  boundaries: {left: impermeable, right: drained, bottom: drained, top: drained}  # reconstruction
fracture:
  G_c: 1.0                                  # J/m^2 (Table 2)
  critical_stretch: consistent              # 1.567e-4; the printed formula gives 1.668e-4
  crack_path: {y: 0.2}                      # bonds break only across the centreline (stated)
  initial_crack: {y: 0.2, from: -0.05, to: 0.05}   # full crack [-a0, a0], a0 = 50 mm
  flow_update_every: 10                     # 1e-6 s: a tip below c_R moves < dx in it
loads:
  - {type: crack-pressure, y: 0.2, value: 15.0e6, from: 0.0, to: 0.025}  # Pa, x in [0, 25 mm]
time: {dt: 1.0e-7, t_end: 1.0e-3}           # s (stated)
output:
  times: [4.0e-5, 2.5e-4, 2.6e-4, 2.7e-4, 2.8e-4, 7.56e-4, 9.41e-4, 1.0e-3]
  damage_map_times: [4.0e-5, 7.56e-4, 9.41e-4, 1.0e-3]   # Fig. 6.2
  pressure_map_times: [2.5e-4, 2.6e-4, 2.7e-4, 2.8e-4]   # Fig. 6.3
  fields: [displacement, damage, pressure]
  history_every: 20
  progress_every: 10.0
