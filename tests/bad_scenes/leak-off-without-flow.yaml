# expect: output.leak_off = true: the leak-off is of a crack's fluid into the rock; this scene needs both a flow and a fracture section
name: leak-off-without-flow
domain: {width: 0.1, height: 0.1}
grid: {dx: 0.01, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
fracture: {G_c: 1.0, crack_path: {y: 0.05}}
time: {dt: auto, t_end: 1.0e-5}
output: {leak_off: true}
