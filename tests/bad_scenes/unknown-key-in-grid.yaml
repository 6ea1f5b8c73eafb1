# expect: unknown key 'mr' in grid; did you mean 'm_r'?
name: unknown-key-in-grid
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, mr: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
