name: elastic-wave
description: >-
  Step load travelling along a long strip with its sides held in their normal direction
  (uniaxial strain); probes give the arrival times and the P-wave speed sqrt((lambda+2mu)/rho).
units: SI
domain: {width: 1.0, height: 0.02}          # m
grid: {dx: 0.0025, m_r: 2.0}                # m, -
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}  # Pa, -, kg/m^3 (Table 2 of the paper)
boundaries: {left: free, right: free, bottom: symmetry, top: symmetry}
loads:
  - {type: traction, side: left, value: [1.0e6, 0.0], start: 0.0}   # Pa, a compressive step
time: {dt: 5.0e-7, t_end: 2.5e-4}           # s; the front reaches x = 0.87 m at t_end
output:
  times: [0.0, 5.0e-5, 1.0e-4, 1.5e-4, 2.0e-4, 2.5e-4]
  fields: [displacement, velocity, dilatation]
  history_every: 1
probes:
  - {name: v_x_near, field: v_x, at: [0.2, 0.01]}
  - {name: v_x_far, field: v_x, at: [0.7, 0.01]}
  - {name: u_x_near, field: u_x, at: [0.2, 0.01]}
  - {name: u_x_far, field: u_x, at: [0.7, 0.01]}
results:
  - {type: wave-speed, probes: [v_x_near, v_x_far]}
