"""Spacecraft deploying flexible appendages in orbit: librational dynamics of
Modi et al. 1983 (AIAA 83-0432; docs/deploy.md, docs/orbit.md).

A central rigid body (mass ``M_r``, principal inertias ``Ixx Iyy Izz`` about
its centre O_r, in the paper's axes x orbit normal, y local vertical, z local
horizontal) carries ``n_beams`` beam-type appendages (two bending
directions, ``beam_modes`` clamped-free functions each) along +-y, +-z, +-x
and ``n_plates`` plate-type appendages (free-free x clamped-free product
functions) along +-z, +-x, their roots at distance ``r_hub`` from O_r.
Every appendage deploys from L0 to L1 over t_deploy with the same profile;
its stowed material (density x (L1 - L(t))) sits at the root and pays out
from there (generator.components.deploy).  The libration angles gamma (roll), beta
(yaw), alpha (pitch) are taken relative to the orbital frame of a
prescribed Kepler orbit (``orbit=prescribed``) or of the integrated orbit
(``orbit=coordinates``: R_c and theta are coordinates, 5 + p r N_p + 2 s N_b
of them, the paper's count).  Gravity: MacCullagh's potential with the full
inertia I(q, L(t)) about the instantaneous mass centre C, which is
eliminated algebraically (eq. (5)); with ``cm_shift=on`` Koenig's
correction and that potential are split by degree in the deformation
(generator.components.deploy.MassCentreShift, docs/deploy.md): each
appendage adds its own terms and shares of a coupling (Model.add_coupling),
so that the six beams share one generated function.

Toggles (each on|off; the paper's aim is to assess these effects):
``cm_shift`` (the centre-of-mass shift: off keeps C at O_r),
``inertia_change`` (the change of the central rigid body's inertia: off
freezes the stowed mass at its initial value), ``deploy_rate_terms`` (off
drops L_dot from the material velocity: no axial velocity, no convective
terms; the L(t) dependence of the energies stays), ``nonlinear`` (off
expands the energies to second order in the libration angles, their rates
and the deformation: linear time-varying equations), ``stiffening``
(foreshortening: off drops the geometric stiffening).

Profiles (generator.components.deploy): ``s_curve`` (default; quintic, L_dot and
L_ddot vanish at both ends), ``constant_rate`` and ``exponential``, which
stop impulsively at t_deploy (``Model.breakpoints``: ``simulate`` keeps the
generalized momenta continuous there; users of the exported C must stop
their integrator at t_deploy and apply the same jump), and ``input``: the
deployed length is a driven coordinate ``deploy_L`` (states deploy_L,
deploy_L_dot, initial values by ``--init``) whose acceleration is the input
``L_ddot`` (Model.drive); the mass matrix cannot depend on inputs, so L and
L_dot are states rather than inputs.

As L -> 0 the modal stiffness EI lambda^4/L^3 grows like L^-3 and the
frequencies like L^-2: the model is flagged stiff (BDF).  The headline
configuration (defaults: six beams, two modes per direction, prescribed
orbit) has 3 + 24 coordinates, 54 first-order equations.
"""
import casadi as ca

from generator import (add_beam, add_libration, add_plate, Assembly, Deployment, deployment_profile, mass_centre_shift,
                       DomainError, eccentric_from_mean, Frame, gravity_gradient, GravityGradient, INDEPENDENT,
                       KeplerOrbit,
                       Model, Option, OrbitCoordinates, rigid_element, Section, stowed_mass, to_true_anomaly,
                       true_from_eccentric, truncate)

DESCRIPTION = "central body deploying beam and plate appendages in a Kepler orbit (Modi et al. 1983)"
ONOFF = ("on", "off")
OPTIONS = {
    "n_beams": Option(6, "beam-type appendages (along +y, -y, +z, -z, +x, -x)", minimum=0, maximum=6),
    "n_plates": Option(0, "plate-type appendages (along +z, -z, +x, -x)", minimum=0, maximum=4),
    "beam_modes": Option(2, "clamped-free functions per bending direction (0: rigid rods)", minimum=0,
                         maximum=8),
    "plate_modes_length": Option(2, "clamped-free functions along a plate's length", minimum=1, maximum=6),
    "plate_modes_width": Option(2, "free-free functions across a plate's width", minimum=1, maximum=6),
    "profile": Option("s_curve", "deployment profile L(t)",
                      choices=("constant_rate", "exponential", "s_curve", "input")),
    "cm_shift": Option("on", "shifting centre of mass (eq. (5))", choices=ONOFF),
    "inertia_change": Option("on", "decreasing mass of the undeployed parts", choices=ONOFF),
    "deploy_rate_terms": Option("on", "deployment-rate (L_dot) terms of the material velocity", choices=ONOFF),
    "nonlinear": Option("on", "nonlinear terms (off: energies to second order, linear equations)",
                        choices=ONOFF),
    "stiffening": Option("on", "geometric stiffening (foreshortening)", choices=ONOFF),
    "orbit": Option("prescribed", "Kepler orbit prescribed, or R_c and theta as coordinates",
                    choices=("prescribed", "coordinates")),
    "independent": Option("time", "independent variable: time t or true anomaly theta",
                          choices=INDEPENDENT),
}

BEAM_DIRECTIONS = ((1, 1), (1, -1), (2, 1), (2, -1), (0, 1), (0, -1))   # (axis index, sign)
PLATE_DIRECTIONS = ((2, 1), (2, -1), (0, 1), (0, -1))


def appendage_axes(axis, sign):
    """Columns a1 (deployment direction sign*e_axis), a2 = e_(axis+1),
    a3 = a1 x a2 (right-handed)."""
    a1 = [0.0, 0.0, 0.0]
    a1[axis] = float(sign)
    a2 = [0.0, 0.0, 0.0]
    a2[(axis + 1) % 3] = 1.0
    a1, a2 = ca.DM(a1), ca.DM(a2)
    return ca.horzcat(a1, a2, ca.cross(a1, a2))


def build(n_beams=6, n_plates=0, beam_modes=2, plate_modes_length=2, plate_modes_width=2,
          profile="s_curve", cm_shift="on", inertia_change="on", deploy_rate_terms="on",
          nonlinear="on", stiffening="on", orbit="prescribed", independent="time"):
    _check_options(n_beams, n_plates, orbit, independent, profile)
    m = Model("modi_deploying", DESCRIPTION)
    m.part("core", "rigid body", "central body, principal axes x (orbit normal), y (local vertical), "
           "z (local horizontal)")
    P = _parameters(m, n_beams, n_plates, profile, independent)
    assembly = Assembly()
    o = KeplerOrbit(m, P["e"], P["mu"], P["a"], independent) if orbit == "prescribed" else None
    L, L_dot = _length(m, o, P, profile, independent)   # o is None: the orbit coordinates need the mass
    L_stow = None if inertia_change == "on" else P["L0"]
    rate = L_dot if deploy_rate_terms == "on" else ca.SX(0)
    dens = [P["rhoA"]] * n_beams + ([P["rho_h"] * P["width"]] * n_plates if n_plates else [])
    M_total = P["M_r"] + sum((d * (L + stowed_mass(1, P["L1"], L, L_stow)) for d in dens), ca.SX(0))
    if o is None:
        o = OrbitCoordinates(m, M_total, P["mu"])
    lib = add_libration(m, o, "body")
    w = lib.w
    hub = Frame(w, C=lib.C_bN, name="body")
    I_core = ca.diag(ca.vertcat(P["Ixx"], P["Iyy"], P["Izz"]))
    m.add_kinetic_energy(0.5 * ca.dot(w, ca.mtimes(I_core, w)))
    core = rigid_element("core", P["M_r"], I_core, w)
    assembly.add(core)
    # the gravity-gradient potential is linear in the second moment: each appendage adds its own, so
    # that identical appendages share one function.  The shifting mass centre (eq. (5)) is split by
    # degree in the deformation (generator.components.deploy.MassCentreShift): each appendage adds its
    # own terms and shares of the coupling, from the undeformed moments of the whole vehicle
    field = GravityGradient(o.mu_R3, lib.l)
    dep = {"rate": rate, "L1": P["L1"], "L_stow": L_stow, "gravity": field, "mass_centre": None}
    opts = (n_beams, n_plates, beam_modes, plate_modes_length, plate_modes_width, stiffening == "on")
    if cm_shift == "on":
        dep["mass_centre"] = _undeformed(core, P, L, dep, *opts)
    _appendages(m, hub, assembly, P, L, dep, *opts)
    # ---- mass centre, gravity gradient, momentum -------------------------------------
    mc = assembly.about_mass_centre(cm_shift == "on")
    m.add_potential_energy(gravity_gradient(o.mu_R3, Assembly([core]).second_moment(), lib.l))   # the core's
    if cm_shift == "on":
        shift, Gamma = dep["mass_centre"], field.tensor()
        if shift.S0 is not None:
            m.add_potential_energy(-ca.dot(shift.S0, ca.mtimes(Gamma, shift.S0)) / shift.M)
        m.add_coupling(shift.M, -2 * Gamma / shift.M)
    m.set_angular_momentum(ca.mtimes(lib.C_bN.T, mc.H), mc.H)
    if nonlinear == "off":
        small = ca.vertcat(lib.coords, lib.rates, assembly.small)
        m.T = truncate(m.T, small, 2)
        m.V = truncate(m.V, small, 2)
    _outputs(m, mc, L, L_dot, o)
    _operating_point(m, P, profile, orbit)
    m.stiff = True
    m.add_note(
        "As L -> 0 the modal stiffness EI lambda^4/L^3 grows like L^-3 and the frequencies like "
        "L^-2: integrate with BDF (model.stiff).")
    if independent == "anomaly":
        to_true_anomaly(m, o.theta_dot)
    m.extras["assembly"] = assembly      # mass elements (generator.components.deploy), for inspection
    m.extras["mass_centre"] = mc         # c, J, I, H about the instantaneous mass centre
    m.extras["mass_centre_shift"] = dep["mass_centre"]   # its split by degree (None with cm_shift=off)
    return m


def _check_options(n_beams, n_plates, orbit, independent, profile):
    if n_beams > len(BEAM_DIRECTIONS):
        raise DomainError(f"option 'n_beams' of modi_deploying must be <= {len(BEAM_DIRECTIONS)}, got {n_beams}")
    if n_plates > len(PLATE_DIRECTIONS):
        raise DomainError(f"option 'n_plates' of modi_deploying must be <= {len(PLATE_DIRECTIONS)}, "
                          f"got {n_plates}")
    if orbit == "coordinates" and independent == "anomaly":
        raise DomainError("options 'orbit=coordinates' and 'independent=anomaly' of modi_deploying "
                          "exclude each other (the true anomaly is then a coordinate)")
    if profile == "input" and independent == "anomaly":
        raise DomainError("option 'profile=input' of modi_deploying needs independent=time")


def _parameters(m, n_beams, n_plates, profile, independent):
    """The runtime parameters, in the order of ``p``, and their conditions."""
    P = {}

    def par(name, *args):
        P[name] = m.parameter(name, *args)
    par("Ixx", 1500.0, "kg*m^2", "central body inertia about x (orbit normal)", ">0")
    par("Iyy", 1000.0, "kg*m^2", "central body inertia about y (local vertical)", ">0")
    par("Izz", 1250.0, "kg*m^2", "central body inertia about z (local horizontal)", ">0")
    par("M_r", 1000.0, "kg", "central body mass", ">0")
    par("e", 0.0, "1", "orbit eccentricity", ">=0")
    par("mu", 3.986004418e14, "m^3/s^2", "gravitational parameter of the Earth",
        ">0" if independent == "anomaly" else ">=0")
    par("a", 7.0e6, "m", "semi-major axis", ">0")
    par("r_hub", 1.0, "m", "distance of the appendage roots from O_r", ">=0")
    par("L0", 2.0, "m", "deployed length at t = 0", ">0")
    par("L1", 20.0, "m", "deployed length at t_deploy (the whole appendage)", ">0")
    P["t_deploy"] = None
    if profile != "input":
        par("t_deploy", 600.0, "s", "duration of the deployment", ">0")
    Ixx, Iyy, Izz, e = P["Ixx"], P["Iyy"], P["Izz"], P["e"]
    for g, doc in ((Ixx + Iyy - Izz, "inertia triangle Ixx + Iyy >= Izz"),
                   (Iyy + Izz - Ixx, "inertia triangle Iyy + Izz >= Ixx"),
                   (Izz + Ixx - Iyy, "inertia triangle Izz + Ixx >= Iyy"),
                   (0.95 - e, "eccentricity e <= 0.95 (elliptic orbit)"),
                   (P["L1"] - P["L0"], "final length L1 >= initial length L0")):
        m.add_parameter_condition(g, doc)
    P["rhoA"] = P["rho_h"] = P["width"] = None
    if n_beams:
        par("rhoA", 0.2, "kg/m", "beam mass per unit length", ">0")
        par("EI_v", 2000.0, "N*m^2", "beam bending stiffness toward a2", ">0")
        par("EI_w", 2000.0, "N*m^2", "beam bending stiffness toward a3", ">0")
    if n_plates:
        par("rho_h", 2.0, "kg/m^2", "plate mass per unit area", ">0")
        par("D", 500.0, "N*m", "plate flexural rigidity", ">0")
        par("nu", 0.3, "1", "plate Poisson ratio")
        par("width", 1.0, "m", "plate width d", ">0")
        m.add_parameter_condition(0.5 - P["nu"], "Poisson's ratio nu <= 0.5")
        m.add_parameter_condition(P["nu"] + 1.0, "Poisson's ratio nu >= -1")
    return P


def _length(m, o, P, profile, independent):
    """``(L, L_dot)``: the deployed length, prescribed by a profile (with its
    breakpoints) or a driven coordinate whose acceleration is the input."""
    if profile == "input":
        # L and L_dot are states of a driven coordinate, L_ddot the user's input (Model.drive)
        L, L_dot = m.coordinate("deploy", "L", "m", "deployed length of every appendage (driven)")
        L_ddot = m.input("L_ddot", "m/s^2", "deployment acceleration d^2L/dt^2 (L, L_dot are states)")
        m.drive(L_dot, L_ddot)
        return L, L_dot
    prof = deployment_profile(profile, (o.time if o is not None else m.t), P["L0"], P["L1"], P["t_deploy"])
    for tb in prof.breakpoints:       # L_dot jumps: simulate keeps the momenta continuous
        m.add_breakpoint(tb if independent == "time" else
                         true_from_eccentric(eccentric_from_mean(o.n * tb, P["e"]), P["e"]))
    return prof.L, prof.L_dot


def _appendages(m, hub, assembly, P, L, dep, n_beams, n_plates, beam_modes, plate_modes_length,
                plate_modes_width, stiffening):
    """The deploying beams and plates on the central body, their mass
    elements recorded in ``assembly``."""
    for j in range(n_beams):
        A = appendage_axes(*BEAM_DIRECTIONS[j])
        assembly.add(*_beam(m, hub, f"beam{j + 1}", A, P, L, dep, beam_modes, stiffening).elements)
    for j in range(n_plates):
        A = appendage_axes(*PLATE_DIRECTIONS[j])
        assembly.add(*_plate(m, hub, f"plate{j + 1}", A, P, L, dep, plate_modes_length, plate_modes_width,
                             stiffening).elements)


def _beam(m, hub, name, A, P, L, dep, modes, stiffening):
    rate, L1, L_stow = dep["rate"], dep["L1"], dep["L_stow"]
    return add_beam(m, hub, name, L=L, section=Section(P["rhoA"], P["EI_v"], P["EI_w"]),
                    root=P["r_hub"] * A[:, 0], axes=A, modes=modes, stiffening=stiffening,
                    deployment=Deployment(rate, stowed_mass(P["rhoA"], L1, L, L_stow)), gravity=dep["gravity"],
                    mass_centre=dep["mass_centre"])


def _plate(m, hub, name, A, P, L, dep, modes_length, modes_width, stiffening):
    rate, L1, L_stow = dep["rate"], dep["L1"], dep["L_stow"]
    rho_h, width = P["rho_h"], P["width"]
    return add_plate(m, hub, name, a=L, b=width, rho_h=rho_h, D=P["D"], nu=P["nu"], root=P["r_hub"] * A[:, 0],
                     axes=A, modes_length=modes_length, modes_width=modes_width, stiffening=stiffening,
                     deployment=Deployment(rate, stowed_mass(rho_h * width, L1, L, L_stow)), gravity=dep["gravity"],
                     mass_centre=dep["mass_centre"])


def _undeformed(core, P, L, dep, n_beams, n_plates, beam_modes, plate_modes_length, plate_modes_width,
                stiffening):
    """The vehicle's undeformed moments (a MassCentreShift): each kind of
    appendage built once, in its own axes, on a scratch model whose frame
    rates are symbols, and turned into each of its directions, so that
    opposite copies cancel exactly (the symmetric headline: S0 = n = 0)."""
    ws = ca.SX.sym("w", 3)
    frame, eye = Frame(ws, name="body"), ca.DM.eye(3)
    dep = dict(dep, mass_centre=None)
    kinds = ((n_beams, BEAM_DIRECTIONS, lambda sc: _beam(sc, frame, "b", eye, P, L, dep, beam_modes, stiffening)),
             (n_plates, PLATE_DIRECTIONS, lambda sc: _plate(sc, frame, "p", eye, P, L, dep, plate_modes_length,
                                                           plate_modes_width, stiffening)))
    parts = [(Assembly([core]), [eye])]
    for count, directions, build in kinds:
        if count:
            parts.append((Assembly(build(Model("scratch")).elements),
                          [appendage_axes(*d) for d in directions[:count]]))
    return mass_centre_shift(parts, ws, dep["gravity"])


def _outputs(m, mc, L, L_dot, o):
    """Mass centre, inertia about it, deployment state and the orbit."""
    for k, ax in enumerate("xyz"):
        m.add_output(f"cm_{ax}", mc.c[k], "m", f"mass centre C relative to O_r along body {ax}")
    for (i, j) in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)):
        nm = "xyz"[i] + "xyz"[j]
        m.add_output(f"I_{nm}", mc.I[i, j], "kg*m^2",
                     "inertia about C" + (" (product: -int " + nm[0] + nm[1] + " dm)" if i != j else ""))
    m.add_output("L", L, "m", "deployed length of every appendage")
    m.add_output("L_dot", L_dot, "m/s", "deployment rate")
    m.add_output("mass", mc.M, "kg", "total mass")
    m.add_output("orbit_theta_out", o.theta, "rad", "true anomaly")
    m.add_output("orbit_rate", o.theta_dot, "rad/s", "orbital rate Omega = theta_dot")


def _operating_point(m, P, profile, orbit):
    x0 = {"deploy_L": P["L0"]} if profile == "input" else {}
    if orbit == "coordinates":
        a, e, mu = P["a"], P["e"], P["mu"]
        Rp = a * (1 - e)
        x0 = {"orbit_R": Rp, "orbit_theta_dot": ca.sqrt(mu * a * (1 - e ** 2)) / Rp ** 2}
    m.set_operating_point(x0, kind="nominal",
                          doc="undeformed, zero libration: an equilibrium only before or after the "
                              "deployment of a symmetric configuration in a circular orbit; the "
                              "reference of the time-varying (LTV) linearization")
