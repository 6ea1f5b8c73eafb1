name: griffith-tension
description: >-
  Verification: Griffith's own problem. The griffith scene's crack and body, its faces free,
  under a remote tension on the top and bottom raised slowly through
  sigma_c = K_Ic / sqrt(pi a): by superposition the crack of the griffith scene has the same
  K at the same load, but no crack-face load whose uniform part the horizon sees at its tip.
units: SI
domain: {width: 0.5, height: 1.0}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0, damping: 1.0e4}
boundaries: {left: symmetry, right: free, bottom: free, top: free}
fracture:
  G_c: 1.0
  crack_path: {y: 0.5}
  initial_crack: {y: 0.5, from: -0.05, to: 0.05}
# the griffith scene's load rate (0.6 sigma_c settled by 2 ms, then 0.14 sigma_c a
# millisecond), slow enough that the body's lag behind it stays within 2 % of sigma_c
loads:
  - {type: traction, side: top, value: [0.0, 1.5636e5], ramp: 1.0e-3}
  - {type: traction, side: bottom, value: [0.0, -1.5636e5], ramp: 1.0e-3}
  - {type: traction, side: top, value: [0.0, 3.6484e5], start: 2.0e-3, ramp: 1.0e-2}
  - {type: traction, side: bottom, value: [0.0, -3.6484e5], start: 2.0e-3, ramp: 1.0e-2}
time: {dt: auto, t_end: 1.2e-2}
output:
  times: [1.2e-2]
  fields: [displacement, damage]
  history_every: 10
  progress_every: 10.0
