name: kgd-transition
description: >-
  Verification: a KGD hydraulic fracture between the regimes (dimensionless toughness 2.0, where
  neither vertex holds). Water injected at the centre of a short crack in an impermeable rock
  (G_c = 281 J/m^2, K_Ic = 1.7 MPa m^0.5) at a constant total rate Q0 = 4e-3 m^2/s:
  half-length, inlet opening and inlet pressure against the similarity solution with toughness
  and viscosity, under the volume-conserving fracture flow.
units: SI
# kgd-toughness's body, rock and time with G_c = 281 J/m^2 and half its rate: K = 2.00, the
# geometric middle of Detournay's bounds 1 and 4, where each vertex misses l by 12-17 %. Right half (symmetry at x = 0) of a 2 x 2 m
# body, the crack on y = 1 m; l(t_end) = 0.20 m, a tenth of the body's width; the initial
# crack 0.08 l(t_end). A tight rock: a rigid skeleton's pores (alpha = 0, porosity
# 0.02, S = n / K_w) and k = 1e-22 m^2, a diffusion length sqrt(k t / (mu S)) of 13 um: no
# leak-off. The rate and time put 23 P-wave transits of the body into the run.
domain: {width: 1.0, height: 2.0}
# the ranks in strips along x: the cuts are lines x = const, never along the crack's line,
# where block Jacobi's blocks would split its channel (docs/performance.md)
grid: {dx: 0.005, m_r: 2.0, ranks_along: x}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0, damping: 2.0e3}
boundaries: {left: symmetry, right: free, bottom: free, top: free}
flow:
  biot: 0.0
  porosity: 0.02
  grain_bulk_modulus: 1.0e30
  fluid_bulk_modulus: 2.2e9
  permeability: 1.0e-22
  viscosity: 1.0e-3
  # a column's break opens it faster than fluid can follow: below this the crack holds vapour
  min_pressure: -1.0e5
  # a nodal storage: the consistent one rings in the tight rock beside the crack (docs/kgd.md)
  storage_matrix: lumped
  boundaries: {left: impermeable, right: impermeable, bottom: impermeable, top: impermeable}
  sources:
    - {at: [0.0, 1.0], rate: 2.0e-3}        # Q0 / 2 in the half model
fracture:
  G_c: 281.0
  crack_path: {y: 1.0}
  initial_crack: {y: 1.0, from: -0.015, to: 0.015}
  volume_coupling: conserved
  permeability_law: transmissivity
time: {dt: auto, t_end: 1.5e-2}
output:
  times: [5.0e-3, 1.0e-2, 1.5e-2]
  fields: [displacement, damage, pressure]
  history_every: 20
  progress_every: 10.0
probes:
  - {name: p_inlet, field: pressure, at: [0.0, 1.0]}
