# expect: loads = {'side': 'left', 'type': 'traction'
name: loads-as-mapping
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
loads:                                  # one load, but loads is a list
  type: traction
  side: left
  value: [1.0e6, 0.0]
