# expect: results[0] (wave-speed): probes 'a' and 'b' are less than grid.dx apart
name: wave-speed-one-point
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
probes:
  - {name: a, field: v_x, at: [0.05, 0.025]}
  - {name: b, field: v_x, at: [0.051, 0.025]}
results:
  - {type: wave-speed, probes: [a, b]}
