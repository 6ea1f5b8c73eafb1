# expect: output.leak_off = true needs 0 <= flow.biot < 1 (got 1)
name: leak-off-with-biot-one
domain: {width: 0.1, height: 0.1}
grid: {dx: 0.01, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
flow: {biot: 1.0, porosity: 0.2, permeability: 1.0e-15, grain_bulk_modulus: 3.6e10,
       fluid_bulk_modulus: 2.2e9, viscosity: 1.0e-3}
fracture: {G_c: 1.0, crack_path: {y: 0.05}}
time: {dt: auto, t_end: 1.0e-5}
output: {leak_off: true}
