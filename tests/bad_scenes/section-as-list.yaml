# expect: grid = [0.0025, 2.0]: must be a mapping of keys to values
name: section-as-list
domain: {width: 0.1, height: 0.05}
grid: [0.0025, 2.0]                     # dx and m_r without their names
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
