# expect: unknown key 'materail' at the top level of the scene; did you mean 'material'?
name: unknown-key
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 2.0}
materail: {E: 1.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
