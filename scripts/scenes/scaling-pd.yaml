name: scaling-pd
description: Benchmark, PD only - 1000 x 1000 points (1e6), dry Table 2 rock, a smooth pulse.
domain: {width: 1.0, height: 1.0}
grid: {dx: 0.001, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
boundaries: {left: symmetry, right: free, bottom: clamped, top: free}
initial:
  velocity: {amplitude: [0.5, 0.2], center: [0.4, 0.5], width: 0.1}
time: {dt: 1.0e-7, t_end: 2.0e-6}
output: {history_every: 5, progress_every: 30.0}
probes:
  - {name: u_x_probe, field: u_x, at: [0.45, 0.52]}
  - {name: v_y_probe, field: v_y, at: [0.38, 0.47]}
