# expect: time.t_end = inf: must be a finite number in (0, inf) s
name: end-time-infinite
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: .inf}       # run until stopped
