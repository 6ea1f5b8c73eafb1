# expect: results[0]: 'v_far' is not a probe (v_near)
name: result-of-unknown-probe
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
probes:
  - {name: v_near, field: v_x, at: [0.02, 0.025]}
results:
  - {type: wave-speed, probes: [v_near, v_far]}
