name: forerunning-injection
description: >-
  Case 3 of the paper (section 6): saturated specimen with fluid injected at the crack centre
  at a constant 1 m^3/s (per unit thickness; half of it in the half model).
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
  solver: {pc_type: mg,   # the open crack's permeability contrast: multigrid's iterations
                          # do not grow with it (docs/performance.md)
           ksp_rtol: 1.0e-7}  # the loosest that keeps the crack history (scripts/rtol_study.py)
  boundaries: {left: impermeable, right: drained, bottom: drained, top: drained}  # reconstruction
  sources:
    - {at: [0.0, 0.2], rate: 0.5}           # m^2/s: Q / 2 of Q = 1 m^3/s (paper-notes row 4)
fracture:
  G_c: 1.0                                  # J/m^2 (Table 2)
  critical_stretch: consistent              # 1.567e-4; the printed formula gives 1.668e-4
  crack_path: {y: 0.2}                      # bonds break only across the centreline (stated)
  initial_crack: {y: 0.2, from: -0.05, to: 0.05}   # full crack [-a0, a0], a0 = 50 mm
  flow_update_every: 1                      # the damage front outruns c_R: update every step
time: {dt: 1.0e-7, t_end: 1.0e-3}           # s (stated)
output:
  times: [1.54e-4, 2.3e-4, 2.4e-4, 2.5e-4, 2.6e-4, 3.38e-4, 5.51e-4, 7.23e-4, 1.0e-3]
  damage_map_times: [1.54e-4, 3.38e-4, 5.51e-4, 7.23e-4]   # Fig. 6.4
  pressure_map_times: [2.3e-4, 2.4e-4, 2.5e-4, 2.6e-4]     # Fig. 6.5
  fields: [displacement, damage, pressure]
  history_every: 20
  progress_every: 10.0
probes:
  - {name: p_inlet, field: pressure, at: [0.0, 0.2]}   # the injection point
