# expect: material.nu = 0.5: allowed range is [0, 0.5)
name: nu-at-half
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.5, rho: 1000.0}   # incompressible: no plane-strain PD solid
time: {dt: 1.0e-7, t_end: 1.0e-5}
