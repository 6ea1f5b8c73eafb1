name: consolidation-consistent
description: >-
  Dynamic consolidation of a 3 m saturated column under a sudden 1 Pa load (paper section 4,
  consistent Biot coefficient alpha = 1 - K/K_s = 0.981 and S = (alpha - n)/K_s + n/K_w), against the exact u-p solution.
units: SI
# Column after Schanz & Cheng (2000): L = 3 m, top drained and loaded, bottom fixed and
# impermeable, sides held normally and impermeable (symmetry: exact 1D). The 2D width is not
# stated in the paper; with symmetry sides it does not change the answer (reconstruction).
domain: {width: 0.09, height: 3.0}          # m
grid: {dx: 0.0075, m_r: 2.0}                # delta = 15 mm
material:
  # drained skeleton of Schanz & Cheng's soil: K = 210 MPa, G = 98 MPa
  E: 254.4231e6                             # Pa = 9 K G / (3 K + G)
  nu: 0.298077                              # (3 K - 2 G) / (2 (3 K + G)), printed as 0.3
  rho: 1884.0                               # kg/m^3, mixture: 0.52 x 2700 + 0.48 x 1000
flow:
  biot: 0.980909                            # 1 - K/K_s = 1 - 210 MPa / 11 GPa (paper-notes 2.1)
  porosity: 0.48
  grain_bulk_modulus: 11.0e9                # K_r of Table 1
  fluid_bulk_modulus: 3.3e9
  storage: biot                             # (alpha - n)/K_s + n/K_w (paper-notes 2.2)
  permeability: 3.55e-12                    # m^2, k / mu_w = 3.55e-9 m^4/(N s)
  viscosity: 1.0e-3                         # Pa s
  theta: 0.5
  coupling: fe
  boundaries: {left: impermeable, right: impermeable, bottom: impermeable, top: drained}
boundaries: {left: symmetry, right: symmetry, bottom: symmetry, top: free}
loads:
  - {type: traction, side: top, value: [0.0, -1.0], start: 0.0}   # Pa, sudden compression
# The paper's dt = 1e-5 s is above the stable limit of the saturated column (6.3e-6 s here
# for the FE coupling at dx = 7.5 mm): pdflow refuses it.
time: {dt: 5.0e-6, t_end: 0.02}
output:
  times: [0.005, 0.01, 0.015, 0.02]
  fields: [displacement, velocity, pressure]
  history_every: 4
probes:
  - {name: u_top, field: u_y, at: [0.045, 3.0]}
  - {name: p_bottom, field: pressure, at: [0.045, 0.0]}
results:
  - {type: consolidation-error}
