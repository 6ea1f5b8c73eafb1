name: consolidation-mm-ms-MPa
description: >-
  The consolidation scene written in mm, ms and MPa (units: mm-ms-MPa): converted to SI on
  load, it is the same scene, number for number, and gives the same answer.
units: mm-ms-MPa
# Every value is that of consolidation.yaml in mm, ms, MPa and their derived units
# (pdflow.scene.units): density g/mm^3 = 1e6 kg/m^3, permeability mm^2, viscosity MPa ms.
domain: {width: 90.0, height: 3000.0}       # mm
grid: {dx: 7.5, m_r: 2.0}                   # delta = 15 mm
material:
  E: 254.4231                               # MPa (254.4231e6 Pa)
  nu: 0.298077
  rho: 1.884e-3                             # g/mm^3 (1884 kg/m^3)
flow:
  biot: 0.7883
  porosity: 0.48
  grain_bulk_modulus: 11.0e3                # MPa
  fluid_bulk_modulus: 3.3e3                 # MPa
  storage: paper
  permeability: 3.55e-6                     # mm^2 (3.55e-12 m^2)
  viscosity: 1.0e-6                         # MPa ms (1e-3 Pa s)
  theta: 0.5
  coupling: fe
  boundaries: {left: impermeable, right: impermeable, bottom: impermeable, top: drained}
boundaries: {left: symmetry, right: symmetry, bottom: symmetry, top: free}
loads:
  - {type: traction, side: top, value: [0.0, -1.0e-6], start: 0.0}   # MPa (1 Pa)
time: {dt: 5.0e-3, t_end: 20.0}             # ms
output:
  times: [5.0, 10.0, 15.0, 20.0]            # ms
  fields: [displacement, velocity, pressure]
  history_every: 4
probes:
  - {name: u_top, field: u_y, at: [45.0, 3000.0]}
  - {name: p_bottom, field: pressure, at: [45.0, 0.0]}
results:
  - {type: consolidation-error}
