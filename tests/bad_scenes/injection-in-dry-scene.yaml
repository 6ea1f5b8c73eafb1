# expect: unknown key 'sources' at the top level of the scene; did you mean 'flow.sources'?
name: injection-in-dry-scene
domain: {width: 0.1, height: 0.05}        # m
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
time: {dt: 1.0e-7, t_end: 1.0e-5}
sources:                                # an injection, but the scene has no fluid
  - {at: [0.0, 0.025], rate: 0.5}
