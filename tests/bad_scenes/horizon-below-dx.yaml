# expect: grid.m_r = 0.8: allowed range is (1, 10]
name: horizon-below-dx
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 0.8}
material: {E: 1.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
