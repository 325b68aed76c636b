"""A free spacecraft with finite-element appendages: a rigid hub, two solar
arrays (a plate panel on a yoke, each one FE body), an antenna boom with a
dish at its tip (an FE beam with a point mass) and a reaction wheel.

Geometry (hub axes, from the hub's centre of mass): the arrays leave the
hub faces at (0, +-d_a, 0) along +-axis 2, panels in the hub's 1-2 plane;
each array is a yoke beam of length ``yoke_length`` from the hub to the
middle of a cross beam along the panel's root edge, and a Kirchhoff panel
``panel_length`` x ``panel_width`` (Bogner-Fox-Schmit elements, scikit-fem);
the boom leaves the hub at (0, 0, -d_b) along -axis 3 (the spin axis), its
two bending stiffnesses 15 % apart; the wheel spins about axis 3.  The FE
bodies are reduced to ``array_modes`` and ``boom_modes`` fixed-interface
modes (coordinates ``array_a_eta<k>``, ``array_b_eta<k>``, ``boom_eta<k>``)
with geometric stiffening.  The FE properties are structural parameters
(they feed the eigen-decompositions; ``--set`` rebuilds); the hub's mass and
inertia, the spin and the wheel stay runtime parameters.

The vehicle is free: the body axes sit at the nominal mass centre of the
undeformed vehicle (which moves with the hub mass), and the kinetic energy
is taken about the moving mass centre (Koenig, Cherchas 1971:
add_barycentric_correction with the first moment of the deformation), so
translation is no state.  The operating point is the steady spin ``Omega``
about axis 3 with the appendages undeformed: a relative equilibrium by the
vehicle's symmetry (the arrays spin in their plane, the boom lies on the
spin axis).  ``wheel=free``: the wheel angle is a (cyclic) coordinate with a
motor torque input ``T_wheel``; ``wheel=servo``: the wheel turns at the
prescribed relative rate ``wheel_speed`` (no coordinate), the form the
energy-momentum ``stability`` test applies to.
"""
import casadi as ca

from generator import (Frame, Model, Option, add_barycentric_correction, add_fe_body, add_rigid_body, add_rotor,
                       fe_assemble, fe_beam, fe_plate, fe_point_mass, inertia_conditions)

DESCRIPTION = "free hub with two FE solar arrays (panel on a yoke), an FE antenna boom and a reaction wheel"
OPTIONS = {
    "array_modes": Option(10, "fixed-interface modes of each solar array", minimum=1, maximum=50),
    "boom_modes": Option(6, "fixed-interface modes of the antenna boom", minimum=1, maximum=50),
    "elements": Option(6, "panel elements along its length (half as many across, at least 2)", minimum=2,
                       maximum=50),
    "wheel": Option("free", "reaction wheel: free (angle coordinate, motor torque) or servo (prescribed "
                    "relative rate)", choices=("free", "servo")),
    "attitude": Option("321", "hub attitude coordinates", choices=("321", "quaternion")),
}


def _array(m, elements):
    """FE data of one array (array axes: x outward, panel in the x-y plane)."""
    a = m.structural("panel_length", 3.0, "m", "solar panel length (along the array)", ">0")
    b = m.structural("panel_width", 1.5, "m", "solar panel width", ">0")
    h = m.structural("panel_thickness", 0.02, "m", "panel (equivalent sandwich) thickness", ">0")
    E = m.structural("panel_E", 7.0e9, "Pa", "panel equivalent Young's modulus", ">0")
    rho = m.structural("panel_rho", 100.0, "kg/m^3", "panel equivalent density", ">0")
    ly = m.structural("yoke_length", 1.0, "m", "yoke length (hub face to panel root edge)", ">0")
    EIy = m.structural("yoke_EI", 2.0e4, "N*m^2", "yoke bending stiffness (both planes, 10 % apart)", ">0")
    rhoy = m.structural("yoke_rhoA", 1.5, "kg/m", "yoke (and root cross beam) mass per length", ">0")
    nx, ny = elements, max(2, 2 * ((elements // 2 + 1) // 2))
    plate = fe_plate(a, b, nx, ny, h=h, E=E, nu=0.3, rho=rho, origin=(ly, 0.0, 0.0), first_label=1000,
                     clamp=None, name="panel")
    edge = [1000 + (nx + 1) * j for j in range(ny + 1)]
    sec = dict(rhoA=rhoy, EI_2=1.1 * EIy, EI_3=EIy, GJ=0.8 * EIy, rhoJ=0.01 * rhoy)
    cross = fe_beam(b, ny, start=(ly, -b / 2, 0.0), direction=(0.0, 1.0, 0.0), ref=(1.0, 0.0, 0.0), labels=edge,
                    attach=None, name="cross beam", **sec)
    ne = 4
    yoke = fe_beam(ly, ne, labels=list(range(1, ne + 1)) + [edge[ny // 2]], attach=None, name="yoke", **sec)
    return fe_assemble([yoke, cross, plate], attach=[(1, c) for c in range(1, 7)], name="solar array")


def _boom(m):
    lb = m.structural("boom_length", 4.0, "m", "antenna boom length", ">0")
    rb = m.structural("boom_rhoA", 0.8, "kg/m", "boom mass per length", ">0")
    EIb = m.structural("boom_EI", 3.0e3, "N*m^2", "boom bending stiffness toward its local 3 axis "
                       "(1.15 x toward local 2)", ">0")
    md = m.structural("dish_mass", 6.0, "kg", "antenna dish mass at the boom tip", ">0")
    ne = 8
    boom = fe_beam(lb, ne, rhoA=rb, EI_2=1.15 * EIb, EI_3=EIb, GJ=0.7 * EIb, rhoJ=0.002, name="boom")
    return fe_point_mass(boom, ne + 1, md, (0.4, 0.25, 0.25))


def build(array_modes=10, boom_modes=6, elements=6, wheel="free", attitude="321"):
    m = Model("fe_spacecraft", DESCRIPTION)
    mh = m.parameter("hub_m", 800.0, "kg", "hub mass (wheel included)", ">0")
    J = [m.parameter(f"hub_J{k}", v, "kg*m^2", f"hub central inertia about axis {k}", ">0")
         for k, v in ((1, 500.0), (2, 420.0), (3, 900.0))]
    inertia_conditions(m, ca.diag(ca.vertcat(*J)), "hub inertia", ("hub_J1", "hub_J2", "hub_J3"))
    Om = m.parameter("Omega", 0.05, "rad/s", "nominal spin rate about hub axis 3")
    Is = m.parameter("wheel_Is", 0.08, "kg*m^2", "reaction wheel axial inertia", ">0")
    ws = m.parameter("wheel_speed", 0.0, "rad/s", "wheel speed relative to the hub at the operating point")
    da, db = 1.0, 0.9                                    # hub faces: array roots, boom root
    arr, boom = _array(m, elements), _boom(m)
    # nominal vehicle mass centre (hub axes from the hub centre): the arrays balance, the boom does not
    m_app = 2 * arr.mass + boom.mass
    zc = -(boom.mass * db + boom.first_moment[0]) / (mh + m_app)
    rc = ca.vertcat(0, 0, zc)
    Jh = ca.diag(ca.vertcat(*J)) + mh * (zc ** 2 * ca.SX.eye(3) - ca.mtimes(rc, rc.T))
    hub = add_rigid_body(m, Frame.fixed(), "hub", inertia=Jh, attitude=attitude)
    fr = hub.frame
    bodies = []
    for name, s in (("array_a", 1.0), ("array_b", -1.0)):
        axes = [[0.0, -s, 0.0], [s, 0.0, 0.0], [0.0, 0.0, 1.0]]       # columns: array x, y, z in hub axes
        bodies.append(add_fe_body(m, fr, name, data=arr, modes=array_modes, root=ca.vertcat(0, s * da, 0) - rc,
                                  axes=axes, outputs={"tip": 1000 + elements + (elements + 1) * 0}))
    bodies.append(add_fe_body(m, fr, "boom", data=boom, modes=boom_modes, root=ca.vertcat(0, 0, -db) - rc,
                              axes=[[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]], outputs={"dish": 9}))
    if wheel == "free":
        add_rotor(m, fr, "wheel", Is=Is, axis=(0, 0, 1), motor="T_wheel")
    else:
        add_rotor(m, fr, "wheel", Is=Is, axis=(0, 0, 1), spin="prescribed", rate=ws, motor=None)
    add_barycentric_correction(m, fr, mass=mh + m_app, first_moment=sum((b.first_moment for b in bodies),
                                                                         ca.SX.zeros(3)))
    w3 = f"{hub.name}_w3"
    x0 = {w3: Om}
    if wheel == "free":
        x0["wheel_angle_dot"] = ws
    m.set_operating_point(x0, kind="steady", doc="steady spin about axis 3, appendages undeformed")
    m.add_structural_rate(Om)
    m.stiff = True
    return m
