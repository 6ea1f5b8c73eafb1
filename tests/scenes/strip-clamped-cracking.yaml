name: strip-clamped-cracking
description: A tall strip clamped on three sides (m_r = 3), split along them across ranks, breaking bonds anywhere, for parallel comparisons.
domain: {width: 0.03, height: 0.15}
grid: {dx: 0.0025, m_r: 3.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
boundaries: {left: clamped, right: clamped, bottom: clamped, top: free}
fracture:
  G_c: 0.05
  initial_crack: {y: 0.075, from: -0.01, to: 0.012}
loads:
  - {type: traction, side: top, value: [2.0e6, 4.0e6], start: 0.0}
initial:
  velocity: {amplitude: [3.0, 1.0], center: [0.004, 0.03], width: 0.01}
time: {dt: 2.0e-7, t_end: 4.0e-5}
output:
  times: [4.0e-5]
  fields: [displacement, velocity, damage, dilatation]
  history_every: 10
