# expect: material.E = 1e+19 Pa: allowed range is (0, 1e+15] Pa
name: modulus-unit-slip
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e18, nu: 0.25, rho: 1000.0}   # 10 GPa is 10.0e9 Pa
time: {dt: 1.0e-7, t_end: 1.0e-5}
