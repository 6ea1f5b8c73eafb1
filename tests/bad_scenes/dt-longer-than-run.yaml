# expect: time.dt = 1e-05 s is longer than time.t_end = 1e-06 s
name: dt-longer-than-run
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-5, t_end: 1.0e-6}     # the two swapped
