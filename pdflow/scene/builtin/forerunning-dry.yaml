name: forerunning-dry
description: >-
  Case 1 of the paper (section 6): dry specimen with a central crack opened by 15 MPa on its
  faces near the centre; crack growth along the centreline with forerunning.
units: SI
# Right half of the specimen (symmetry at x = 0). W x H = 4.0 x 0.4 m, 2 a0 = 0.1 m and the
# loaded length are reconstructions (paper-notes rows 1-3); the crack runs on y = H/2 only.
domain: {width: 2.0, height: 0.4}           # m (half of W = 4 m: a tip at c_R stays inside to 1 ms)
grid: {dx: 0.0025, m_r: 2.0}                # delta = 5 mm (stated)
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}   # Table 2
boundaries: {left: symmetry, right: free, bottom: clamped, top: clamped}   # outer: reconstruction
fracture:
  G_c: 1.0                                  # J/m^2 (Table 2)
  critical_stretch: consistent              # 1.567e-4; the printed formula gives 1.668e-4
  crack_path: {y: 0.2}                      # bonds break only across the centreline (stated)
  initial_crack: {y: 0.2, from: -0.05, to: 0.05}   # full crack [-a0, a0], a0 = 50 mm
loads:
  - {type: crack-pressure, y: 0.2, value: 15.0e6, from: 0.0, to: 0.025}  # Pa, x in [0, 25 mm]
time: {dt: 1.0e-7, t_end: 1.0e-3}           # s (stated)
output:
  times: [2.77e-4, 4.42e-4, 8.0e-4, 1.0e-3]  # the paper's Fig. 6.1
  fields: [displacement, damage]
  history_every: 20
  progress_every: 10.0
