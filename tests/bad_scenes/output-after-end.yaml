# expect: output.times[2] = 2e-05 s: must lie in [0, t_end = 1e-05] s
name: output-after-end
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
output:
  times: [0.0, 1.0e-5, 2.0e-5]
