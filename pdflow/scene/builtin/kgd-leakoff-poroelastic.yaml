name: kgd-leakoff-poroelastic
description: >-
  Verification: kgd-leakoff in a poroelastic rock. The same injection, body, porosity and
  permeability with a deforming skeleton (biot = 0.8, the grain modulus that gives it):
  the rock's fluid content is s_r p + alpha eps_v, and its leak-off is compared with
  Carter's one-dimensional estimate in uniaxial strain (storage s_r + alpha^2 / M, the
  loading efficiency taken off the face pressure) and with a rigid skeleton's.
units: SI
# kgd-leakoff's rock with alpha = 1 - K_dr / K_s = 0.8: K_dr = E / (3 (1 - 2 nu)) = 6.67 GPa,
# K_s = 33.3 GPa; S = n / K_w + (alpha - n) / K_s = 1.09e-10 1/Pa, M = 12 GPa,
# S_1 = S + alpha^2 / M = 1.62e-10 1/Pa, loading efficiency alpha / (M S_1) = 0.41.
domain: {width: 0.5, height: 1.0}
# the ranks in strips along x: the cuts are lines x = const, never along the crack's line,
# where block Jacobi's blocks would split its channel (docs/performance.md)
grid: {dx: 0.005, m_r: 2.0, ranks_along: x}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0, damping: 2.0e3}
boundaries: {left: symmetry, right: free, bottom: free, top: free}
flow:
  biot: 0.8
  porosity: 0.2
  storage: biot
  grain_bulk_modulus: 3.3333333333e10
  fluid_bulk_modulus: 2.2e9
  permeability: 3.0e-15
  viscosity: 1.0e-3
  boundaries: {left: impermeable, right: impermeable, bottom: impermeable, top: impermeable}
  sources:
    - {at: [0.0, 0.5], rate: 5.0e-4}        # Q0 / 2 in the half model
fracture:
  G_c: 1.0
  crack_path: {y: 0.5}
  initial_crack: {y: 0.5, from: -0.02, to: 0.02}
  volume_coupling: conserved
  permeability_law: transmissivity
time: {dt: auto, t_end: 1.2e-2}
output:
  times: [6.0e-3, 1.2e-2]
  fields: [displacement, damage, pressure]
  history_every: 20
  progress_every: 10.0
  leak_off: true
probes:
  - {name: p_inlet, field: pressure, at: [0.0, 0.5]}
