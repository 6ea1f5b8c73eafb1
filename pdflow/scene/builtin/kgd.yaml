name: kgd
description: >-
  Verification: a KGD hydraulic fracture. Water injected at the centre of a short crack in an
  impermeable elastic rock at a constant total rate Q0 = 1e-3 m^2/s, viscosity-dominated
  (dimensionless toughness 0.17): half-length, inlet opening and inlet pressure against the
  zero-toughness similarity solution, under the volume-conserving fracture flow.
units: SI
# Right half (symmetry at x = 0) of a 1 x 1 m body, the crack on y = 0.5 m; l(t_end) = 0.1 m,
# a tenth of the body's width. Impermeable rock: alpha = 0 outside the crack and k = 1e-20
# m^2 (a diffusion length sqrt(4 k t / (mu S)) below 1 mm over the run: no leak-off).
domain: {width: 0.5, height: 1.0}
# the ranks in strips along x: the cuts are lines x = const, never along the crack's line,
# where block Jacobi's blocks would split its channel (docs/performance.md)
grid: {dx: 0.0025, m_r: 2.0, ranks_along: x}
# light damping (a few waves' transits), against the injection's time scale of 10 ms
material: {E: 10.0e9, nu: 0.25, rho: 1000.0, damping: 2.0e3}
boundaries: {left: symmetry, right: free, bottom: free, top: free}
flow:
  biot: 0.0
  porosity: 0.002
  grain_bulk_modulus: 1.0e30
  fluid_bulk_modulus: 2.2e9
  permeability: 1.0e-20
  viscosity: 1.0e-3
  # the fracture elements' undrained wave (K_w / n), absent from the M-vertex, does not bound dt
  coupling_step: implicit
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
  times: [3.0e-3, 6.0e-3, 9.0e-3, 1.2e-2]
  fields: [displacement, damage, pressure]
  history_every: 20
  progress_every: 10.0
probes:
  - {name: p_inlet, field: pressure, at: [0.0, 0.5]}
