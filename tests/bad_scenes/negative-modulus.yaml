# expect: material.E = -1000000000.0 Pa: allowed range is (0, 1e+15] Pa
name: negative-modulus
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: -1.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
