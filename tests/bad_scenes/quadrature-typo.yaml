# expect: grid.quadrature = 'moment-fited': must be one of moment-fitted, full-volume (did you mean 'moment-fitted'?)
name: quadrature-typo
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 2.0, quadrature: moment-fited}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
