# expect: study = dynamic needs a time section with dt and t_end
name: no-time-section
domain: {width: 0.1, height: 0.05}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
