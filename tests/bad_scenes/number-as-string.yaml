# expect: grid.dx = '2.5 mm': must be a number in (0, inf) m
name: number-as-string
domain: {width: 0.1, height: 0.05}
grid: {dx: 2.5 mm, m_r: 2.0}          # units belong in the docs, not the value
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
