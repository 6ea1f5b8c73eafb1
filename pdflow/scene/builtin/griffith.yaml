name: griffith
description: >-
  Verification: Griffith's pressurised crack. Sneddon's crack (a = 50 mm, body ten times
  larger, dry, damped to rest), now breakable along its line, under a face pressure raised
  slowly through p_c = K_Ic / sqrt(pi a), K_Ic = sqrt(G_c E / (1 - nu^2)): the pressure at
  which it starts to grow against p_c (2.606e5 Pa for Table 2's E, nu, G_c), and the pressure at
  which it has grown by a horizon against LEFM's.
units: SI
domain: {width: 0.5, height: 1.0}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0, damping: 1.0e4}
boundaries: {left: symmetry, right: free, bottom: free, top: free}
fracture:
  G_c: 1.0
  crack_path: {y: 0.5}
  initial_crack: {y: 0.5, from: -0.05, to: 0.05}
# 0.6 p_c, settled by 2 ms, then a slow rise of 2.45 p_c over 17.5 ms: 0.14 p_c a millisecond,
# slow against the damped body's settling (a few tenths of a millisecond), and on to 3 p_c,
# past the load at which the crack, loaded on its initial faces only, has grown by a horizon
loads:
  - {type: crack-pressure, y: 0.5, value: 1.5636e5, from: 0.0, to: 0.05, ramp: 1.0e-3}
  - {type: crack-pressure, y: 0.5, value: 6.3847e5, from: 0.0, to: 0.05, start: 2.0e-3,
     ramp: 1.75e-2}
time: {dt: auto, t_end: 1.95e-2}
output:
  times: [1.95e-2]
  fields: [displacement, damage]
  history_every: 10
  progress_every: 10.0
