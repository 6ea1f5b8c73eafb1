name: kgd-leakoff
description: >-
  Verification: a KGD hydraulic fracture in a permeable rock. kgd's injection into a rock of
  porosity 0.2 and permeability 3e-15 m^2 (rigid skeleton, alpha = 0): the fluid the rock's
  pores take from the crack, against Carter's one-dimensional leak-off for the same rock,
  crack history and crack pressure; the diffusion length sqrt(c t) is about an eighth of
  the crack at the end.
units: SI
# kgd's body, rock and injection; only the rock's pores differ: S = n / K_w = 9.1e-11 1/Pa
# (water in pores of a rigid skeleton), c = k / (mu S) = 0.033 m^2/s, sqrt(c t_end) = 2 cm.
domain: {width: 0.5, height: 1.0}
# the ranks in strips along x: the cuts are lines x = const, never along the crack's line,
# where block Jacobi's blocks would split its channel (docs/performance.md)
grid: {dx: 0.005, m_r: 2.0, ranks_along: x}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0, damping: 2.0e3}
boundaries: {left: symmetry, right: free, bottom: free, top: free}
flow:
  biot: 0.0
  porosity: 0.2
  grain_bulk_modulus: 1.0e30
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
