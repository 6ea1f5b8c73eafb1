# expect: unknown key 'dt' at the top level of the scene; did you mean 'time.dt'?
name: key-at-wrong-level
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
dt: 1.0e-7
time: {t_end: 1.0e-5}
