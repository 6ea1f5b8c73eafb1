name: strip-tall
description: A tall strip split across ranks in y, with mirror sides left and right.
domain: {width: 0.03, height: 0.15}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
boundaries: {left: symmetry, right: clamped, bottom: free, top: free}
loads:
  - {type: traction, side: top, value: [1.0e6, -3.0e6], start: 0.0}
initial:
  velocity: {amplitude: [0.3, 0.1], center: [0.005, 0.07], width: 0.01}
time: {dt: 4.0e-7, t_end: 6.0e-5}
output:
  times: [6.0e-5]
  fields: [displacement, velocity]
  history_every: 10
