"""Flexible hybrid structure (the Large Space Telescope Note; docs/hybrid_beam.md).

A free-free Euler-Bernoulli beam along y (length ``L``, ``rhoA``, ``EI``)
carries ``bodies`` rigid bodies (mass ``m<k>``, rotary inertia ``J<k>`` about
the bending axis, at station ``y<k>`` from the end y = 0).  Plane motion:
the beam bends in z, and the reference frame, at the system centre of mass,
turns by the small angle ``frame_alpha`` about x (the note's hybrid
coordinates: one rigid angle plus elastic coordinates).  Translation of the
system is not modelled (as in the note); it decouples exactly because the
elastic shapes keep the centre of mass fixed.

Modes come from a Ritz step over ``ritz_functions`` free-free beam functions
(the two rigid ones included) with the augmented mass of the beam plus the
bodies (LST note eqs. 9-17); the rigid pair is dropped and the first
``modes`` elastic system modes, normalised to unit augmented modal mass, are
the elastic coordinates ``beam_g<i>``.  Because they are orthogonal to the
rigid rotation about the centre of mass, the inertial coupling c of eq. (23)
vanishes (the mean-axis case) -- a check in the tests.  Modal damping
``zeta`` on each elastic mode.

Choice for the eigen-decomposition (which CasADi cannot emit): the
parameters it depends on -- ``L``, ``rhoA``, the bodies' ``m J y`` and the
load stations ``y_F``, ``y_M`` -- are *structural*: fixed at build time,
recorded in the JSON, changed by rebuilding (``--set`` does that).  ``EI``
and ``zeta`` stay runtime parameters: for a uniform beam the mode shapes do
not depend on EI, only the frequencies (w^2 proportional to EI).  The
eigenproblem is solved in mpmath (:func:`generator.core.ritz.ritz_deterministic`),
so the constants printed into C are the same on every machine.
"""
import casadi as ca
import numpy as np

from generator import Domain, DomainError, FreeFree, gram, Model, Option, ritz_deterministic

DESCRIPTION = "LST hybrid structure: free-free beam with rigid bodies, Ritz modes, plane motion"
OPTIONS = {
    "bodies": Option(2, "number of rigid bodies on the beam", minimum=0, maximum=50),
    "ritz_functions": Option(12, "free-free beam functions in the Ritz step (2 rigid included)", minimum=3,
                             maximum=100),
    "modes": Option(4, "elastic system modes kept", minimum=0, maximum=98),
}
_DEFAULT_BODIES = [(2000.0, 1500.0, 1.0), (3000.0, 2500.0, 11.0)]


def build(bodies=2, ritz_functions=12, modes=4):
    if modes > ritz_functions - 2:
        raise DomainError(f"option 'modes' of hybrid_beam must be <= ritz_functions - 2 = "
                          f"{ritz_functions - 2}, got {modes}")
    m = Model("hybrid_beam", DESCRIPTION)
    L = m.structural("L", 13.0, "m", "beam length", ">0")
    rhoA = m.structural("rhoA", 400.0, "kg/m", "beam mass per unit length", ">0")
    EI = m.parameter("EI", 5.0e8, "N*m^2", "bending stiffness", ">0")
    zeta = m.parameter("zeta", 0.005, "1", "modal damping ratio of every elastic mode", ">=0")
    body = []
    for k in range(1, bodies + 1):
        dm, dJ, dy = _DEFAULT_BODIES[k - 1] if k <= 2 else (1000.0, 500.0, L * k / (bodies + 1))
        body.append((m.structural(f"m{k}", dm, "kg", f"mass of body {k}", ">=0"),
                     m.structural(f"J{k}", dJ, "kg*m^2", f"rotary inertia of body {k} about x", ">=0"),
                     m.structural(f"y{k}", dy, "m", f"station of body {k} from the end y = 0", ">=0")))
        m.part(f"body{k}", "rigid body (mass + rotary inertia)", f"at y = {body[-1][2]:g} m")
    yF = m.structural("y_F", 0.75 * L, "m", "station of the disturbance force F_D", ">=0")
    yM = m.structural("y_M", 0.5 * L, "m", "station of the control torque M_a", ">=0")
    for name, y in [(f"y{k + 1}", b[2]) for k, b in enumerate(body)] + [("y_F", yF), ("y_M", yM)]:
        if y > L:
            raise DomainError(f"station {name} = {y:g} m lies beyond the beam length L = {L:g} m")
    m.part("beam", "free-free Euler-Bernoulli beam", f"{modes} Ritz system modes of {ritz_functions} functions")

    fam = FreeFree(ritz_functions)
    mass_total = rhoA * L + sum(b[0] for b in body)
    y_c = (rhoA * L * L / 2 + sum(b[0] * b[2] for b in body)) / mass_total

    # ---- Ritz step on the free structure (augmented mass), deterministic ------
    G = gram(fam)
    Mh = G.copy()
    for mk, Jk, yk in body:
        v = fam.values(np.array([yk / L]), 0)[:, 0]
        d = fam.values(np.array([yk / L]), 1)[:, 0]
        Mh = Mh + mk / (rhoA * L) * np.outer(v, v) + Jk / (rhoA * L ** 3) * np.outer(d, d)
    Kh = gram(fam, fam, 2, 2)
    kappa, A = ritz_deterministic(Mh, Kh)
    kappa, A = kappa[2:2 + modes], A[:, 2:2 + modes] / np.sqrt(rhoA * L)   # unit physical modal mass

    alpha, alpha_d = m.coordinate("frame", "alpha", "rad", "rotation of the reference frame about x "
                                  "(at the system centre of mass)", cyclic=True)
    g, gd = [], []
    for i in range(modes):
        gi, gdi = m.coordinate("beam", f"g{i + 1}", "m*kg^0.5",
                               f"elastic system mode {i + 1} (unit augmented modal mass)")
        g.append(gi)
        gd.append(gdi)
    g, gd = (ca.vertcat(*a) if a else ca.SX(0, 1) for a in (g, gd))
    c = ca.mtimes(ca.DM(A), g) if modes else ca.SX.zeros(ritz_functions)
    cd = ca.mtimes(ca.DM(A), gd) if modes else ca.SX.zeros(ritz_functions)

    # ---- kinetic energy: plane rotation alpha of the frame + bending w(y) ------
    dom = Domain("hybrid_beam", [None])
    w = sum(dom.slot(("fam", fam, 0, r)) * c[r] for r in range(ritz_functions))
    wd = sum(dom.slot(("fam", fam, 0, r)) * cd[r] for r in range(ritz_functions))
    yrel = L * dom.slot(("mono", 1)) - y_c

    def speed2(yr, wv, wdv):
        """|v|^2 of a point at (yr, w) in the frame turning at alpha_dot (exact, planar)."""
        return alpha_d ** 2 * (yr ** 2 + wv ** 2) + wdv ** 2 + 2 * alpha_d * yr * wdv
    m.add_kinetic_energy(0.5 * rhoA * L * dom.integrate(speed2(yrel, w, wd)))
    stations = {}
    for k, (mk, Jk, yk) in enumerate(body, start=1):
        stations[f"body{k}"] = yk
        wk, wdk, slope_d = _at(fam, yk / L, c, cd, L)
        m.add_kinetic_energy(0.5 * mk * speed2(yk - y_c, wk, wdk) + 0.5 * Jk * (alpha_d + slope_d) ** 2)

    # ---- strain energy and modal damping -------------------------------------
    de = Domain("hybrid_beam_EI", [None])
    curv = sum(de.slot(("fam", fam, 2, r)) * c[r] for r in range(ritz_functions))
    m.add_potential_energy(0.5 * EI / L ** 3 * de.integrate(curv ** 2))
    for i in range(modes):
        om = ca.sqrt(kappa[i] * EI / (rhoA * L ** 4))
        m.add_dissipation(zeta * om * gd[i] ** 2)

    # ---- loads and outputs ------------------------------------------------------
    FD = m.input("F_D", "N", "disturbance force along z at station y_F")
    Ma = m.input("M_a", "N*m", "control torque about x at station y_M")
    _, wdF, _ = _at(fam, yF / L, c, cd, L)
    _, _, sdM = _at(fam, yM / L, c, cd, L)
    m.add_force(FD, alpha_d * (yF - y_c) + wdF)
    m.add_force(Ma, alpha_d + sdM)
    for k, (mk, Jk, yk) in enumerate(body, start=1):
        m.add_output(f"body{k}_bending_angle", _slope(fam, yk / L, c, L), "rad",
                     f"bending angle (slope) of the beam at body {k}")
    for name, x in (("end0", 0.0), ("end1", 1.0)):
        m.add_output(f"beam_{name}_deflection", _value(fam, x, c), "m",
                     f"elastic deflection at y = {'0' if x == 0 else 'L'}")
    m.set_operating_point({}, kind="equilibrium", doc="at rest, undeformed")
    m.add_note(f"system centre of mass at y_c = {y_c:.6g} m; elastic frequencies "
                   f"sqrt(kappa_i EI/(rhoA L^4)) with kappa = {', '.join(f'{k:.10g}' for k in kappa)}")
    m.stiff = True
    return m


def _value(fam, x, c):
    v = fam.values(np.array([x]), 0)[:, 0]
    return sum(float(v[r]) * c[r] for r in range(len(v)))


def _slope(fam, x, c, L):
    d = fam.values(np.array([x]), 1)[:, 0]
    return sum(float(d[r]) * c[r] for r in range(len(d))) / L


def _at(fam, x, c, cd, L):
    """Deflection, deflection rate and slope rate at the station x = y/L."""
    return _value(fam, x, c), _value(fam, x, cd), _slope(fam, x, cd, L)
