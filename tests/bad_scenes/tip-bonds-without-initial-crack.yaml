# expect: output.tip_bonds = 3: the log is of the bonds ahead of fracture.initial_crack's tip
name: tip-bonds-without-initial-crack
domain: {width: 0.1, height: 0.1}
grid: {dx: 0.01, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
fracture: {G_c: 1.0, crack_path: {y: 0.05}}
time: {dt: auto, t_end: 1.0e-5}
output: {tip_bonds: 3}
