"""Fracture verification: pdflow's built-in sneddon, griffith and kgd scenes against their
exact solutions (``pdflow.analysis.fracture_exact``), from what a run writes.

Each ``measure_*`` takes a finished run (``runs.Run``) and returns rows of the verification
table: the scene, the quantity, its exact value, pdflow's, the relative error, dx and the
run's wall time (and m_r). What each compares:

- sneddon: the opening of the column beside the symmetry line (x = dx/2) and the crack's
  opening volume (half model: half of 2 pi p a^2 / E'), at the end of the damped run;
- griffith, griffith-tension: the face pressure (remote tension) at the first broken bond
  against p_c = K_Ic / sqrt(pi a), divided by Tada's strip factor for the body's finite
  width, and at a growth of the main crack by one horizon against LEFM's load for that
  length (p_c under remote tension; stable growth beyond the loaded faces under pressure);
- forerunning-dry (with output.energy): the energy its breaking bonds dissipated per unit of
  new crack length against G_c;
- kgd: at the end time, the half-length (the main crack's tip: its broken bonds), the open
  length (opened by a tenth of w(0) or more), the inlet opening (x = dx/2) and the inlet net
  pressure (the p_inlet probe) against the zero-toughness similarity solution, and the
  crack's volume against the injected one;
- kgd-toughness, kgd-transition: the same quantities against the similarity solution with
  the scene's toughness and viscosity (``kgd_mk.kgd_mk``); kgd-toughness's K = 4.1
  is near the K-vertex (zero viscosity: the critical Griffith crack that holds the injected
  volume, ``kgd_toughness_exact``), which is 1.0 % long in l and 3.1 % low in p(0) there.
"""

import numpy as np

from pdflow.analysis import fracture_exact as exact
from pdflow.analysis import kgd_mk as mk
from pdflow.loads import ramp_factor

# the history's quantities of the KGD comparison, and their exact counterparts
KGD_QUANTITIES = (("half-length (broken bonds)", "crack_length", "l"),
                  ("open length (w > w(0)/10)", "crack_open_length", "l_open"),
                  ("inlet opening", "crack_mouth_opening", "w0"),
                  ("inlet net pressure", "p_inlet", "p0"))


def plane_strain_modulus(scene):
    m = scene["material"]
    return m["E"] / (1.0 - m["nu"] ** 2)


def row(run, scene, quantity, exact_value, value, model=None):
    """One table row; the wall time is the run's own clock, so a reread run reports the same."""
    name = scene["name"] + (f" ({model})" if model else "")
    return {"scene": name, "quantity": quantity, "exact": float(exact_value),
            "pdflow": float(value), "error": float(value / exact_value - 1.0),
            "dx": scene["grid"]["dx"], "m_r": scene["grid"]["m_r"],
            "wall_time": run.summary()["wall_time"]}


def initial_half_length(scene):
    return scene["fracture"]["initial_crack"]["to"]


def face_pressure(scene, t):
    """The crack-face pressure of the scene's loads at time t."""
    return sum(load["value"] * ramp_factor(t, load["start"], load["ramp"])
               for load in scene["loads"] if load["type"] == "crack-pressure")


def measure_sneddon(run, scene):
    h = run.history()
    a, dx, E_prime = initial_half_length(scene), scene["grid"]["dx"], plane_strain_modulus(scene)
    p = face_pressure(scene, h["time"][-1])
    return [row(run, scene, "opening at x = dx/2",
                exact.sneddon_opening(0.5 * dx, a, p, E_prime), h["crack_mouth_opening"][-1]),
            row(run, scene, "crack volume", 0.5 * exact.sneddon_volume(a, p, E_prime),
                h["volume_crack"][-1])]


def griffith_exact(scene):
    a, E_prime = initial_half_length(scene), plane_strain_modulus(scene)
    b = 0.5 * 2.0 * scene["domain"]["width"]          # half of the full body's width
    return exact.griffith_pressure(scene["fracture"]["G_c"], E_prime, a) / \
        exact.strip_factor(a, b)


def remote_tension(scene, t):
    """The normal traction on the top side of the scene's loads at time t."""
    return sum(load["value"][1] * ramp_factor(t, load["start"], load["ramp"])
               for load in scene["loads"] if load["type"] == "traction" and load["side"] == "top")


def griffith_load(scene, t):
    """The load that sets K of the griffith scenes: face pressure or remote tension."""
    return face_pressure(scene, t) + remote_tension(scene, t)


def load_at_first_broken_bond(h, scene):
    broken = np.flatnonzero(h["broken_bonds"] > 0)
    return griffith_load(scene, h["time"][broken[0]]) if broken.size else np.nan


def load_at_growth(h, scene, advance):
    """The load when the main crack is ``advance`` longer than at the start."""
    grown = np.flatnonzero(h["crack_length"] - h["crack_length"][0] >= advance - 1e-12)
    return griffith_load(scene, h["time"][grown[0]]) if grown.size else np.nan


def griffith_growth_exact(scene, advance):
    """LEFM's load for the crack grown by ``advance``: p_c under remote tension (unstable
    growth), p_c times partly_loaded_growth_factor under the fixed face load (stable)."""
    p_c, a = griffith_exact(scene), initial_half_length(scene)
    if face_pressure(scene, scene["time"]["t_end"]) > 0.0:
        return p_c * exact.partly_loaded_growth_factor(a, a + advance)
    return p_c


def measure_griffith(run, scene):
    """The load at the first broken bond (a lattice event: at a fixed horizon it falls as
    the bonds shorten) and at a growth of one horizon (the crack's), against LEFM."""
    h = run.history()
    delta = scene["grid"]["dx"] * scene["grid"]["m_r"]
    return [row(run, scene, "load at the first broken bond", griffith_exact(scene),
                load_at_first_broken_bond(h, scene)),
            row(run, scene, "load at growth by delta", griffith_growth_exact(scene, delta),
                load_at_growth(h, scene, delta))]


def tip_column_loads(run, scene):
    """Per column ahead of the initial tip (``output.tip_bonds``), over LEFM's load: when its
    first bond broke, its shortest bond, its broken share reached the crack observer's
    threshold (the column counts as cracked), and its last bond; nan for what did not break
    (a bond broken from the start counts as broken at t = 0)."""
    p_c, threshold = griffith_exact(scene), scene["fracture"]["crack_threshold"]
    bonds = run.summary()["results"]["tip_bonds"]

    def load(t):
        return griffith_load(scene, t) / p_c if np.isfinite(t) else np.nan
    rows = []
    for column in sorted({b["column"] for b in bonds}):
        mine = [b for b in bonds if b["column"] == column]
        times = np.array([np.inf if b["time"] is None else b["time"] for b in mine])
        weights = np.array([b["weight"] for b in mine])
        shortest = min(b["length"] for b in mine)
        order = np.argsort(times, kind="stable")
        share = np.cumsum(weights[order]) / weights.sum()
        cracked = times[order][np.searchsorted(share, threshold - 1e-12)]
        short = min(t for t, b in zip(times, mine) if b["length"] == shortest)
        rows.append({"column": column, "bonds": len(mine), "first": load(times.min()),
                     "shortest": load(short), "cracked": load(cracked),
                     "last": load(times.max())})
    return rows


def kgd_rate(scene):
    """Q0, the total rate of both wings: twice the half model's source."""
    return 2.0 * sum(source["rate"] for source in scene["flow"]["sources"])


def kgd_exact(scene, t, dx):
    """The similarity solution at t: l, and the opening and net pressure at x = dx/2."""
    E_prime, mu, Q0 = plane_strain_modulus(scene), scene["flow"]["viscosity"], kgd_rate(scene)
    solution = exact.kgd_viscosity(E_prime, mu, Q0, t)
    solution["w0"] = float(exact.kgd_opening(0.5 * dx, E_prime, mu, Q0, t))
    solution["p0"] = float(exact.kgd_net_pressure(0.5 * dx, E_prime, mu, Q0, t))
    solution["l_open"] = open_length(solution["l"], solution["w0"],
                                     lambda x: exact.kgd_opening(x, E_prime, mu, Q0, t))
    return solution


def kgd_toughness_exact(scene, t, dx):
    """The K-vertex at t: l, the opening and net pressure at x = dx/2, the open length."""
    E_prime, Q0 = plane_strain_modulus(scene), kgd_rate(scene)
    K_Ic = exact.toughness(scene["fracture"]["G_c"], E_prime)
    solution = exact.kgd_toughness_vertex(E_prime, K_Ic, Q0, t)
    solution["w0"] = float(exact.kgd_toughness_opening(0.5 * dx, E_prime, K_Ic, Q0, t))
    solution["p0"] = solution["p"]
    solution["l_open"] = open_length(solution["l"], solution["w0"],
                                     lambda x: exact.kgd_toughness_opening(x, E_prime, K_Ic,
                                                                           Q0, t))
    return solution


def kgd_mk_exact(scene, t, dx):
    """The similarity solution with the scene's toughness and viscosity at t: l, the opening
    and net pressure at x = dx/2, the open length."""
    E_prime, mu, Q0 = plane_strain_modulus(scene), scene["flow"]["viscosity"], kgd_rate(scene)
    K_Ic = exact.toughness(scene["fracture"]["G_c"], E_prime)
    solution = mk.kgd_mk(E_prime, mu, Q0, K_Ic, t)
    solution["w0"] = float(mk.kgd_mk_opening(0.5 * dx, E_prime, mu, Q0, K_Ic, t))
    solution["p0"] = float(mk.kgd_mk_net_pressure(0.5 * dx, E_prime, mu, Q0, K_Ic, t))
    solution["l_open"] = open_length(solution["l"], solution["w0"],
                                     lambda x: mk.kgd_mk_opening(x, E_prime, mu, Q0, K_Ic, t))
    return solution


#: the exact solution of each KGD scene: (the similarity solution it is compared with, at t)
KGD_VERTICES = {"kgd": ("zero-toughness similarity (M-vertex)", kgd_exact),
                "kgd-toughness": ("similarity solution at its K = 4.1 (MK)", kgd_mk_exact),
                "kgd-transition": ("similarity solution at its K = 2 (MK)", kgd_mk_exact)}


def crack_opening_profile(run, scene, y):
    """(t, x, w) at the run's last output time: the opening across the line y, the jump of
    u_y between the rows of nodes beside it, at the column centres (negative jumps as 0)."""
    import h5py
    from pdflow.io.fields import read_field
    with h5py.File(run.out / "fields.h5", "r") as f:
        times = f["times"][()]
    u = read_field(run.out / "fields.h5", "displacement", len(times) - 1)
    dx = scene["grid"]["dx"]
    below = int(np.floor(y / dx - 0.5))
    w = np.maximum(u[below + 1, :, 1] - u[below, :, 1], 0.0)
    return float(times[-1]), (np.arange(w.size) + 0.5) * dx, w


def kgd_exact_opening(scene, x, t):
    """The opening w(x, t) of a KGD scene's reference solution (zero beyond its tip)."""
    E_prime, mu, Q0 = plane_strain_modulus(scene), scene["flow"]["viscosity"], kgd_rate(scene)
    if kgd_vertex(scene)[1] is kgd_exact:
        return exact.kgd_opening(x, E_prime, mu, Q0, t)
    K_Ic = exact.toughness(scene["fracture"]["G_c"], E_prime)
    return mk.kgd_mk_opening(x, E_prime, mu, Q0, K_Ic, t)


def kgd_vertex(scene):
    """(name, exact(scene, t, dx)) of a KGD scene, by its name."""
    return KGD_VERTICES[scene["name"]]


def open_length(l, w0, opening, fraction=None):
    """Where the exact opening falls to ``fraction`` (the crack opening observer's) of w0."""
    from scipy.optimize import brentq
    from pdflow.observers.crack_opening import OPEN_FRACTION
    share = OPEN_FRACTION if fraction is None else fraction
    return brentq(lambda x: float(opening(x)) - share * w0, 0.0, l * (1.0 - 1e-12))


def measure_kgd(run, scene):
    h = run.history()
    t, dx = h["time"][-1], scene["grid"]["dx"]
    model = scene["fracture"]["volume_coupling"]
    solution = kgd_vertex(scene)[1](scene, t, dx)
    rows = [row(run, scene, quantity, solution[key], h[column][-1], model)
            for quantity, column, key in KGD_QUANTITIES]
    rows.append(row(run, scene, "crack volume / injected", 1.0,
                    h["volume_crack"][-1] / h["volume_injected"][-1], model))
    return rows


def kgd_toughness(scene):
    E_prime = plane_strain_modulus(scene)
    K_Ic = exact.toughness(scene["fracture"]["G_c"], E_prime)
    return exact.kgd_toughness_number(K_Ic, E_prime, scene["flow"]["viscosity"],
                                      kgd_rate(scene))


def kgd_effective_toughness(scene, length_ratio):
    """K_eff / K: the toughness number whose similarity solution is ``length_ratio`` times as
    long as the scene's (l = gamma(K) L, L fixed by the rate, the fluid and E'); NaN where the
    scene's K is below the MK solution's range (0.5) or the length needs K_eff < 0.5."""
    from scipy.optimize import brentq
    K = kgd_toughness(scene)
    if K < 0.5:
        return float("nan")
    target = mk.kgd_mk_similarity(K)["gamma"] * length_ratio
    gap = lambda k: mk.kgd_mk_similarity(k)["gamma"] - target  # noqa: E731
    if gap(0.5) < 0.0:
        return float("nan")
    return float(brentq(gap, 0.5, 100.0, xtol=1e-5) / K)


def fracture_energy(h, initial_length):
    """(times, dissipated energy D = W_ext - (E - E(0)) [J/m], new crack length [m]) of a dry
    run whose loads act from t = 0: the energy the breaking of bonds took out of the
    mechanical energy, which central differences conserve otherwise."""
    total = h["kinetic_energy"] + h["strain_energy"]
    dissipated = h["external_work"] - (total - total[0])
    return h["time"], dissipated, h["crack_length"] - initial_length


def measure_fracture_energy(run, scene):
    """The dissipated energy per unit of new crack (half model: one tip, crack area per unit
    thickness = its advance) against G_c, at the end of the run."""
    h = run.history()
    _, dissipated, advance = fracture_energy(h, initial_half_length(scene))
    return [row(run, scene, "dissipated energy / new crack length", scene["fracture"]["G_c"],
                dissipated[-1] / advance[-1])]


MEASURES = {"sneddon": measure_sneddon, "griffith": measure_griffith,
            "griffith-tension": measure_griffith, "kgd": measure_kgd,
            "forerunning-dry": measure_fracture_energy}
