name: sneddon
description: >-
  Verification: Sneddon's pressurised crack. A fixed (unbreakable) central crack of half-length
  a = 50 mm under a face pressure of 1 MPa in a dry plane-strain body 20 times larger,
  brought to rest by mass-proportional damping; opening profile and volume against
  w(x) = 4 p (1 - nu^2) sqrt(a^2 - x^2) / E.
units: SI
# Right half (symmetry at x = 0) of a 2 x 2 m body, the crack on y = 1 m. Free outer sides
# at 20 a: there the finite body's share of the error is below the discretisation's at
# dx = 2.5 mm (the size study in docs/verification.md).
domain: {width: 1.0, height: 2.0}
grid: {dx: 0.0025, m_r: 2.0}
# damping c ~ 2 omega of the body's slowest modes (c_p / (4 x 2 m)): the static answer in a
# few of their periods
material: {E: 10.0e9, nu: 0.25, rho: 1000.0, damping: 5.0e3}
boundaries: {left: symmetry, right: free, bottom: free, top: free}
fracture:
  G_c: 1.0
  propagate: false
  initial_crack: {y: 1.0, from: -0.05, to: 0.05}
loads:
  - {type: crack-pressure, y: 1.0, value: 1.0e6, from: 0.0, to: 0.05}
time: {dt: auto, t_end: 8.0e-3}
output:
  times: [4.0e-3, 6.0e-3, 8.0e-3]
  fields: [displacement, damage]
  history_every: 20
  progress_every: 10.0
