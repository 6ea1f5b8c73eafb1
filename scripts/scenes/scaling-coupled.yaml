name: scaling-coupled
description: Benchmark, coupled - the scaling-pd body saturated (Table 2 fluid), staggered step.
domain: {width: 1.0, height: 1.0}
grid: {dx: 0.001, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
flow:
  biot: 1.0
  porosity: 0.002
  grain_bulk_modulus: 1.0e30
  fluid_bulk_modulus: 2.2e9
  storage: paper
  permeability: 1.0e-12
  viscosity: 1.0e-3
  boundaries: {left: impermeable, right: drained, bottom: impermeable, top: drained}
boundaries: {left: symmetry, right: free, bottom: clamped, top: free}
initial:
  velocity: {amplitude: [0.5, 0.2], center: [0.4, 0.5], width: 0.1}
time: {dt: 3.0e-8, t_end: 6.0e-7}
output: {history_every: 5, progress_every: 30.0}
probes:
  - {name: u_x_probe, field: u_x, at: [0.45, 0.52]}
  - {name: v_y_probe, field: v_y, at: [0.38, 0.47]}
