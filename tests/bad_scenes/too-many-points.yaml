# expect: has 4e+11 material points; at most 1.07e+09 are supported
name: too-many-points
domain: {width: 1.0, height: 0.4}
grid: {dx: 1.0e-6, m_r: 2.0}          # a micrometre: meant 1.0e-3
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: auto, t_end: 1.0e-5}
