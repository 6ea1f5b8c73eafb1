# expect: material is missing the required keys E, nu, rho
name: missing-material
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 2.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
