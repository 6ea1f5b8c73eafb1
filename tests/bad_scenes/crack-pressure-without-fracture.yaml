# expect: loads[0] (crack-pressure) at y = 0.025 m needs a crack there
name: crack-pressure-without-fracture
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
loads:
  - {type: crack-pressure, y: 0.025, value: 1.0e6, from: 0.0, to: 0.02}
