# expect: material.E = nan: must be a finite number in (0, 1e+15] Pa
name: modulus-nan
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: .nan, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
