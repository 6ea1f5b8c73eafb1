name: strip-small
description: A short strip under a step load with mixed sides, for parallel comparisons.
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 2.5}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
boundaries: {left: clamped, right: free, bottom: symmetry, top: free}
loads:
  - {type: traction, side: right, value: [2.0e6, 5.0e5], start: 0.0}
initial:
  velocity: {amplitude: [0.0, 0.2], center: [0.05, 0.02], width: 0.01}
time: {dt: 4.0e-7, t_end: 1.0e-4}
output:
  times: [0.0, 5.0e-5, 1.0e-4]
  fields: [displacement, velocity, dilatation]
  history_every: 10
probes:
  - {name: tip, field: u_y, at: [0.099, 0.049]}
