# expect: unknown key 0.0001 in output; valid keys: times, fields
name: numeric-key
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
output:
  times: [0.0, 1.0e-5]
  0.0001: displacement                  # a time where a field name belongs
