"""What a scene may say: every field with its SI unit, range, choices and default.

A scene written in another unit system (``units``) is validated against this schema with
every range converted to its units, then converted to SI (``pdflow.scene.units``). A
number's SI unit is written here only: its name gives the dimension that converts it
(``pdflow.scene.systems``).

A scene is data. Sections a scene does not need are left out (``None`` once resolved) and
the simulation built from it has nothing of them: no flow section, no flow solver.
"""

import math

from pdflow.scene.schema import (Choice, Flag, ListOf, Mapping, Number, NumberOr, Section,
                                 Tagged, Text, Vector)
from pdflow.scene.systems import SYSTEMS

SIDES = ("left", "right", "bottom", "top")
BOUNDARY_KINDS = ("free", "symmetry", "clamped")
POINT_FIELDS = ("u_x", "u_y", "v_x", "v_y", "dilatation", "pressure", "damage")
FIELD_OUTPUTS = ("displacement", "velocity", "dilatation", "pressure", "damage")

length = Number(unit="m", low=0.0, low_open=True)
time_instant = Number(unit="s", low=0.0)
stress = Number(unit="Pa")
coordinate = Number(unit="m")

DOMAIN = Section({
    "width": length,
    "height": length,
}, doc="the rectangle [0, width] x [0, height]; material points at its cell centres")

GRID = Section({
    "dx": length,
    "m_r": Number(unit="-", low=1.0, high=10.0, low_open=True,
                  doc="horizon delta = m_r dx; need not be an integer"),
    "quadrature": Choice(("moment-fitted", "full-volume"), default="moment-fitted",
                         doc="horizon quadrature; see peridynamics.family"),
    "ranks_along": Choice(("auto", "x", "y"), default="auto",
                          doc="the ranks' layout: auto, PETSc's near-square process grid; x, "
                              "each rank a full-height strip (the cuts are lines x = const, "
                              "so a crack along x stays inside a rank's block); y, the "
                              "transpose. The answer does not depend on it"),
})

# Pa: a thousand times diamond. A stiffer solid (or pore fluid) is a slip of units, and near
# 1e300 Pa the stable-step computation overflows.
STIFFEST = 1.0e15

MATERIAL = Section({
    "E": Number(unit="Pa", low=0.0, high=STIFFEST, low_open=True,
                doc="Young's modulus (drained)"),
    "nu": Number(unit="-", low=0.0, high=0.5, high_open=True, doc="Poisson's ratio"),
    "rho": Number(unit="kg/m^3", low=0.0, low_open=True,
                  doc="mass density (of the mixture, in a saturated scene)"),
    "damping": Number(default=0.0, unit="1/s", low=0.0,
                      doc="mass-proportional damping c: rho a = f + b - rho c v (dynamic "
                          "relaxation to a static answer; 0: none, the paper's dynamics)"),
})

BOUNDARIES = Section({side: Choice(BOUNDARY_KINDS, default="free") for side in SIDES},
                     doc="solid boundary of each side, applied non-locally by ghost layers")

TRACTION = Section({
    "side": Choice(SIDES),
    "value": Vector(2, stress, doc="traction vector (t_x, t_y) on the side, Pa"),
    "start": Number(default=0.0, unit="s", low=0.0, doc="the load switches on at this time"),
    "ramp": Number(default=0.0, unit="s", low=0.0,
                   doc="rise time: linear from 0 at start to the full value at start + ramp, "
                       "constant after; 0: a step at start"),
    "from": Number(default=-math.inf, unit="m", doc="loaded part of the side: start coordinate"),
    "to": Number(default=math.inf, unit="m", doc="loaded part of the side: end coordinate"),
})

BODY_FORCE = Section({
    "value": Vector(2, Number(unit="N/m^3"), doc="body force density (b_x, b_y)"),
    "start": Number(default=0.0, unit="s", low=0.0),
    "ramp": Number(default=0.0, unit="s", low=0.0,
                   doc="rise time: linear from 0 at start to the full value at start + ramp, "
                       "constant after; 0: a step at start"),
})

CRACK_PRESSURE = Section({
    "y": coordinate,
    "value": Number(unit="Pa", doc="pressure on both faces of the crack at y (> 0 opens)"),
    "from": Number(default=0.0, unit="m"),
    "to": Number(unit="m"),
    "start": Number(default=0.0, unit="s", low=0.0),
    "ramp": Number(default=0.0, unit="s", low=0.0,
                   doc="rise time: linear from 0 at start to the full value at start + ramp, "
                       "constant after; 0: a step at start"),
}, doc="applied to the point rows within delta of each face, as a body force")

LOADS = ListOf(Tagged({"traction": TRACTION, "body-force": BODY_FORCE,
                       "crack-pressure": CRACK_PRESSURE}), default=[])

GAUSSIAN_VELOCITY = Section({
    "amplitude": Vector(2, Number(unit="m/s")),
    "center": Vector(2, coordinate),
    "width": length,
}, optional=True, doc="v0(x) = amplitude exp(-|x - center|^2 / width^2)")

INITIAL = Section({"velocity": GAUSSIAN_VELOCITY})

DT_AUTO_FRACTION = 0.9

TIME = Section({
    "dt": NumberOr(Number(unit="s", low=0.0, low_open=True), "auto",
                   doc=f"time step; auto: {DT_AUTO_FRACTION} of the stable bound"),
    "t_end": Number(unit="s", low=0.0, low_open=True),
}, optional=True, doc="needed by a dynamic study")

OUTPUT = Section({
    "times": ListOf(time_instant, default=[], doc="times at which fields are written"),
    "fields": ListOf(Choice(FIELD_OUTPUTS), default=["displacement", "velocity"]),
    "damage_map_times": ListOf(time_instant, default=[], doc="subset of times for the damage "
                                                           "maps (default: all)"),
    "pressure_map_times": ListOf(time_instant, default=[], doc="subset of times for the "
                                                               "pressure maps (default: all)"),
    "history_every": Number(default=1, unit="steps", low=1, integer=True),
    "energy": Flag(default=False, doc="kinetic and strain energy in the history (one more "
                                      "pass over the bonds each history step)"),
    "check_every": Number(default=100, unit="steps", low=1, integer=True,
                          doc="NaN/Inf and blow-up check interval"),
    "tip_bonds": Number(default=0, unit="columns", low=0, integer=True,
                        doc="log when each bond across the crack line breaks in this many "
                            "columns ahead of the initial crack's tip (results.tip_bonds)"),
    "leak_off": Flag(default=False,
                     doc="the fluid the rock's pores take from the crack against Carter's "
                         "estimate (results.leak_off; needs flow, fracture and 0 <= biot < 1)"),
    "progress_every": Number(default=2.0, unit="s of wall time", low=0.0, low_open=True),
    "checkpoint_every": Number(default=0, unit="steps", low=0, integer=True,
                               doc="write checkpoint.h5 every this many steps (0: only on "
                                   "SIGTERM, SIGINT or SIGUSR1); run --restart continues "
                                   "from it"),
})

FLOW_SIDE_KINDS = ("impermeable", "drained")

FLOW = Section({
    "biot": Number(unit="-", low=0.0, high=1.0, doc="Biot coefficient alpha"),
    "porosity": Number(unit="-", low=0.0, high=1.0, low_open=True, doc="n"),
    "grain_bulk_modulus": Number(unit="Pa", low=0.0, low_open=True,
                                 doc="K_s (the paper's K_r)"),
    "fluid_bulk_modulus": Number(unit="Pa", low=0.0, low_open=True, doc="K_w"),
    "storage": Choice(("paper", "biot", "given"), default="biot",
                      doc="paper: (alpha-n)(1-alpha)/K_s + n/K_w (Eq. 2.2.2); "
                          "biot: (alpha-n)/K_s + n/K_w; given: storage_value"),
    "storage_value": Number(default=math.nan, unit="1/Pa", low=0.0, low_open=True),
    "storage_matrix": Choice(("consistent", "lumped"), default="consistent",
                             doc="consistent: the Galerkin S of Eq. 3.1.4; lumped: its row "
                                 "sums (the same volumes, a nodal content, no ringing of the "
                                 "pressure in an impermeable rock beside a crack)"),
    "permeability": Number(unit="m^2", low=0.0, high=1.0, low_open=True,
                           doc="intrinsic permeability k (> 0: the undrained limit is k -> 0)"),
    "viscosity": Number(unit="Pa s", low=0.0, low_open=True, doc="mu_w"),
    "theta": Number(default=0.5, unit="-", low=0.5, high=1.0,
                    doc="theta-method: 0.5 Crank-Nicolson, 1 backward Euler"),
    "coupling": Choice(("fe", "pd", "pd-symmetric"), default="fe",
                       doc="coupling of the two rows (paper Remark 1): fe, the momentum row "
                           "uses the Q of the flow row (energy-consistent); pd, the momentum "
                           "row uses the PD term Q^PD of Eq. 2.14; pd-symmetric, Q^PD in the "
                           "momentum row and its transpose, alpha d(V theta), in the flow row"),
    "coupling_step": Choice(("staggered", "implicit"), default="staggered",
                            doc="staggered: the paper's step, the pressure from the solid's "
                                "last increment (dt bounded by the undrained stiffness "
                                "alpha^2 / S); implicit: the pressure solved with the "
                                "solid's increment of the same step, Newmark's average in "
                                "the momentum row (dt bounded by the drained solid; needs "
                                "coupling fe and fracture.volume_coupling conserved)"),
    "coupling_gamma": Number(default=0.5, unit="-", low=0.5, high=1.5,
                             doc="Newmark's gamma of the implicit coupling's pressure average "
                                 "in the momentum row: 0.5 the trapezoidal (1/4, 1/2, 1/4), "
                                 "second order and undamped; above it the undrained modes the "
                                 "step does not resolve decay (0.6: by 0.82 a step) at a first-"
                                 "order lag of (gamma - 0.5) dt; 1.5 the new pressure alone"),
    "preconditioner": Choice(("bjacobi", "mg"), default=None,
                             doc="short form of solver.pc_type: bjacobi, block Jacobi / "
                                 "ICC(1), fastest on small grids and one rank; mg, pdflow's "
                                 "geometric multigrid, whose iterations do not grow with the "
                                 "ranks or a crack's permeability contrast"),
    "solver": Mapping(key_pattern=r"[a-z][a-z0-9_]*",
                      key_doc="a PETSc option name without the flow_ prefix, such as "
                              "pc_type or ksp_rtol",
                      doc="options of the flow KSP (prefix flow_): pdflow's defaults "
                          "(flow/solver_options.py), then these; the command line "
                          "(-flow_pc_type mg) wins over both"),
    "boundaries": Section({side: Choice(FLOW_SIDE_KINDS, default="impermeable")
                           for side in SIDES}),
    "drained_pressure": Number(default=0.0, unit="Pa", doc="p on drained sides"),
    "initial_pressure": Number(default=0.0, unit="Pa",
                               doc="in-situ pore pressure p0 at t = 0, balanced by an in-situ "
                                   "total stress -p0 I: the solid moves under the excess "
                                   "p - p0; the cavitation floor applies to p"),
    "min_pressure": Number(default=-math.inf, unit="Pa",
                           doc="cavitation floor: where the flow step would take p below it, "
                               "p stays there and the vapour's volume enters the balance "
                               "(volume_cavitated); none by default (the paper's)"),
    "cavitation": Choice(("split", "complementarity"), default="split",
                         doc="how the floor is met: split, the pressure raised to it after the "
                             "solve and the volume that takes made vapour; complementarity, "
                             "p >= floor, vapour >= 0 and their product zero solved in the "
                             "step (an active set: the vapour a source in the step's rows, "
                             "its nodes' neighbours' fluxes with it)"),
    "sources": ListOf(Section({
        "at": Vector(2, coordinate),
        "rate": Number(unit="m^2/s", doc="volume rate per unit thickness, constant"),
        "start": Number(default=0.0, unit="s", low=0.0),
        "ramp": Number(default=0.0, unit="s", low=0.0,
                       doc="rise time: linear from 0 at start to the full value at start + ramp, "
                           "constant after; 0: a step at start"),
    }), default=[]),
}, optional=True, doc="pore fluid; a scene without it is dry and builds no flow solver",
   missing_hint="a flow section makes the scene saturated (an injection in flow.sources "
                "too) and needs all the fluid properties")

FRACTURE = Section({
    "G_c": Number(unit="J/m^2", low=0.0, low_open=True, doc="critical energy release rate"),
    "critical_stretch": Choice(("consistent", "printed"), default="consistent",
                               doc="Eq. 2.24 with the 2D constants (paper-notes 2.3-2.4) "
                                   "or as printed"),
    "crack_path": Section({"y": coordinate}, optional=True,
                          doc="bonds may break only where they cross the line y"),
    "initial_crack": Section({"y": coordinate, "from": coordinate, "to": coordinate},
                             optional=True, doc="bonds across y with midpoint x in [from, to] "
                                                "are broken at t = 0"),
    "propagate": Flag(default=True, doc="false: no bond breaks (a fixed initial crack)"),
    "crack_threshold": Number(default=0.5, unit="-", low=0.0, high=1.0, low_open=True,
                              doc="a column is cracked when this share of the bonds across "
                                  "the crack line there is broken"),
    "c1": Number(default=0.25, unit="-", low=0.0, high=1.0,
                 doc="reservoir where element damage <= c1 (reconstruction)"),
    "c2": Number(default=0.35, unit="-", low=0.0, high=1.0,
                 doc="fracture where element damage >= c2 (reconstruction)"),
    "permeability_law": Choice(("cubic", "transmissivity"), default="cubic",
                               doc="k_f = a^2/12, or a^3/(12 dx)"),
    "volume_coupling": Choice(("paper", "conserved"), default="paper",
                              doc="paper: fracture elements drop the flow row's volumetric "
                                  "term (Eq. 2.2.3) while the momentum row keeps alpha_f = "
                                  "1; conserved: the flow row is the rate of the fluid "
                                  "content s p + alpha eps_v with the momentum row's alpha "
                                  "and the crack's film storage a / (dx K_w) over the "
                                  "rock's, so the crack's opening is paid for by fluid"),
    "flow_update_every": Number(default=1, unit="steps", low=1, integer=True,
                                doc="how often the fractured elements' properties follow "
                                    "damage and aperture"),
}, optional=True, doc="bond breaking; a scene without it builds no breaking")

PROBE = Section({
    "name": Text(),
    "field": Choice(POINT_FIELDS),
    "at": Vector(2, coordinate),
})

WAVE_SPEED = Section({
    "probes": ListOf(Text(), min_length=2, doc="two probes of a velocity component"),
}, doc="arrival time at each probe (first crossing of half its peak); speed between them")

CONSOLIDATION_ERROR = Section({
    "displacement_probe": Text(default="u_top"),
    "pressure_probe": Text(default="p_bottom"),
    "inversion": Choice(("durbin", "dehoog"), default="durbin"),
}, doc="errors of the probes against the exact u-p column (pdflow.analysis.consolidation)")

RESULTS = ListOf(Tagged({"wave-speed": WAVE_SPEED, "consolidation-error": CONSOLIDATION_ERROR}),
                 default=[])

PATCH_TEST = Section({
    "strains": Section({
        "isotropic": Vector(3, Number(unit="-"), default=[1e-4, 1e-4, 0.0]),
        "uniaxial": Vector(3, Number(unit="-"), default=[1e-4, 0.0, 0.0]),
        "shear": Vector(3, Number(unit="-"), default=[0.0, 0.0, 1e-4]),
    }, doc="(eps_xx, eps_yy, eps_xy) of each homogeneous strain"),
}, optional=True)

SCENE = Section({
    "name": Text(pattern=r"[A-Za-z0-9_][A-Za-z0-9_.+-]*",
                 pattern_doc="a plain folder name (letters, digits, _ . + -, not starting "
                             "with .)",
                 doc="also the default output folder pdflow-out/<name>"),
    "description": Text(default=""),
    "units": Choice(tuple(SYSTEMS), default="SI",
                    doc="the units of every number of the scene: SI, or mm, ms, MPa "
                        "(converted to SI on load by pdflow.scene.units)"),
    "study": Choice(("dynamic", "patch-test"), default="dynamic"),
    "domain": DOMAIN,
    "grid": GRID,
    "material": MATERIAL,
    "flow": FLOW,
    "fracture": FRACTURE,
    "boundaries": BOUNDARIES,
    "loads": LOADS,
    "initial": INITIAL,
    "time": TIME,
    "output": OUTPUT,
    "probes": ListOf(PROBE, default=[]),
    "results": RESULTS,
    "patch_test": PATCH_TEST,
})
