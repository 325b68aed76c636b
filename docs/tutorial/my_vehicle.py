"""A rigid hub with two deploying beams and a reaction wheel.

The hub is free in space (no orbit, no gravity).  Two identical uniform
beams leave the hub at (+R, 0, 0) and (-R, 0, 0) along hub axes +1 and -1;
each bends toward hub axis 2 (in the plane of the wheel's rotation) and
toward hub axis 3.  A reaction wheel spins about hub axis 3; its motor torque
``T_wheel`` acts on the wheel and, in reaction, on the hub.

``configuration="deployed"`` (the default): the beams have the fixed
length ``L1``.  ``configuration="deploying"``: both beams pay out from the
hub, from ``L0`` to ``L1`` along an s-curve (quintic) profile over
``t_deploy`` seconds; the material not yet deployed is a point mass at the
beam root.

The kinetic energy is taken about the moving centre of mass of the whole
vehicle, so the vehicle's translation is not a state.
"""
import casadi as ca

from generator import (Assembly, Damping, Deployment, Frame, Model, Option, Section, add_beam,
                       add_rigid_body, add_rotor, deployment_profile, inertia_conditions, rigid_element,
                       stowed_mass)

DESCRIPTION = "rigid hub, two beams deploying along hub axes +-1, reaction wheel on hub axis 3"
OPTIONS = {
    "configuration": Option("deployed", "deployed beams (fixed length), or beams deploying along an s-curve",
                            choices=("deployed", "deploying")),
    "modes": Option(2, "clamped-free bending modes per beam and direction", minimum=1, maximum=6),
}


def build(configuration="deployed", modes=2):
    m = Model("my_vehicle", DESCRIPTION)
    # ---- parameters: name, default value, unit, meaning, domain ----------------------
    M_hub = m.parameter("M_hub", 400.0, "kg", "hub mass (wheel included)", ">0")
    J = [m.parameter(f"J{k}", v, "kg*m^2", f"hub inertia about hub axis {k} (wheel's axial excluded)", ">0")
         for k, v in ((1, 600.0), (2, 500.0), (3, 800.0))]
    R = m.parameter("R", 1.0, "m", "hub radius: distance of the beam roots from the hub centre", ">=0")
    rhoA = m.parameter("rhoA", 0.5, "kg/m", "beam mass per unit length", ">0")
    EI = m.parameter("EI", 500.0, "N*m^2", "beam bending stiffness (both directions)", ">0")
    zeta = m.parameter("zeta", 0.005, "1", "modal damping ratio of the beams", ">=0")
    L1 = m.parameter("L1", 10.0, "m", "deployed beam length", ">0")
    Is = m.parameter("Is", 0.1, "kg*m^2", "reaction wheel axial inertia", ">0")
    J_hub = ca.diag(ca.vertcat(*J))
    inertia_conditions(m, J_hub, "hub inertia", ("J1", "J2", "J3"))

    # ---- the hub: a rigid body with its own attitude (3-2-1 Euler angles) -----------
    hub = add_rigid_body(m, Frame.fixed(), "hub", inertia=J_hub, attitude="321")

    # ---- the beam length: prescribed s-curve, or fixed -------------------------------
    if configuration == "deploying":
        L0 = m.parameter("L0", 1.0, "m", "beam length at t = 0 (start of the deployment)", ">0")
        t_deploy = m.parameter("t_deploy", 120.0, "s", "duration of the deployment", ">0")
        m.add_parameter_condition(L1 - L0, "deployed length L1 >= initial length L0")
        profile = deployment_profile("s_curve", m.t, L0, L1, t_deploy)
        L = profile.L
        deployment = Deployment(rate=profile.L_dot, stowed_mass=stowed_mass(rhoA, L1, L))
        m.add_output("L", L, "m", "deployed beam length")
        m.add_output("L_dot", profile.L_dot, "m/s", "deployment rate")
    else:
        L, deployment = L1, None

    # ---- two beams, clamped to the hub -----------------------------------------------
    # axes: the columns are the beam's a1 (along the beam), a2, a3 in hub axes
    assembly = Assembly([rigid_element("hub", M_hub, J_hub, hub.frame.w)])
    for k, s in ((1, 1), (2, -1)):
        beam = add_beam(m, hub.frame, f"beam{k}", L=L, section=Section(rhoA, EI, EI),
                        root=(s * R, 0, 0), axes=ca.diag(ca.DM([s, s, 1])), modes=modes,
                        damping=Damping(zeta=zeta), deployment=deployment)
        assembly.add(*beam.elements)

    # ---- the reaction wheel, its motor torque the input T_wheel ----------------------
    add_rotor(m, hub.frame, "wheel", Is=Is, axis=(0, 0, 1), motor="T_wheel")

    # ---- free vehicle: kinetic energy about the moving centre of mass (Koenig) -------
    m.add_kinetic_energy(assembly.about_mass_centre().T_correction)

    m.set_operating_point({}, kind="equilibrium" if configuration == "deployed" else "nominal",
                          doc="at rest, beams straight, wheel at rest relative to the hub")
    m.stiff = True          # short beams are stiff: integrate with BDF
    return m
