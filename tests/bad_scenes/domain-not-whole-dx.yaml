# expect: domain.width = 0.101 m is not a whole number of grid.dx = 0.0025 m
name: domain-not-whole-dx
domain: {width: 0.101, height: 0.05}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
