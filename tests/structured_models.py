"""Vehicles on the structured path (generator.core.structured): a hub with
beams and plates along different axes, on the three kinds of frame the path
handles (body rates of an attitude, Lagrange angles whose rates enter w
through E(q), a prescribed time-varying spin)."""
import casadi as ca
import numpy as np

import generator
from generator import (Assembly, Damping, Deployment, Frame, GravityGradient, KeplerOrbit, Model, Section, TipBody,
                       add_beam, add_libration, add_plate, add_rigid_body, deployment_profile, rigid_element,
                       stowed_mass)


def _rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _beam_parameters(m):
    L = m.parameter("L", 6.0, "m", "beam length", ">0")
    rhoA = m.parameter("rhoA", 2.0, "kg/m", "beam mass per length", ">0")
    EI = m.parameter("EI", 300.0, "N*m^2", "beam bending stiffness", ">0")
    zeta = m.parameter("zeta", 0.01, "1", "modal damping ratio", ">=0")
    tip = m.parameter("m_tip", 0.5, "kg", "tip mass", ">=0")
    return L, rhoA, EI, zeta, tip


def _beams(m, frame, P, specs):
    """Beams (name, root, axes, modes, stiffer): the first two share a type."""
    L, rhoA, EI, zeta, tip = P
    for name, root, axes, modes, stiff in specs:
        add_beam(m, frame, name, L=L, section=Section(rhoA, stiff * EI, 1.5 * stiff * EI), root=root, axes=axes,
                 modes=modes, damping=Damping(zeta=zeta), tip=TipBody(mass=tip))


SPECS = [("b1", (0.8, 0.0, 0.1), _rot_z(0.0), 2, 1.0),
         ("b2", (0.0, 0.8, -0.1), _rot_z(np.pi / 2), 2, 1.0),
         ("b3", (-0.8, 0.0, 0.0), _rot_z(np.pi), 2, 2.0),
         ("b4", (0.0, -0.8, 0.0), _rot_z(-np.pi / 2), 1, 1.0)]


def hub_beams():
    """A free hub (quaternion, body rates) with four beams (two share one
    type, the third differs in stiffness only, so it shares it too; the
    fourth has 1 mode), a square plate, and a body torque input."""
    m = generator.Model("hub_beams", "rigid hub with four beams and a plate (structured path)")
    P = _beam_parameters(m)
    J = [m.parameter(f"J{k}", v, "kg*m^2", f"hub inertia {k}", ">0") for k, v in ((1, 300.0), (2, 350.0), (3, 400.0))]
    hub = add_rigid_body(m, Frame.fixed(), "hub", inertia=ca.diag(ca.vertcat(*J)), attitude="quaternion")
    _beams(m, hub.frame, P, SPECS)
    add_plate(m, hub.frame, "panel", a=2.0, b=1.0, rho_h=3.0, D=200.0, nu=0.3, root=(0.0, 0.0, 0.7),
              axes=np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]), modes_length=2, modes_width=2)
    tau = [m.input(f"tau{k}", "N*m", f"body torque about axis {k}") for k in (1, 2, 3)]
    m.add_force(ca.vertcat(*tau), hub.frame.w)
    return m


def forced_beams():
    """hub_beams with an input force on the first mode of two beams: applied
    forces on the instances' own speeds (their q_e), which the structured
    path gathers (those that are structurally zero it takes as zeros)."""
    m = hub_beams()
    terms, _ = m.instances
    for k, term in enumerate(terms[:2]):
        m.add_force(m.input(f"f_mode{k}", "N", f"force on the first mode of beam {k}"), term.eta_dot[0])
    return m


def gimbal_beams():
    """A hub on a two-axis gimbal with Lagrange angles (roll phi, then
    pitch theta): w = (phi_dot, theta_dot cos phi, -theta_dot sin phi), so the
    frame rates are E(q) q_dot with E depending on the coordinates."""
    m = generator.Model("gimbal_beams", "gimballed hub with two beams (structured path)")
    P = _beam_parameters(m)
    phi, phid = m.coordinate("hub", "phi", "rad", "gimbal roll")
    th, thd = m.coordinate("hub", "theta", "rad", "gimbal pitch")
    w = ca.vertcat(phid, thd * ca.cos(phi), -thd * ca.sin(phi))
    J = ca.diag(ca.DM([30.0, 35.0, 40.0]))
    m.add_kinetic_energy(0.5 * ca.dot(w, ca.mtimes(J, w)))
    m.add_potential_energy(20.0 * (1 - ca.cos(phi)) + 15.0 * (1 - ca.cos(th)))
    _beams(m, Frame(w, name="hub"), P, SPECS[:2])
    return m


def spun_beams():
    """Two beams on a hub whose spin is prescribed, Omega (1 + 0.2 sin t)
    about axis 3: no hub speeds at all, each beam on its own."""
    m = generator.Model("spun_beams", "two beams on a prescribed time-varying spin (structured path)")
    P = _beam_parameters(m)
    Om = m.parameter("Omega", 1.5, "rad/s", "mean spin rate")
    w = ca.vertcat(0, 0, Om * (1 + 0.2 * ca.sin(m.t)))
    _beams(m, Frame(w, name="hub"), P, SPECS[:2])
    return m


def deploying_beams():
    """A free hub (quaternion) with four beams deploying together on an
    s-curve profile L(t), their stowed mass at the root (Modi et al. 1983
    sec. 4.2): one type whose per-instance arguments L, L_dot and the stowed
    mass vary in time, with their rates as more arguments."""
    m = generator.Model("deploying_beams", "rigid hub with four deploying beams (structured path)")
    rhoA = m.parameter("rhoA", 0.5, "kg/m", "beam mass per length", ">0")
    EI = m.parameter("EI", 400.0, "N*m^2", "beam bending stiffness", ">0")
    L0 = m.parameter("L0", 2.0, "m", "initial length", ">0")
    L1 = m.parameter("L1", 8.0, "m", "final length", ">0")
    td = m.parameter("t_deploy", 10.0, "s", "deployment time", ">0")
    hub = add_rigid_body(m, Frame.fixed(), "hub", inertia=ca.diag(ca.DM([300.0, 350.0, 400.0])),
                         attitude="quaternion")
    prof = deployment_profile("s_curve", m.t, L0, L1, td)
    for name, root, axes, _, _ in SPECS:
        add_beam(m, hub.frame, name, L=prof.L, section=Section(rhoA, EI, 1.2 * EI), root=root, axes=axes, modes=2,
                 deployment=Deployment(prof.L_dot, stowed_mass(rhoA, L1, prof.L)))
    return m


def field_beams():
    """A free hub (quaternion) with three beams and a plate in a
    gravity-gradient field whose local vertical is fixed in inertial space,
    ``l = C_BN e_2``: the instances' potentials depend on the hub's
    coordinates (the quaternion) through per-instance field arguments."""
    m = generator.Model("field_beams", "rigid hub with beams in a gravity-gradient field (structured path)")
    P = _beam_parameters(m)
    n2 = m.parameter("n2", 0.3, "1/s^2", "mu/R^3 of the field", ">=0")
    hub = add_rigid_body(m, Frame.fixed(), "hub", inertia=ca.diag(ca.DM([300.0, 350.0, 400.0])),
                         attitude="quaternion")
    field = GravityGradient(n2, ca.mtimes(m.attitudes[0].C_BN, ca.DM([0.0, 1.0, 0.0])))
    L, rhoA, EI, zeta, tip = P
    for name, root, axes, modes, stiff in SPECS[:3]:
        add_beam(m, hub.frame, name, L=L, section=Section(rhoA, stiff * EI, 1.5 * stiff * EI), root=root,
                 axes=axes, modes=modes, damping=Damping(zeta=zeta), tip=TipBody(mass=tip), gravity=field)
    add_plate(m, hub.frame, "panel", a=2.0, b=1.0, rho_h=3.0, D=200.0, nu=0.3, root=(0.0, 0.0, 0.7),
              axes=np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]), modes_length=2, modes_width=2,
              gravity=field)
    return m


def _librating(m):
    """A central body librating in an eccentric Kepler orbit (Lagrange
    angles, w = E(q) v + w_0 with the orbit rate), its kinetic energy, the
    orbit's gravity-gradient field and an s-curve deployment from 8 to 20 m
    over 600 s (long beams: a field torque of order 1e-3):
    ``(rhoA, EI, lib, hub frame, I_core, field, profile)``."""
    e = m.parameter("e", 0.1, "1", "eccentricity", ">=0")
    mu = m.parameter("mu", 3.986004418e14, "m^3/s^2", "gravitational parameter", ">0")
    a = m.parameter("a", 7.0e6, "m", "semi-major axis", ">0")
    rhoA = m.parameter("rhoA", 5.0, "kg/m", "beam mass per length", ">0")
    EI = m.parameter("EI", 4000.0, "N*m^2", "beam bending stiffness", ">0")
    o = KeplerOrbit(m, e, mu, a, "time")
    lib = add_libration(m, o, "body")
    I_core = ca.diag(ca.DM([1500.0, 1000.0, 1250.0]))
    m.add_kinetic_energy(0.5 * ca.dot(lib.w, ca.mtimes(I_core, lib.w)))
    return (rhoA, EI, lib, Frame(lib.w, C=lib.C_bN, name="body"), I_core, GravityGradient(o.mu_R3, lib.l),
            deployment_profile("s_curve", o.time, 8.0, 20.0, 600.0))


def libration_beams():
    """Modi et al. 1983 with the centre-of-mass shift off, small: a central
    body librating (Lagrange angles, w = E(q) v + w_0 with the orbit rate) in
    an eccentric Kepler orbit, with three beams deploying on an s-curve, each
    in the gravity-gradient field of the orbit (mu/R^3(t), l(q))."""
    m = generator.Model("libration_beams", "librating body with deploying beams (structured path)")
    rhoA, EI, lib, hub, I_core, field, prof = _librating(m)
    m.add_potential_energy(field.potential(0.5 * ca.trace(I_core) * ca.DM.eye(3) - I_core))
    for name, root, axes, _, _ in SPECS[:3]:
        add_beam(m, hub, name, L=prof.L, section=Section(rhoA, EI, 1.2 * EI), root=root, axes=axes, modes=2,
                 deployment=Deployment(prof.L_dot, stowed_mass(rhoA, 20.0, prof.L)), gravity=field)
    return m


def _shifted(m, hub, core, appendages, field=None):
    """Build ``appendages(model, frame, shift)`` (returning their mass
    elements) with the shifting mass centre of ``core`` and them: first on a
    scratch model with symbolic frame rates, for the vehicle's undeformed
    moments (generator.components.deploy.MassCentreShift; an asymmetric
    vehicle: S0, n and g0 are not zero), then on ``m`` with their terms and
    coupling shares, and the coupling itself (Model.add_coupling)."""
    ws = ca.SX.sym("w", 3)
    shift = Assembly([core] + appendages(Model("scratch"), Frame(ws, name=hub.name), None)).mass_centre_shift(
        ws, field)
    appendages(m, hub, shift)
    Gamma = ca.SX.zeros(3, 3) if field is None else field.tensor()
    if field is not None:
        m.add_potential_energy(field.potential(Assembly([core]).second_moment()))
        m.add_potential_energy(-ca.dot(shift.S0, ca.mtimes(Gamma, shift.S0)) / shift.M)
    m.add_coupling(shift.M, -2 * Gamma / shift.M)
    return shift


def shifted_beams(panel_shares=True):
    """A free hub (quaternion) whose three beams and plate move the mass
    centre (Koenig's -|P|^2/2M, truncated to second order; no field): every
    instance couples to every other through the velocity aggregate, carried
    by the auxiliary velocity of the structured path.  ``panel_shares``
    False: the plate gives no shares (the assembly's bookkeeping of coupled
    and uncoupled types side by side; its mass still counts in M)."""
    m = generator.Model("shifted_beams", "rigid hub with beams moving the mass centre (structured path)")
    P = _beam_parameters(m)
    M_r = m.parameter("M_r", 40.0, "kg", "hub mass", ">0")
    I_hub = ca.diag(ca.DM([300.0, 350.0, 400.0]))
    hub = add_rigid_body(m, Frame.fixed(), "hub", inertia=I_hub, attitude="quaternion")
    L, rhoA, EI, zeta, tip = P

    def appendages(model, frame, shift):
        els = []
        for name, root, axes, modes, stiff in SPECS[:3]:
            els += add_beam(model, frame, name, L=L, section=Section(rhoA, stiff * EI, 1.5 * stiff * EI), root=root,
                            axes=axes, modes=modes, damping=Damping(zeta=zeta), tip=TipBody(mass=tip),
                            mass_centre=shift, outputs=False).elements
        els += add_plate(model, frame, "panel", a=2.0, b=1.0, rho_h=3.0, D=200.0, nu=0.3, root=(0.0, 0.0, 0.7),
                         axes=np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]), modes_length=2,
                         modes_width=2, mass_centre=shift if panel_shares else None, outputs=False).elements
        return els
    _shifted(m, hub.frame, rigid_element("hub", M_r, I_hub, hub.frame.w), appendages)
    return m


def coupled_beams(koenig=False):
    """Modi et al. 1983 with the shifting mass centre, small and
    asymmetric: a body librating in an eccentric orbit (Lagrange angles)
    with three beams deploying on an s-curve in the orbit's gravity-gradient
    field.  Every term of the split by degree is there: the per-instance
    ``-P0 . P2_k/M`` and ``-2 g0 . (S1_k + S2_k)`` (time-varying and field
    arguments), the hub's ``-<Gamma, S0 S0^T>/M``, and the coupling through
    the auxiliary velocity and the gathered ``lambda = W Y``.  ``koenig``:
    the same vehicle written as before the split, Koenig's correction and
    the potential of the inertia about the mass centre from the whole
    assembly (``Assembly.about_mass_centre``; the straight-line path)."""
    m = generator.Model("coupled_beams", "librating body with deploying beams moving the mass centre")
    rhoA, EI, lib, hub, I_core, field, prof = _librating(m)
    M_r = m.parameter("M_r", 300.0, "kg", "central body mass", ">0")

    def appendages(model, frame, shift):
        els = []
        for name, root, axes, _, _ in SPECS[:3]:
            els += add_beam(model, frame, name, L=prof.L, section=Section(rhoA, EI, 1.2 * EI), root=root, axes=axes,
                            modes=2, deployment=Deployment(prof.L_dot, stowed_mass(rhoA, 20.0, prof.L)),
                            gravity=None if koenig else field, mass_centre=shift, outputs=False).elements
        return els
    core = rigid_element("core", M_r, I_core, lib.w)
    if koenig:
        mc = Assembly([core] + appendages(m, hub, None)).about_mass_centre(True)
        m.add_kinetic_energy(mc.T_correction)
        m.add_potential_energy(field.potential(mc.J))
        return m
    _shifted(m, hub, core, appendages, field)
    return m


def random_state(m, seed, scale=0.3):
    """A random state with a unit quaternion (first four coordinates for the
    quaternion hub), speeds of order ``scale``."""
    rng = np.random.default_rng(seed)
    x = scale * rng.standard_normal(m.x.numel())
    if m.attitudes and m.attitudes[0].parametrization == "quaternion":
        x[:4] = x[:4] / np.linalg.norm(x[:4])
    return x
