name: free-vibration
description: A free square body set vibrating by a smooth initial velocity (energy test).
domain: {width: 0.1, height: 0.1}
grid: {dx: 0.0025, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
boundaries: {left: free, right: free, bottom: free, top: free}
initial:
  velocity: {amplitude: [0.1, 0.05], center: [0.04, 0.055], width: 0.02}
time: {dt: 5.0e-7, t_end: 5.0e-3}
output: {history_every: 20, energy: true, progress_every: 30.0}
