# expect: time.dt = 1.2e-06 s is above the stable limit
name: dt-above-bound
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.2e-6, t_end: 1.0e-4}
